"""rosutil.run_node: a SIGINT that breaks rclpy's conversion of a taken message is a clean stop, not a fault.

pybind11 turns the KeyboardInterrupt raised inside ``take_message`` into ``RuntimeError: Unable to convert
call argument``, while rclpy's own handler has not yet shut the context down. Two launched nodes exited 1
that way in one run. The spin below does what that race does, in a real process.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

from tests.support import domain_id

ROOT = Path(__file__).resolve().parents[2]
DOMAIN = domain_id(97)

PROGRAM = textwrap.dedent("""
    import os, signal, sys, time
    import rclpy
    from rclpy.node import Node
    from rc2_core import rosutil

    def spin(node):
        if sys.argv[1] == "sigint":
            try:
                os.kill(os.getpid(), signal.SIGINT)
                time.sleep(1.0)  # the KeyboardInterrupt is raised here
            except KeyboardInterrupt:
                pass
            # the race: rclpy's own handler shuts the context down from another thread, later; the
            # conversion error is caught while rclpy.ok() still says True
        rclpy.ok = lambda *args, **kwargs: True
        raise RuntimeError("Unable to convert call argument '0' to Python object")  # what pybind11 makes of it

    sys.exit(rosutil.run_node(lambda: Node("sigint_probe"), ["probe"], spin=spin))
""")


def run(case: str) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, ROS_DOMAIN_ID=str(DOMAIN), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", PYTHONPATH=str(ROOT))
    return subprocess.run([sys.executable, "-c", PROGRAM, case], cwd=ROOT, env=env, capture_output=True, text=True,
                          timeout=60)


def test_the_conversion_error_of_a_sigint_is_a_clean_exit() -> None:
    out = run("sigint")
    assert out.returncode == 0, out.stderr


def test_the_same_error_without_a_signal_is_still_raised() -> None:
    out = run("fault")
    assert out.returncode == 1 and "Unable to convert call argument" in out.stderr
