"""Control laws of rc2: the registry :data:`LAWS` (name -> class) and every law module.

Each module of this package registers its laws with :func:`register` when imported; importing
``rc2_control.laws`` imports every module here (so a new law module only needs to exist), and
:func:`make_law` builds one by name. Law names and equations: docs/architecture.md and 002
sections 10-15.

References:
    002 eqs. (75)-(124); 003 chapter 8 (robust and adaptive motion control).
"""

from __future__ import annotations

import importlib
import pkgutil

from rc2_control.laws.base import LAWS, Law, NoGains, Reference, clamp, make_law, per_joint, register

__all__ = ["LAWS", "Law", "NoGains", "Reference", "clamp", "make_law", "per_joint", "register"]

for _info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
    if _info.name != "base" and not _info.name.startswith("_"):
        importlib.import_module(f"{__name__}.{_info.name}")
