"""pybullet, imported without its build banner.

pybullet's C extension prints "pybullet build time: ..." on stderr when it is first imported; in a
node's output (prefixed and recorded by the launcher), in ``rc2 sim --help`` and in benchmark tables
that line is noise. The banner is written by C code, so Python's ``sys.stderr`` cannot hide it:
file descriptor 2 is pointed at /dev/null for the import, with the C buffers flushed on both sides
so that nothing else is lost or reordered. An import error still surfaces (Python raises it after
the descriptor is restored).
"""

from __future__ import annotations

import ctypes
import os
import sys
from typing import Any


def _import_quietly() -> Any:
    try:
        libc: Any = ctypes.CDLL(None)
        saved = os.dup(2)
    except OSError:  # no libc handle or no fd 2: import normally
        import pybullet

        return pybullet
    sys.stderr.flush()
    libc.fflush(None)
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 2)
    try:
        import pybullet
    finally:
        libc.fflush(None)
        os.dup2(saved, 2)
        os.close(saved)
        os.close(devnull)
    return pybullet


pb: Any = _import_quietly()
