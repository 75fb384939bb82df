"""End a program whose work is done without the interpreter's teardown.

When a node's ``main`` returns, its bag is closed, its files are written and its rclpy context is
shut down. What Python would still do — collect every module's objects (rclpy, pybullet,
pinocchio, numpy) — takes 0.2–0.3 s of CPU per process, and it lies on the critical path of every
launched run (the orchestrator waits for each child to exit). :func:`exit_process` does what the
interpreter's exit does first — join the non-daemon threads, then run the ``atexit`` handlers —
flushes stdout and stderr and ends the process with the status. (Running the atexit handlers
before the threads were joined crashed one simulator exit in twenty with SIGSEGV.)

Only ``if __name__ == "__main__"`` blocks call it, never a ``main`` that a test calls in-process.
"""

from __future__ import annotations

import atexit
import os
import sys
import threading
from typing import NoReturn


def exit_process(status: int | None) -> NoReturn:
    """Join the non-daemon threads, run the atexit handlers, flush stdio and exit with ``status`` (None = 0)."""
    code = 0 if status is None else int(status)
    try:
        # the order of the interpreter's own exit: join the non-daemon threads, then the atexit handlers
        threading._shutdown()  # type: ignore[attr-defined]
        atexit._run_exitfuncs()
    finally:
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except Exception:  # a closed pipe: nothing more can be said
                pass
        os._exit(code)
