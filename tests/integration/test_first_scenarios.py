"""The first scenarios of 001 Task 1 (planar_2r: free swing, gravity compensation exact and with a
mass error), run through ``rc2 launch`` with a recorded bag (issue 3, First controller and scenarios).

Oracles: the total energy from RobotModel (free swing: dissipated by friction, non-increasing up to
integration error; 001 Task 1.2), the equilibrium of exact gravity compensation (001 eq. (17)), and
for the mass error an independent off-line integration of the same closed loop with RobotModel
(001 Task 1.3, Figure 5: "the arm is slowly swinging downwards").
"""

from __future__ import annotations

import math
import re
import subprocess
import sys

import numpy as np
import pytest

from rc2_bringup import bagio
from rc2_bringup.procs import group_alive
from rc2_control.model import RobotModel
from tests.integration.conftest import ROOT, STARTED_RE, launch_env

pytestmark = pytest.mark.integration

FRICTION = 0.1  # 001 Task 1.2: viscous friction 0.1 on both joints [N m s/rad]

# Free swing runs at 250 Hz for 10 s (2500 lockstep steps, a few wall seconds): the energy
# trend, not the last decimal, is under test. Off-line semi-implicit Euler at 250 Hz shows energy
# rising at most 0.011 J above its running minimum (integration error, O(dt) x 17 J energy scale);
# 0.05 J allows for the simulator's own integrator. A real energy source (a torque, wrong friction
# sign) adds joules per second.
SWING_RATE_HZ = 250.0
# The gravity-compensation runs keep their 5 s but also step at 250 Hz (1250 lockstep steps):
# equilibrium and the off-line comparison hold at any rate.
GC_RATE_HZ = 250.0
SWING_DURATION_S = 10.0
ENERGY_RISE_TOL_J = 0.05
# Hanging potential energy is -(m1 g rc1 + m2 g (L1 + rc2)) = -17.66 J from E(0) = 0; with Fv = 0.1
# about two thirds is gone after 10 s (off-line: E(10 s) = -11.6 J). At least half must be.
MIN_DISSIPATED_FRACTION = 0.5
# Averaged over the last 2 s the swing is centred on the hanging pose: off-line |mean q1 + pi/2| =
# 0.02 rad, |mean q2| = 0.004 rad at 10 s; 0.1 rad separates "settling hanging" from any other pose.
HANG_TOL_RAD = 0.1
# The recorded effort is the applied actuator torque (friction excluded): exactly zero for law zero.
ZERO_EFFORT_TOL = 1e-9

# Exact gravity compensation is an equilibrium: q moves only by round-off of tau = g(q) against
# the simulator's gravity (~1e-15 N m per step), far below 1e-6 rad in 5 s.
STILL_TOL_RAD = 1e-6
# Mass error: bag vs an off-line semi-implicit Euler integration of the same loop (same model, same
# step, friction from the velocity at the start of the step, as the simulator does). They agree to
# about 1e-8 rad (round-off accumulated over the run); 1e-6 rad leaves a margin of 100 and still
# rejects any difference in the scheme (an O(dt) phase error is ~5e-4 rad per step at 250 Hz).
OFFLINE_TOL_RAD = 1e-6
# 001 Fig. 5: the arm sinks "slowly": q1 goes down by a clear, not violent, amount in 5 s
# (off-line: -0.334 rad). Joint 1 must be below -0.1 rad and still moving down at the end.
SINK_MIN_RAD = 0.1
MASS_SCALE = (1.0, 0.995)  # believed m2 = 0.995 kg, true 1 kg (001 Task 1.3)


