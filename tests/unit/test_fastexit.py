"""rc2_core.fastexit: a finished program ends at once, with its status, its output and its atexit handlers."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_exit_process_keeps_status_output_and_atexit(tmp_path: Path) -> None:
    marker = tmp_path / "atexit.txt"
    code = textwrap.dedent(f"""
        import atexit, sys
        from rc2_core.fastexit import exit_process
        atexit.register(lambda: open({str(marker)!r}, "w").write("ran"))
        sys.stdout.write("buffered, no newline")  # still in the buffer when the process ends
        sys.stderr.write("err")
        exit_process(7)
        raise AssertionError("exit_process returned")
    """)
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert out.returncode == 7
    assert out.stdout == "buffered, no newline" and out.stderr == "err"
    assert marker.read_text() == "ran"


def test_non_daemon_threads_finish_before_the_atexit_handlers(tmp_path: Path) -> None:
    """The interpreter's own order: a running non-daemon thread is joined, then atexit runs."""
    log = tmp_path / "order.txt"
    code = textwrap.dedent(f"""
        import atexit, threading, time
        from rc2_core.fastexit import exit_process
        def work():
            time.sleep(0.3)
            open({str(log)!r}, "a").write("thread ")
        atexit.register(lambda: open({str(log)!r}, "a").write("atexit"))
        threading.Thread(target=work).start()
        exit_process(0)
    """)
    assert subprocess.run([sys.executable, "-c", code], cwd=ROOT, timeout=60).returncode == 0
    assert log.read_text() == "thread atexit"


def test_none_is_status_zero() -> None:
    code = "from rc2_core.fastexit import exit_process; exit_process(None)"
    assert subprocess.run([sys.executable, "-c", code], cwd=ROOT, timeout=60).returncode == 0
