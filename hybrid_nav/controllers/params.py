"""Controllers' scenario parameters: a pydantic ``Params`` model per controller class.

``controllers: {dock: {name: scripted, max_v: 0.2}}`` is validated against the dock controller's
``Params`` (unknown key, wrong type: one line naming the key). :func:`config_params` builds one
from a controller's config (a :class:`hybrid_nav.config.Config`), so every gain can be set from
a scenario, with the config's descriptions.
"""

from __future__ import annotations

import copy
from typing import Any

from pydantic import ConfigDict, create_model

from hybrid_nav.config import Config

__all__ = ["ControllerParams", "config_params"]


class ControllerParams(Config):
    """A controller's parameters in a scenario (``{name: NAME, ...}``); none by default."""

    model_config = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False)


def config_params(config_cls: type[Config]) -> type[ControllerParams]:
    """A ``Params`` model with the fields (names, types, defaults, descriptions) of the config
    ``config_cls``, so a scenario can set any of them: ``{name: scripted, cruise: 0.5}``.

    Args:
        config_cls: the controller's config model.

    Returns:
        A :class:`ControllerParams` subclass named ``<Config>Params``.
    """
    fields: dict[str, Any] = {
        name: (info.annotation, copy.copy(info)) for name, info in config_cls.model_fields.items()
    }
    return create_model(f"{config_cls.__name__}Params", __base__=ControllerParams, **fields)
