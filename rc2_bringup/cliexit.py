"""Quiet, conventional exits for every ``rc2`` command: SIGTERM, SIGHUP, Ctrl-C and a closed pipe.

A command killed by a signal or writing into a closed pipe (``rc2 scenarios | head -2``,
``rc2 topic echo /joint_states | head -1``) ends without a traceback and with the status a shell
gives a process killed by that signal, 128 + N:

=========================  ======
what happened              status
=========================  ======
SIGINT (Ctrl-C)            130
SIGTERM                    143
SIGHUP (terminal closed)   129
stdout closed (EPIPE)      141
=========================  ======

:func:`run_quietly` wraps a command's ``main``. Python-level handlers for SIGTERM and SIGHUP raise
:class:`Terminated` (a ``SystemExit``), so ``finally`` blocks still run: nodes are destroyed and
files closed. A command that installs its own handlers (the recorder) replaces these for its
lifetime; the commands that run nodes under rclpy's handlers (:data:`NODE_COMMANDS`) get none.
Short-lived CLI nodes init rclpy without its signal handlers
(:func:`rc2_bringup.topic_cli.cli_node`), so that rclpy cannot turn a SIGTERM into an
``ExternalShutdownException`` traceback.
"""

from __future__ import annotations

import os
import signal
import sys
from collections.abc import Callable
from types import FrameType

EPIPE_STATUS = 128 + signal.SIGPIPE

# commands that run ROS nodes with rclpy's own signal handling (which chains to a Python handler
# installed before it and would turn its clean SIGTERM exit into 143): no SIGTERM/SIGHUP handler
NODE_COMMANDS = frozenset({"sim", "launch", "demo", "view"})


class Terminated(SystemExit):
    """Raised in the main thread by SIGTERM / SIGHUP; its code is 128 + the signal number."""

    def __init__(self, signum: int) -> None:
        super().__init__(128 + signum)
        self.signum = signum


def _raise_terminated(signum: int, _frame: FrameType | None) -> None:
    raise Terminated(signum)


def _silence_stdout() -> None:
    """Point fd 1 at /dev/null so that the interpreter's last flush cannot fail again."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError, AttributeError):
        pass


def install_handlers() -> dict[int, object]:
    """SIGTERM and SIGHUP -> :class:`Terminated`; returns the previous handlers."""
    old: dict[int, object] = {}
    for sig in (signal.SIGTERM, signal.SIGHUP):
        try:
            old[sig] = signal.signal(sig, _raise_terminated)
        except (ValueError, OSError):  # not the main thread
            pass
    return old


def run_quietly(main: Callable[[], int | None], handle_signals: bool = True) -> int:
    """Run ``main()`` and return its status, or 128 + N after signal N / a closed stdout.

    Args:
        main: the command.
        handle_signals: install the SIGTERM / SIGHUP handlers (False for :data:`NODE_COMMANDS`).
    """
    if handle_signals:
        install_handlers()
    try:
        try:
            status = int(main() or 0)
        finally:
            # the command's own output is flushed here, inside the guard, not at interpreter exit
            sys.stdout.flush()
    except BrokenPipeError:
        _silence_stdout()
        return EPIPE_STATUS
    except KeyboardInterrupt:
        return 128 + signal.SIGINT
    except Terminated as exc:
        return int(exc.code)  # type: ignore[arg-type]
    except Exception as exc:
        if type(exc).__name__ == "ExternalShutdownException":  # rclpy's context shut down by a signal
            return 128 + signal.SIGTERM
        raise
    return status
