"""Child processes of the launcher: spawn, prefix output, signal, escalate, reap.

Each node runs as ``python -m rc2_bringup.procs MODULE --ros-args ...``: the small runner below
asks the kernel to kill it if the launcher dies (``prctl(PR_SET_PDEATHSIG)``), then imports the
node module and calls its ``main(argv)``. Every child gets its own session (process group), so a
terminal Ctrl-C reaches only the launcher, which forwards SIGINT and escalates to SIGTERM and
SIGKILL itself, to the whole group.
"""

from __future__ import annotations

import ctypes
import faulthandler
import importlib
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Sequence
from typing import IO

PR_SET_PDEATHSIG = 1
PARENT_PID_ENV = "RC2_LAUNCH_PID"
DEATH_SIGNAL_ENV = "RC2_DEATH_SIGNAL"
READY_FD_ENV = "RC2_READY_FD"  # the runner writes one byte here once its signal handlers are in place


def _ignore_sigint() -> None:
    """preexec_fn: the child starts with SIGINT ignored (inherited through exec), so that a Ctrl-C that
    lands while Python itself is still starting cannot kill it with a traceback; the runner takes over."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    # and with SIGTERM in its default disposition and both unblocked, whatever the launcher inherited
    # (a launcher started by a worker pool may have them ignored or blocked)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT, signal.SIGTERM})


class OutputSink:
    """Thread-safe line writer shared by the launcher and the output threads of its children."""

    def __init__(self, stream: IO[str] | None = None) -> None:
        self._stream = stream if stream is not None else sys.stdout
        self._lock = threading.Lock()

    def line(self, prefix: str, text: str) -> None:
        with self._lock:
            try:
                self._stream.write(f"[{prefix}] {text.rstrip()}\n")
                self._stream.flush()
            except (ValueError, OSError):  # stream closed at interpreter exit
                pass


class Child:
    """One node process (re-created on each respawn)."""

    def __init__(self, name: str, argv: Sequence[str], env: dict[str, str], sink: OutputSink,
                 cwd: str | None = None) -> None:
        self.name = name
        self.argv = list(argv)
        self.env = env
        self.cwd = cwd
        self.sink = sink
        self.proc: subprocess.Popen[bytes] | None = None
        self._reader: threading.Thread | None = None
        self.started_at = 0.0
        self._ready_r = -1  # read end of the readiness pipe
        self._ready = False
        self._pending_sigint = False

    def start(self) -> int:
        """Spawn the process (from the main thread: PDEATHSIG follows the spawning thread)."""
        r, w = os.pipe()
        os.set_blocking(r, False)
        self._ready_r, self._ready, self._pending_sigint = r, False, False
        try:
            self.proc = subprocess.Popen(
                self.argv, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                env={**self.env, READY_FD_ENV: str(w)}, cwd=self.cwd, start_new_session=True, close_fds=True,
                pass_fds=(w,), preexec_fn=_ignore_sigint,
            )
        finally:
            os.close(w)
        self.started_at = time.monotonic()
        self._reader = threading.Thread(target=self._pump, args=(self.proc.stdout,), daemon=True,
                                        name=f"out-{self.name}")
        self._reader.start()
        return self.proc.pid

    def _pump(self, stream: IO[bytes] | None) -> None:
        if stream is None:
            return
        for raw in iter(stream.readline, b""):
            self.sink.line(self.name, raw.decode("utf-8", "replace"))
        stream.close()

    @property
    def pid(self) -> int:
        return self.proc.pid if self.proc is not None else -1

    def poll(self) -> int | None:
        return None if self.proc is None else self.proc.poll()

    def running(self) -> bool:
        return self.proc is not None and self.proc.poll() is None

    def ready(self) -> bool:
        """True once the runner has its signal handlers (or the child is gone)."""
        if self._ready:
            return True
        try:
            data = os.read(self._ready_r, 1)
        except BlockingIOError:
            return False
        except OSError:
            data = b""
        self._ready = True  # a byte, or EOF: the child is up, or gone
        os.close(self._ready_r)
        del data
        return True

    def deliver_pending(self) -> None:
        """Send a SIGINT that was held back while the child was still starting."""
        if self._pending_sigint and self.ready():
            self._pending_sigint = False
            self.signal(signal.SIGINT)

    def signal(self, sig: int) -> None:
        """Send ``sig`` to the child's whole process group (falls back to the child alone).

        A SIGINT to a child that is still starting (its interpreter ignores SIGINT until the runner's
        handlers are in place) is held back and delivered by :meth:`deliver_pending` once it is ready.
        """
        if self.proc is None:
            return
        if sig == signal.SIGINT and not self.ready():
            self._pending_sigint = True
            return
        try:
            os.killpg(self.proc.pid, sig)
        except (ProcessLookupError, PermissionError):
            try:
                self.proc.send_signal(sig)
            except ProcessLookupError:
                pass

    def dump_stacks(self) -> bool:
        """Ask a started child for the Python stacks of all its threads (SIGUSR1: the runner's faulthandler
        writes them to its stderr, which reaches the launcher's log). Works while the child is blocked in C
        code, where its own signal handlers cannot run. True if asked."""
        if self.proc is None or not self.ready() or self.proc.poll() is not None:
            return False  # before the runner registered the handler, SIGUSR1 would kill the child
        try:
            self.proc.send_signal(signal.SIGUSR1)
        except ProcessLookupError:
            return False
        return True

    def kill_group_leftovers(self) -> bool:
        """SIGKILL anything still in the child's process group once the child is gone; True if any."""
        if self.proc is None or not group_alive(self.proc.pid):
            return False
        try:
            os.killpg(self.proc.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            return False
        return True

    def join_output(self, timeout_s: float = 2.0) -> None:
        if self._reader is not None:
            self._reader.join(timeout_s)


def group_alive(pgid: int) -> bool:
    """True while any process of the process group ``pgid`` exists (zombies excluded)."""
    try:
        os.killpg(pgid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    # killpg succeeds on zombies too: check their state in /proc
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat") as f:
                fields = f.read().rsplit(")", 1)[1].split()
        except OSError:
            continue
        state, pgrp = fields[0], int(fields[2])
        if pgrp == pgid and state != "Z":
            return True
    return False


def describe_status(code: int) -> str:
    if code < 0:
        try:
            return f"killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"killed by signal {-code}"
    return f"exit code {code}"


def signal_name(sig: int) -> str:
    return signal.Signals(sig).name


def wait_all(children: Sequence[Child], timeout_s: float, stop_early: Callable[[], bool] | None = None) -> bool:
    """Wait until every child has exited or ``timeout_s`` passed; True if all exited."""
    deadline = time.monotonic() + timeout_s
    while True:
        for c in children:
            c.deliver_pending()
        if all(c.poll() is not None for c in children):
            return True
        if time.monotonic() >= deadline or (stop_early is not None and stop_early()):
            return all(c.poll() is not None for c in children)
        time.sleep(0.02)


# --- the runner inside each child -----------------------------------------------------------------


def _set_parent_death_signal(sig: int) -> None:
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(PR_SET_PDEATHSIG, sig, 0, 0, 0)
    except (OSError, AttributeError):
        return
    parent = os.environ.get(PARENT_PID_ENV)
    if parent and os.getppid() != int(parent):  # the launcher died before prctl: go now
        os._exit(1)


def run(argv: Sequence[str]) -> int:
    """``python -m rc2_bringup.procs MODULE [ARGS...]``: run ``MODULE.main(ARGS)``."""
    if not argv:
        sys.stderr.write("usage: python -m rc2_bringup.procs MODULE [ARGS...]\n")
        return 2
    # a child that does not stop can be asked where it is stuck (Child.dump_stacks), even inside C code
    faulthandler.register(signal.SIGUSR1, all_threads=True)
    death = os.environ.get(DEATH_SIGNAL_ENV, "SIGKILL")
    _set_parent_death_signal(int(getattr(signal, death, signal.SIGKILL)))
    # A SIGINT or SIGTERM while the node is still importing (a second or more on a loaded machine) ends
    # the process quietly with the conventional status, not with a KeyboardInterrupt traceback; the
    # node's own main() installs its handlers once it runs.
    stop = {"sig": 0}

    def early(signum: int, _frame: object) -> None:
        stop["sig"] = signum
        raise KeyboardInterrupt

    previous = {s: signal.signal(s, early) for s in (signal.SIGINT, signal.SIGTERM)}
    if previous.get(signal.SIGINT) == signal.SIG_IGN:  # started ignoring it (see _ignore_sigint)
        previous[signal.SIGINT] = signal.default_int_handler
    ready_fd = os.environ.pop(READY_FD_ENV, "")
    if ready_fd.isdigit():
        try:
            os.write(int(ready_fd), b"1")
            os.close(int(ready_fd))
        except OSError:
            pass
    try:
        module = importlib.import_module(argv[0])
    except BaseException:
        if stop["sig"]:  # interrupted mid-import: a library may turn the KeyboardInterrupt into an ImportError
            return 128 + stop["sig"]
        raise
    finally:
        for s, h in previous.items():
            signal.signal(s, h)
    main = getattr(module, "main", None)
    if not callable(main):
        sys.stderr.write(f"error: module {argv[0]} has no main(argv)\n")
        return 2
    sys.argv = [argv[0], *argv[1:]]
    try:
        return int(main(list(argv[1:])) or 0)
    except KeyboardInterrupt:  # between rclpy.init and the node's own handlers
        return 128 + signal.SIGINT


if __name__ == "__main__":
    from rc2_core.fastexit import exit_process

    exit_process(run(sys.argv[1:]))
