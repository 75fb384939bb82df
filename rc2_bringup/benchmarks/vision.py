"""``rc2 bench vision``: feature extraction and pose time per rendered frame, and a four-point IBVS side by side.

Measured in one run (no ROS):

- a :class:`rc2_sim.targets.PlanarTarget` rendered by pybullet at 320x240 and 640x480: render time,
  blob extraction time (:class:`rc2_vision.features.BlobDetector`) and pose time
  (:func:`rc2_vision.pose.pose_from_discs`) per frame (median), and the extraction/render ratio;
- the canned four-point IBVS problem of machinevision-toolbox-python (``IBVS.Example``: a 0.5 m
  square 3 m away, L at the current features with the depth fixed at 3 m, gain 0.08 per
  iteration, stop at ||e|| < 0.5 px) solved by :class:`rc2_vision.control.IBVS` and, when the
  package is installed, by its ``IBVS`` class: iterations to converge, against the ideal count
  ln(||e0|| / 0.5) / -ln(1 - 0.08), time per iteration and the ratio, and the distance between the
  two final camera poses;
- the whole servo loop in lockstep (``rc2 launch scara_ibvs --no-record``: sim at 500 Hz, images at
  25 Hz, feature_extractor and visual_servo answering every state): sim seconds per wall second.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from rc2_core.robots import load_robot_spec
from rc2_sim.camera import PinholeCamera, pose_matrix
from rc2_sim.physics import Simulation
from rc2_sim.targets import PlanarTarget
from rc2_vision.camera_model import Intrinsics, transform_points
from rc2_vision.control import IBVS, integrate_pose
from rc2_vision.features import BlobDetector, colours_from_rgba
from rc2_vision.pose import pose_from_discs


def _median_s(fn: Callable[[], Any], n: int) -> float:
    times = []
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def bench_frames(frames: int) -> list[dict[str, Any]]:
    half, radius = 0.08, 0.015
    target = PlanarTarget(position=(2.05, 0.02, 0.0), rpy=(0.2, -0.1, 0.7), disc_radius=radius,
                          points=((half, half), (-half, half), (-half, -half), (half, -half)), plate_size=(0.2, 0.2))
    T_wc = pose_matrix((2.0, 0.0, 0.5), (math.pi, 0.0, 0.0))
    det = BlobDetector(colours_from_rgba(target.colours))
    rows = []
    with Simulation(load_robot_spec("pendulum").urdf_path, targets=[target]) as sim:
        sim.reset(np.array([-math.pi / 2]), np.zeros(1))
        for w, h in ((320, 240), (640, 480)):
            cam = PinholeCamera(w, h, 0.9375 * w, 0.9375 * w, w / 2, h / 2)
            K = Intrinsics.from_K(cam.K)
            rgb, _ = sim.render(cam, T_wc)
            uv = det.points(rgb)
            assert uv is not None, "target not visible"
            render_s = _median_s(lambda cam=cam: sim.render(cam, T_wc), frames)  # type: ignore[misc]
            extract_s = _median_s(lambda rgb=rgb: det.detect(rgb), frames)  # type: ignore[misc]
            xy = K.to_normalized(uv)
            pose_s = _median_s(lambda xy=xy: pose_from_discs(np.array(target.points), xy, radius), frames)  # type: ignore[misc]
            err = float(np.abs(uv - cam.project_world(T_wc, target.world_points())).max())
            rows.append({"size": f"{w}x{h}", "render_ms": 1e3 * render_s, "extract_ms": 1e3 * extract_s,
                         "pose_ms": 1e3 * pose_s, "extract_over_render": extract_s / render_s, "max_err_px": err})
    return rows


# machinevision-toolbox-python's IBVS.Example, restated: points, poses, depth, gain, stop
F_PX, PP, SIDE, GAIN, DEPTH, ETERM = 800.0, (500.0, 500.0), 0.5, 0.08, 3.0, 0.5


def _example_points() -> np.ndarray:
    h = SIDE / 2
    return np.array([[-1 - h, -1 - h, 2.0], [-1 - h, -1 + h, 2.0], [-1 + h, -1 + h, 2.0], [-1 + h, -1 - h, 2.0]])


def ours(max_iter: int) -> dict[str, Any]:
    K = Intrinsics(F_PX, F_PX, *PP)
    P = _example_points()
    T = pose_matrix((1.0, 1.0, -3.0), (0.0, 0.0, 0.6))
    T_d = pose_matrix((0.0, 0.0, 1.0), (0.0, 0.0, 0.0))
    s_star = K.to_normalized(K.project(transform_points(np.linalg.inv(T_d), P)))
    law = IBVS(gain=GAIN, mode="current")
    e0 = None
    t0 = time.perf_counter()
    it = 0
    for it in range(1, max_iter + 1):  # noqa: B007
        uv = K.project(transform_points(np.linalg.inv(T), P))
        e = np.linalg.norm(uv - K.to_pixels(s_star))
        e0 = e if e0 is None else e0
        if e < ETERM:
            break
        T = integrate_pose(T, law.camera_twist(K.to_normalized(uv), [DEPTH] * 4, s_star, [DEPTH] * 4), 1.0)
    dt = time.perf_counter() - t0
    assert e0 is not None
    return {"iterations": it, "s_per_iter": dt / it, "T": T, "e0": float(e0)}


def theirs(max_iter: int) -> dict[str, Any] | None:
    try:
        from machinevisiontoolbox import IBVS as MvtbIBVS
        from machinevisiontoolbox import CentralCamera, mkgrid
        from spatialmath import SE3
    except Exception as exc:  # the package is optional
        sys.stdout.write(f"machinevision-toolbox-python not usable here ({type(exc).__name__}: {exc})\n")
        return None
    camera = CentralCamera.Default(name="")
    P = mkgrid(2, SIDE, pose=SE3.Trans(-1, -1, 2))
    ibvs = MvtbIBVS(camera, P=P, pose_0=SE3(1, 1, -3) * SE3.Rz(0.6), pose_d=SE3(0, 0, 1), depth=DEPTH,
                    lmbda=GAIN, eterm=ETERM, graphics=False)
    ibvs.init()
    t0 = time.perf_counter()
    it = 0
    for it in range(1, max_iter + 1):
        if ibvs.step(it - 1) != 0:
            break
    dt = time.perf_counter() - t0
    return {"iterations": it, "s_per_iter": dt / it, "T": np.array(camera.pose.A), "K": np.array(camera.K)}


def bench_lockstep(scenario: str = "scara_ibvs") -> dict[str, float] | None:
    """Run a vision scenario without recording; parse the launcher's real-time factor."""
    import re
    import subprocess

    proc = subprocess.run([sys.executable, "-m", "rc2_bringup.cli", "launch", scenario, "--no-record"],
                          capture_output=True, text=True, timeout=300, check=False)
    # "duration reached: sim time 3.000 s after 35.11 s wall, real-time factor 0.104"
    m = re.search(r"sim time ([\d.]+) s after ([\d.]+) s wall, real-time factor ([\d.]+)", proc.stdout + proc.stderr)
    if proc.returncode != 0 or m is None:
        sys.stdout.write(f"  lockstep run of {scenario} failed (exit {proc.returncode})\n")
        return None
    return {"sim_s": float(m.group(1)), "wall_s": float(m.group(2)), "rtf": float(m.group(3))}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="rc2 bench vision", description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--frames", type=int, default=30, help="frames per image size (median time)")
    ap.add_argument("--max-iter", type=int, default=500, help="IBVS iteration bound")
    ap.add_argument("--no-lockstep", action="store_true", help="skip the lockstep scara_ibvs run (~15 s)")
    args = ap.parse_args(argv)

    sys.stdout.write("rc2 bench vision: rendered target, 4 discs (median per frame)\n")
    sys.stdout.write(f"{'size':>9s} {'render ms':>10s} {'extract ms':>11s} {'pose ms':>8s} {'extract/render':>15s} "
                     f"{'max err px':>11s}\n")
    for r in bench_frames(args.frames):
        sys.stdout.write(f"{r['size']:>9s} {r['render_ms']:10.2f} {r['extract_ms']:11.2f} {r['pose_ms']:8.2f} "
                         f"{r['extract_over_render']:15.2f} {r['max_err_px']:11.3f}\n")

    a = ours(args.max_iter)
    ideal = math.log(a["e0"] / ETERM) / -math.log(1.0 - GAIN)
    sys.stdout.write("\nfour-point IBVS (machinevision-toolbox IBVS.Example problem)\n")
    sys.stdout.write(f"  rc2_vision: {a['iterations']} iterations (ideal exponential {ideal:.1f}), "
                     f"{1e6 * a['s_per_iter']:.1f} us/iteration\n")
    b = theirs(args.max_iter)
    if b is not None:
        if not np.allclose(b["K"], Intrinsics(F_PX, F_PX, *PP).K):
            sys.stdout.write(f"  note: its default camera K = {b['K'].tolist()} differs from the one assumed here\n")
        dp = float(np.linalg.norm(a["T"][:3, 3] - b["T"][:3, 3]))
        sys.stdout.write(f"  machinevision-toolbox: {b['iterations']} iterations, {1e6 * b['s_per_iter']:.1f} "
                         f"us/iteration\n  time ratio (toolbox / rc2_vision): {b['s_per_iter'] / a['s_per_iter']:.1f}; "
                         f"final camera positions {1e3 * dp:.3f} mm apart\n")
    if not args.no_lockstep:
        lk = bench_lockstep()
        if lk is not None:
            sys.stdout.write(f"\nlockstep servo loop (scara_ibvs, 500 Hz states, 25 Hz images): {lk['sim_s']:.2f} "
                             f"sim s in {lk['wall_s']:.2f} s wall after the first /clock, {lk['rtf']:.3f}x real "
                             f"time, {500.0 * lk['rtf']:.0f} answered states per wall second\n")
    return 0


if __name__ == "__main__":
    from rc2_core.fastexit import exit_process

    exit_process(main())