def energy(model: RobotModel, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    return np.array([model.kinetic_energy(a, b) + model.potential_energy(a) for a, b in zip(q, qd)])


def test_free_swing_settles_hanging_with_energy_non_increasing(run_scenario):
    res = run_scenario("planar_2r_free_swing", duration=SWING_DURATION_S, overrides={"sim.rate_hz": SWING_RATE_HZ})
    assert res.returncode == 0, res.stdout
    js = res.bag.joint_states()
    assert list(js.names) == ["joint1", "joint2"]
    n_expected = int(SWING_DURATION_S * SWING_RATE_HZ)
    assert len(js.t) >= n_expected, (len(js.t), n_expected)
    np.testing.assert_allclose(np.diff(js.t), 1.0 / SWING_RATE_HZ, atol=1e-9)  # lockstep: no step lost
    # the sim waited for the recorder too (expected_subscribers = controller + recorder): step 0 is in the bag
    assert js.t[0] == 0.0
    np.testing.assert_allclose(js.position[0], [0.0, 0.0], atol=1e-12)
    assert np.abs(js.effort).max() <= ZERO_EFFORT_TOL

    model = RobotModel.from_robot("planar_2r")
    e = energy(model, js.position, js.velocity)
    rise = e - np.minimum.accumulate(e)
    assert rise.max() <= ENERGY_RISE_TOL_J, f"energy rose by {rise.max():.4f} J at t = {js.t[rise.argmax()]:.3f} s"
    e_hang = model.potential_energy(np.array([-math.pi / 2, 0.0]))
    dissipated = (e[0] - e[-1]) / (e[0] - e_hang)
    assert dissipated >= MIN_DISSIPATED_FRACTION, (e[0], e[-1], e_hang)

    last = js.t >= js.t[-1] - 2.0
    assert abs(js.position[last, 0].mean() + math.pi / 2) <= HANG_TOL_RAD, js.position[last, 0].mean()
    assert abs(js.position[last, 1].mean()) <= HANG_TOL_RAD, js.position[last, 1].mean()
    # the swing is dying out: joint-1 oscillation is narrower in the last 2 s than in seconds 2-4
    early = (js.t >= 2.0) & (js.t < 4.0)
    assert np.ptp(js.position[last, 0]) < np.ptp(js.position[early, 0])


def test_exact_gravity_compensation_keeps_the_arm_still(run_scenario):
    res = run_scenario("planar_2r_gravity_compensation", overrides={"sim.rate_hz": GC_RATE_HZ})
    assert res.returncode == 0, res.stdout
    js = res.bag.joint_states()
    assert js.t[-1] >= 5.0 - 1e-9
    assert np.abs(js.position).max() <= STILL_TOL_RAD
    # the applied torque is 001 eq. (17) at q = 0: g (m2 (rc2 + L1) + m1 rc1), g m2 rc2
    g = 9.81
    expected = [g * (1.0 * (0.3 + 1.0) + 1.0 * 0.5), g * 1.0 * 0.3]
    np.testing.assert_allclose(js.effort[1:], np.tile(expected, (len(js.t) - 1, 1)), rtol=1e-6)


def test_mass_error_makes_the_arm_sink(run_scenario):
    res = run_scenario("planar_2r_gravity_compensation_mass_error", overrides={"sim.rate_hz": GC_RATE_HZ})
    assert res.returncode == 0, res.stdout
    js = res.bag.joint_states()
    true_model = RobotModel.from_robot("planar_2r")
    believed = true_model.with_mass_scale(list(MASS_SCALE))
    dt = 1.0 / GC_RATE_HZ
    np.testing.assert_allclose(np.diff(js.t), dt, atol=1e-9)
    q, qd = np.zeros(2), np.zeros(2)
    q_off = [q.copy()]
    for _ in range(len(js.t) - 1):  # semi-implicit Euler of M qdd + C qd + g = g_hat - Fv qd
        qdd = true_model.forward_dynamics(q, qd, believed.gravity(q) - FRICTION * qd)
        qd = qd + dt * qdd
        q = q + dt * qd
        q_off.append(q.copy())
    np.testing.assert_allclose(js.position, np.array(q_off), atol=OFFLINE_TOL_RAD)
    assert js.position[-1, 0] <= -SINK_MIN_RAD, js.position[-1]
    assert js.velocity[-1, 0] < 0.0  # still moving down
    after = js.t > 0.1
    assert (np.diff(js.position[after, 0]) < 0).all()  # joint 1 goes down monotonically


# `rc2 demo` must leave a readable bag and the three plots in DIR, and name them.
DEMO_TIMEOUT_S = 180.0


def test_demo_leaves_bag_and_plots(tmp_path):
    out = tmp_path / "demo"
    res = subprocess.run([sys.executable, "-m", "rc2_bringup.cli", "demo", "--out", str(out), "--duration", "1.0",
                          "--set", f"sim.rate_hz={SWING_RATE_HZ}"], cwd=ROOT, env=launch_env(),
                         capture_output=True, text=True, timeout=DEMO_TIMEOUT_S)
    assert res.returncode == 0, res.stdout + res.stderr
    assert not [p for _n, p in STARTED_RE.findall(res.stdout) if group_alive(int(p))]
    for name in ("joint_positions.png", "energy.png", "joint_torques.png"):
        png = out / name
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
        assert f"rc2 demo: plot {png}" in res.stdout
    assert f"rc2 demo: bag in {out / 'bag'}" in res.stdout
    with bagio.open_bag(out / "bag") as bag:
        js = bag.joint_states()
    assert js.t[-1] >= 1.0 - 1e-9 and re.search(r"clean run: exit status 0", res.stdout)
