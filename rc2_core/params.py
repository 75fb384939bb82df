"""Parameter dataclass fields with descriptions and validation rules (pure, no ROS).

A node's parameters, and a control law's gains, are one frozen dataclass whose fields are made
with :func:`param`; :func:`validate_fields` checks them. The node layer
(``rc2_core.rosutil.declare_params``) turns the same metadata into ROS parameter descriptors.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from typing import Any


def param(default: Any, description: str, *, low: float | None = None, high: float | None = None,
          choices: Sequence[Any] | None = None, dynamic: bool = False) -> Any:
    """A dataclass field carrying a parameter's description and validation rule.

    Use inside a frozen dataclass: ``rate_hz: float = param(1000.0, "physics rate [Hz]", low=1)``.
    Lists are given as tuples (immutable defaults); ``low``/``high`` apply to every element.
    ``dynamic``: the node applies a change at run time (after the same validation as at start-up);
    every other parameter is declared read-only.
    """
    meta = {"description": description, "low": low, "high": high, "choices": choices, "dynamic": dynamic}
    return dataclasses.field(default=default, metadata=meta)


def validate_fields(obj: Any) -> None:
    """Check every field of a parameter dataclass against its :func:`param` rule.

    Raises:
        ValueError: naming the field, its value and the rule it breaks.
    """
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        low, high, choices = f.metadata.get("low"), f.metadata.get("high"), f.metadata.get("choices")
        values = value if isinstance(value, (tuple, list)) else (value,)
        for v in values:
            if isinstance(v, (int, float)) and not isinstance(v, bool):
                if v != v:  # NaN
                    raise ValueError(f"'{f.name}' is NaN")
                if low is not None and v < low:
                    raise ValueError(f"'{f.name}' = {v} is below its minimum {low}")
                if high is not None and v > high:
                    raise ValueError(f"'{f.name}' = {v} is above its maximum {high}")
        if choices is not None and value not in choices:
            raise ValueError(f"'{f.name}' = {value!r} is not one of {list(choices)}")


def from_flat(cls: type[Any], params: Mapping[str, Any], prefix: str = "") -> Any:
    """Build the parameter dataclass ``cls`` from flat ROS parameters (``{"gains.kp": [1.0]}``, lists as tuples).

    Fields not in ``params`` keep their defaults; ints become floats where the field is a float.

    Raises:
        ValueError: a value breaks its rule (see :func:`validate_fields`).
    """
    kwargs: dict[str, Any] = {}
    for f in dataclasses.fields(cls):
        if prefix + f.name not in params:
            continue
        v = params[prefix + f.name]
        if isinstance(v, list):
            v = tuple(float(x) if isinstance(x, int) and not isinstance(x, bool) and isinstance(f.default, tuple)
                      and f.default and isinstance(f.default[0], float) else x for x in v)
        elif isinstance(f.default, float) and isinstance(v, int) and not isinstance(v, bool):
            v = float(v)
        kwargs[f.name] = v
    obj = cls(**kwargs)
    validate_fields(obj)
    return obj
