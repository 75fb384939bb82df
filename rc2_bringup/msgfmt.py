"""Messages as ``ros2 topic echo`` prints them (YAML or CSV), without rosidl_runtime_py.

Field types come from ``get_fields_and_field_types()`` strings (``double``, ``double[3]``,
``sequence<double>``, ``sequence<double, 5>``, ``string``, ``string<=8``, ``geometry_msgs/Point``).
The rules, as ros2cli (Jazzy) applies them:

- arrays are YAML block lists; strings and arrays longer than ``truncate_length`` (128 by default,
  ``--full-length`` for none) are cut and end with ``...``;
- ``no_arr`` prints ``<sequence type: double, length: 2>`` / ``<array type: double[3]>`` /
  ``<sequence type: double[5], length: 2>`` instead of an array;
- ``no_str`` prints ``<string length: <5>>`` instead of a string;
- CSV is every leaf, depth first, joined by commas (arrays inline).
"""

from __future__ import annotations

import array
import re
import sys
from typing import Any

import yaml

DEFAULT_TRUNCATE_LENGTH = 128

_SEQ = re.compile(r"^sequence<(.+?)(?:,\s*(\d+))?>$")
_ARR = re.compile(r"^(.+)\[(\d+)\]$")


def _type_label(base: str) -> str:
    """Element type as ros2cli names it: ``geometry_msgs/Point`` -> ``geometry_msgs/msg/Point``."""
    base = re.sub(r"<=\d+$", "", base)
    if "/" in base and base.count("/") == 1:
        pkg, name = base.split("/")
        return f"{pkg}/msg/{name}"
    return base


def abbreviate(value: Any, field_type: str) -> str:
    """What ``--no-arr`` prints for an array field."""
    m = _SEQ.match(field_type)
    if m:
        base, bound = m.group(1), m.group(2)
        if bound:
            return f"<sequence type: {_type_label(base)}[{bound}], length: {len(value)}>"
        return f"<sequence type: {_type_label(base)}, length: {len(value)}>"
    m = _ARR.match(field_type)
    if m:
        return f"<array type: {_type_label(m.group(1))}[{m.group(2)}]>"
    return "unknown"


def _is_msg(value: Any) -> bool:
    return hasattr(value, "get_fields_and_field_types")


def _is_array(value: Any) -> bool:
    return isinstance(value, (list, tuple, array.array)) or (type(value).__module__ == "numpy" and hasattr(
        value, "tolist") and getattr(value, "ndim", 0) > 0)


def _scalar(value: Any) -> Any:
    if type(value).__module__ == "numpy" and hasattr(value, "item"):
        return value.item()
    return value


def to_plain(value: Any, field_type: str | None = None, truncate_length: int | None = None,
             no_arr: bool = False, no_str: bool = False) -> Any:
    """A message (or field value) as plain dicts / lists / scalars, with the echo options applied."""
    if _is_msg(value):
        return {name: to_plain(getattr(value, name), ftype, truncate_length, no_arr, no_str)
                for name, ftype in value.get_fields_and_field_types().items()}
    if isinstance(value, bytes):
        text = "".join(chr(c) for c in value)
        return text[:truncate_length] + "..." if truncate_length is not None and len(text) > truncate_length else text
    if isinstance(value, str):
        if no_str:
            return f"<string length: <{len(value)}>>"
        if truncate_length is not None and len(value) > truncate_length:
            return value[:truncate_length] + "..."
        return value
    if _is_array(value):
        if no_arr and field_type is not None:
            return abbreviate(value, field_type)
        items = list(value.tolist() if hasattr(value, "tolist") and not isinstance(value, (list, tuple)) else value)
        cut = truncate_length is not None and len(items) > truncate_length
        if cut:
            items = items[:truncate_length]
        out = [to_plain(v, None, truncate_length, no_arr, no_str) for v in items]
        return [*out, "..."] if cut else out
    return _scalar(value)


def to_yaml(value: Any, field_type: str | None = None, truncate_length: int | None = DEFAULT_TRUNCATE_LENGTH,
            no_arr: bool = False, no_str: bool = False, flow_style: bool = False) -> str:
    """YAML text of a message or field value, as ``ros2 topic echo`` prints it (before ``---``)."""
    plain = to_plain(value, field_type, truncate_length, no_arr, no_str)
    return yaml.dump(plain, allow_unicode=True, width=sys.maxsize, default_flow_style=flow_style, sort_keys=False)


def to_csv(value: Any, field_type: str | None = None, truncate_length: int | None = DEFAULT_TRUNCATE_LENGTH,
           no_arr: bool = False, no_str: bool = False) -> str:
    """One CSV line of a message or field value, as ``ros2 topic echo --csv`` prints it."""
    if _is_msg(value):
        return ",".join(to_csv(getattr(value, n), t, truncate_length, no_arr, no_str)
                        for n, t in value.get_fields_and_field_types().items())
    if _is_array(value) and not isinstance(value, bytes):
        if no_arr and field_type is not None:
            return abbreviate(value, field_type)
        parts: list[str] = []
        for i, v in enumerate(value):
            if truncate_length is not None and i >= truncate_length:
                parts.append("...")
                break
            parts.append(to_csv(v, None, truncate_length, no_arr, no_str))
        return ",".join(parts)
    if isinstance(value, str) and no_str:
        return f"<string length: <{len(value)}>>"
    if isinstance(value, str) and truncate_length is not None and len(value) > truncate_length:
        value = value[:truncate_length] + "..."
    return str(_scalar(value))


def field_type_of(msg: Any, path: list[str]) -> str | None:
    """The type string of the field at ``path`` in ``msg`` (None for the message itself)."""
    ftype = None
    cur = msg
    for part in path:
        ftype = cur.get_fields_and_field_types()[part]
        cur = getattr(cur, part)
    return ftype
