"""Controllers' scenario parameters: a pydantic ``Params`` model per controller class.

``controllers: {dock: {name: scripted, max_v: 0.2}}`` is validated against the dock controller's
``Params`` (unknown key, wrong type: one line naming the key). :func:`config_params` builds one
from a controller's config dataclass, so every gain can be set from a scenario.
"""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel, ConfigDict

__all__ = ["ControllerParams", "config_params"]


class ControllerParams(BaseModel):
    """A controller's parameters in a scenario (``{name: NAME, ...}``); none by default."""

    model_config = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False)


def config_params(config_cls: type) -> type[ControllerParams]:
    """A ``Params`` model with the fields (names, types, defaults) of the config dataclass
    ``config_cls``, so a scenario can set any of them: ``{name: scripted, cruise: 0.5}``."""
    import dataclasses
    import typing

    from pydantic import create_model

    hints = typing.get_type_hints(config_cls)
    fields: dict[str, Any] = {f.name: (hints[f.name], f.default)
                              for f in dataclasses.fields(config_cls)}
    return create_model(f"{config_cls.__name__}Params", __base__=ControllerParams, **fields)
