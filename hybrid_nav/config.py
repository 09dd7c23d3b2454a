"""The one config mechanism: every config is a :class:`Config`, a pydantic model that forbids
unknown keys.

Learner configs, controller gains, task configs, the world sampler's config and behaviour
parameters all subclass :class:`Config` (behaviour and controller ``Params`` subclass it through
their own bases), so each has ``extra="forbid"`` (an unknown key is an error), validated
assignment, and a one-line ``Field(..., description=...)`` per field that listings
(``hybrid-nav learners --markdown``, ``behaviours --markdown``) and the JSON Schema show.

:func:`parse_overrides` and :func:`apply_overrides` are ``--set KEY=VALUE`` on any config: the
value is read as a YAML scalar and validated by the model (an unknown key, a wrong type, a null
for a number: one line naming the key and what was expected, :class:`ConfigError`).
"""

from __future__ import annotations

import json
from typing import Any, TypeVar

import yaml
from pydantic import BaseModel, ConfigDict, ValidationError

from hybrid_nav.errors import ConfigError

__all__ = [
    "Config",
    "InvalidConfig",
    "apply_overrides",
    "describe_error",
    "fields_table",
    "parse_overrides",
    "type_name",
    "validate_config",
]

C = TypeVar("C", bound="Config")


class InvalidConfig(ConfigError, ValueError):
    """A config built with a value its model rejects (one line: ``Class.field: what was
    expected``); a :class:`ConfigError` for the CLI and a ValueError for callers that check
    their arguments so."""


class Config(BaseModel):
    """Base of every config: unknown keys forbidden, assignments validated.

    A subclass declares each field as ``name: type = Field(default, description="...")``; the
    description is one line (what the field is, its unit, ``[S]``/``[U]``/``[D]`` where a seed
    gives, leaves open or decides it); a longer rationale stays a comment beside the field.
    """

    model_config = ConfigDict(extra="forbid", validate_assignment=True)

    def __init__(self, **data: Any) -> None:
        try:
            super().__init__(**data)
        except ValidationError as exc:
            raise InvalidConfig(_init_error(exc, type(self))) from None

    # pydantic's own validation (model_validate, a Config nested in another model) must not
    # go through this __init__: it keeps pydantic's errors, with their key paths
    __init__.__pydantic_base_init__ = True  # type: ignore[attr-defined]

    def replace(self: C, **changes: Any) -> C:
        """A copy with ``changes`` applied and validated (as ``dataclasses.replace``).

        Raises:
            ConfigError: an unknown field or a value of the wrong type (one line).
        """
        return validate_config(
            type(self), {**self.model_dump(), **changes}, where=type(self).__name__
        )


def _init_error(exc: ValidationError, model: type[BaseModel]) -> str:
    err = exc.errors()[0]
    loc = ".".join(str(p) for p in err.get("loc", ()))
    if err.get("type") == "extra_forbidden":
        return (
            f"{model.__name__}: unknown key '{loc}'; expected one of "
            f"{', '.join(sorted(model.model_fields))}"
        )
    msg = str(err.get("msg", "invalid value")).removeprefix("Value error, ")
    return f"{model.__name__}.{loc}: {msg} (got {err.get('input')!r})"


def describe_error(exc: ValidationError, where: str, model: type[BaseModel] | None = None) -> str:
    """One line for the first error of ``exc``: ``WHERE: KEY: what was expected (got VALUE)``.

    Args:
        exc: pydantic's error.
        where: what the line names first (a file, ``--set``, a class).
        model: the model validated (lists its fields for an unknown key).
    """
    err = exc.errors()[0]
    key = ".".join(str(p) for p in err.get("loc", ())) or "(config)"
    if err.get("type") == "extra_forbidden":
        name = model.__name__ if model is not None else exc.title
        fields = f"; expected one of {', '.join(sorted(model.model_fields))}" if model else ""
        return f"{where}: unknown key '{key}' for {name}{fields}"
    return f"{where}: {key}: {err.get('msg', 'invalid value')} (got {err.get('input')!r})"


def validate_config(cls: type[C], values: dict[str, Any], where: str = "config") -> C:
    """``cls(**values)``, a validation error turned into one :class:`ConfigError` line.

    Args:
        cls: a :class:`Config` subclass.
        values: field name -> value (JSON-like: lists stand for tuples).
        where: what the message names first (a file, ``--set``, the class).

    Returns:
        The validated config.
    """
    try:
        return cls.model_validate(values)
    except ValidationError as exc:
        raise ConfigError(describe_error(exc, where, cls)) from None


def _yaml_value(key: str, raw: str) -> Any:
    """``raw`` read as YAML; a YAML-1.1 exponent without a dot (``1e-3``) is a number too."""
    try:
        value = yaml.safe_load(raw)
    except yaml.YAMLError:
        raise ConfigError(f"--set {key}: could not read value '{raw}' as YAML") from None
    if isinstance(value, str):
        try:
            return float(value) if value.strip().lower() not in ("nan", "inf", "-inf") else value
        except ValueError:
            return value
    return value


def parse_overrides(overrides: list[str]) -> dict[str, Any]:
    """``["KEY=VALUE", ...]`` -> ``{KEY: value}`` with each VALUE read as YAML.

    Raises:
        ConfigError: an item without ``=`` or a value that is not YAML.
    """
    out: dict[str, Any] = {}
    for item in overrides:
        key, sep, raw = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ConfigError(f"--set {item}: expected KEY=VALUE")
        out[key] = _yaml_value(key, raw)
    return out


def _field_type(model: type[BaseModel], key: str) -> str:
    info = model.model_fields[key]
    return type_name(info.annotation)


def type_name(annotation: Any) -> str:
    """A short readable name of a field's type (``float``, ``int | None``, ``list[float]``)."""
    if isinstance(annotation, type) and not getattr(annotation, "__args__", None):
        return annotation.__name__
    text = str(annotation)
    return text.replace("typing.", "").replace("NoneType", "None")


def apply_overrides(config: C, overrides: list[str]) -> C:
    """``--set KEY=VALUE`` on ``config``: a validated copy with each KEY set to VALUE (YAML).

    A string given for a string field stays a string even when it reads as a number; every
    other value must be of the field's type, strictly (``1`` for a float is 1.0, a list for a
    tuple is the tuple, but ``true`` is no number, ``1`` no boolean, and ``null`` only where the
    field allows None). ``KEY`` must be a field; a dotted path (``a.b``) names no field of a
    flat config and is an unknown key.

    Raises:
        ConfigError: ``--set KEY: ...`` naming the key and what was expected (one line).
    """
    model = type(config)
    changes: dict[str, Any] = {}
    for item in overrides:
        key = item.partition("=")[0].strip()
        value = parse_overrides([item])[key]
        if key not in model.model_fields:
            raise ConfigError(
                f"--set {key}: unknown option of {model.__name__}; expected one "
                f"of {', '.join(sorted(model.model_fields))}"
            )
        if model.model_fields[key].annotation is str and not isinstance(value, str):
            value = item.partition("=")[2].strip()
        changes[key] = value
    try:  # JSON-mode strict: a list stands for a tuple, an int for a float, nothing else
        return model.model_validate_json(
            json.dumps({**config.model_dump(mode="json"), **changes}), strict=True
        )
    except (TypeError, ValueError) as exc:
        if not isinstance(exc, ValidationError):
            raise ConfigError(f"--set: a value that is not a YAML scalar or list: {exc}") from None
        err = exc.errors()[0]
        loc = tuple(err.get("loc", ())) or ("?",)
        key = str(loc[0])
        expected = _field_type(model, key) if key in model.model_fields else "a valid value"
        detail = (
            f" ({err.get('msg', 'invalid')} at {'.'.join(map(str, loc))})" if len(loc) > 1 else ""
        )
        raise ConfigError(
            f"--set {key}: expected {expected}, got {changes.get(key, err.get('input'))!r}{detail}"
        ) from None


def fields_table(model: type[BaseModel]) -> list[tuple[str, str, str, str]]:
    """``(field, type, default, description)`` per field of ``model``, for listings."""
    rows = []
    for name, info in model.model_fields.items():
        default = info.get_default(call_default_factory=True)
        rows.append((name, type_name(info.annotation), repr(default), info.description or ""))
    return rows
