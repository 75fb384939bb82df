"""PNG plots of motion planning (003 Fig. S12.3 style): roadmap/tree and path in C, stroboscopic arm motion.

``python -m rc2_bringup.plots_planning BAG_DIR OUT_DIR [--planner rrt]`` draws the ``planar_2r_prm``
(or ``planar_2r_rrt``) run of a bag (``/planner/cspace_path`` and ``/joint_states``) among the Fig.
S12.3 obstacles, with the roadmap (tree) rebuilt from the scenario's seed and parameters:
``cspace.png`` (C-obstacle raster, roadmap edges, planned path and executed motion on the torus
[-pi, pi)^2) and ``workspace.png`` (obstacles and the arm every ~0.1 s).
``--planner unicycle | apf | grid`` draws the base scenarios ``diffdrive_rrt`` (``tree.png``: tree rebuilt
from the seed, plan, executed path; ``motion.png``), ``diffdrive_apf_laser`` (``motion.png``: potential
contours, stroboscopic disc robot) and ``grid_navigation_function`` (``navigation_function.png``).
``python -m rc2_bringup.plots_planning ch12 OUT_DIR`` draws the pure-layer figures: unicycle RRT
(003 Fig. S12.4), APF local minimum and escape (Fig. S12.5), navigation function (Fig. S12.7).
"""

from __future__ import annotations

import argparse
import itertools
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.patches import Circle as CirclePatch
from matplotlib.patches import Polygon as PolygonPatch

from rc2_planning.cspace import Circle, CSpaceGrid, PlanarArm, Polygon, torus_difference, wrap_angle

__all__ = ["main", "mobile_plots_from_bag", "plot_chapter12", "plot_cspace", "plot_workspace", "plots_from_bag"]


def _torus_polyline(ax: Axes, Q: np.ndarray, **kw: Any) -> None:
    """Draw an unwrapped configuration curve on [-pi, pi)^2, broken where it wraps."""
    W = wrap_angle(Q)
    jumps = np.flatnonzero(np.any(np.abs(np.diff(W, axis=0)) > math.pi, axis=1)) + 1
    for k, part in enumerate(np.split(W, jumps)):
        opts = dict(kw) if k == 0 else {key: v for key, v in kw.items() if key != "label"}
        ax.plot(part[:, 0], part[:, 1], **opts)


def plot_cspace(path_png: str | Path, arm: PlanarArm, nodes: np.ndarray | None = None,
                edges: np.ndarray | None = None, path: np.ndarray | None = None,
                executed: np.ndarray | None = None, cells: int = 200) -> Path:
    """C-obstacle raster, roadmap/tree edges (short way round), planned path (waypoints densified), executed motion."""
    grid = CSpaceGrid.build(arm, cells)
    fig, ax = plt.subplots(figsize=(6, 6))
    ext = (-math.pi, math.pi, -math.pi, math.pi)
    ax.imshow(grid.occupied.T, origin="lower", extent=ext, cmap="Greys", alpha=0.6, interpolation="nearest")
    if nodes is not None and edges is not None and len(edges):
        for i, j in edges:
            seg = np.vstack([nodes[i], nodes[i] + torus_difference(nodes[i], nodes[j])])
            _torus_polyline(ax, np.linspace(seg[0], seg[1], 8), color="tab:blue", lw=0.4, alpha=0.5)
        ax.plot(wrap_angle(nodes[:, 0]), wrap_angle(nodes[:, 1]), ".", color="tab:blue", ms=2)
    if path is not None:
        dense = np.vstack([np.linspace(a, b, 50) for a, b in itertools.pairwise(path)])
        _torus_polyline(ax, dense, color="0.35", lw=4, label="path")
        ax.plot(wrap_angle(path[0, 0]), wrap_angle(path[0, 1]), "go", ms=8, label="start")
        ax.plot(wrap_angle(path[-1, 0]), wrap_angle(path[-1, 1]), "r*", ms=12, label="goal")
    if executed is not None:
        _torus_polyline(ax, executed, color="tab:orange", lw=1.2, label="executed")
    ax.set_xlim(-math.pi, math.pi)
    ax.set_ylim(-math.pi, math.pi)
    ax.set_xlabel("q1 [rad]")
    ax.set_ylabel("q2 [rad]")
    ax.set_title(f"configuration space (torus), {grid.count} component(s) of C_free")
    ax.legend(loc="upper right", fontsize=8)
    out = Path(path_png)
    fig.savefig(out, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return out


def plot_workspace(path_png: str | Path, arm: PlanarArm, Q: np.ndarray, frames: int = 15) -> Path:
    """Obstacles and the arm drawn at ``frames`` instants of the motion Q (stroboscopic)."""
    fig, ax = plt.subplots(figsize=(6, 6))
    for ob in arm.obstacles:
        if isinstance(ob, Circle):
            ax.add_patch(CirclePatch(ob.center, ob.radius, color="0.3"))
        else:
            ax.add_patch(PolygonPatch(np.asarray(ob.vertices), color="0.3"))
    idx = np.linspace(0, Q.shape[0] - 1, frames).round().astype(int)
    P = arm.points(Q[idx])
    for k, pts in enumerate(P):
        c = plt.cm.viridis(k / max(1, frames - 1))
        ax.plot(pts[:, 0], pts[:, 1], "-o", color=c, lw=2, ms=3)
    tip = arm.points(Q)[:, -1]
    ax.plot(tip[:, 0], tip[:, 1], ":", color="tab:red", lw=1, label="end effector")
    reach = float(np.sum(arm.lengths)) + 0.2
    ax.set_xlim(-reach, reach)
    ax.set_ylim(-reach, reach)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("z [m]")
    ax.set_title("stroboscopic motion (dark = start)")
    ax.legend(loc="upper right", fontsize=8)
    out = Path(path_png)
    fig.savefig(out, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return out


def plots_from_bag(bag_dir: str | Path, out_dir: str | Path, planner: str = "prm", seed: int = 0) -> list[Path]:
    """The two PNGs of a ``planar_2r_prm`` / ``planar_2r_rrt`` bag (see the module docstring).

    The roadmap (PRM) or tree (RRT) is rebuilt with the scenario's parameters and seed: both planners
    are deterministic for a seed, so it is the one the planner node searched.
    """
    from rc2_bringup import bagio
    from rc2_planning.motion_problems import FIG_S12_3_GOAL, FIG_S12_3_START, fig_s12_3_obstacles, planar_2r_arm
    from rc2_planning.prm import PRM, RoadmapParams
    from rc2_planning.rrt import RRT, TreeParams

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    arm = planar_2r_arm(fig_s12_3_obstacles())
    with bagio.Bag(bag_dir) as bag:
        msgs = bag.messages("/planner/cspace_path")
        path = np.array([list(p.positions) for p in msgs[-1][1].points]) if msgs else None
        js = bag.joint_states()
        executed = np.asarray(js.position)
    rng = np.random.default_rng(seed)
    if planner == "prm":  # planar_2r_prm: 200 samples, 10 neighbours, 1.5 rad
        res = PRM(arm, RoadmapParams(200, 10, 1.5)).build(rng).query(FIG_S12_3_START, FIG_S12_3_GOAL)
    else:  # planar_2r_rrt: 3000 iterations, step 0.3 rad, goal bias 0.1
        res = RRT(arm, TreeParams(3000, 0.3, 0.1, 0.3)).plan(FIG_S12_3_START, FIG_S12_3_GOAL, rng)
    return [plot_cspace(out / "cspace.png", arm, res.nodes, res.edges, path, executed),
            plot_workspace(out / "workspace.png", arm, executed)]


def _draw_obstacles(ax: Axes, obstacles: Sequence[Circle | Polygon]) -> None:
    for ob in obstacles:
        if isinstance(ob, Circle):
            ax.add_patch(CirclePatch(ob.center, ob.radius, color="0.3"))
        else:
            ax.add_patch(PolygonPatch(np.asarray(ob.vertices), color="0.3"))


def plot_chapter12(out_dir: str | Path, seed: int = 0) -> list[Path]:
    """The pure-layer figures of 003 ch. 12: unicycle RRT (Fig. S12.4), APF local minimum and escape
    (Fig. S12.5), navigation function with 1- and 2-adjacency (Fig. S12.7)."""
    from rc2_planning.navfn import UNREACHED, descend_grid, fig_s12_7_grid, navigation_function
    from rc2_planning.potential import descend, local_minimum_setup
    from rc2_planning.rrt import UnicycleRRT

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    files: list[Path] = []
    # Fig. S12.4: unicycle RRT with motion primitives
    obs = (Circle((0.0, 0.0), 1.0), Polygon.box((2.5, -2.0), (1.0, 2.0)))
    rrt = UnicycleRRT(obs, (-5.0, 5.0, -5.0, 5.0), radius=0.2)
    res = rrt.plan((-4.0, -4.0, 0.0), (4.0, 4.0), np.random.default_rng(seed))
    fig, ax = plt.subplots(figsize=(6, 6))
    _draw_obstacles(ax, obs)
    for i, par in enumerate(res.parents.tolist()):
        if par >= 0:
            ax.plot(res.tree[[par, i], 0], res.tree[[par, i], 1], color="tab:blue", lw=0.4, alpha=0.6)
    if res.states is not None:
        tr = rrt.trace(res)
        ax.plot(tr[:, 0], tr[:, 1], color="0.35", lw=3, label="solution")
    ax.set_xlim(-5, 5)
    ax.set_ylim(-5, 5)
    ax.set_aspect("equal")
    ax.set_title("unicycle RRT with motion primitives (tree: chords)")
    ax.legend(loc="upper left", fontsize=8)
    files.append(out / "unicycle_rrt.png")
    fig.savefig(files[-1], dpi=110, bbox_inches="tight")
    plt.close(fig)
    # Fig. S12.5: local minimum of attractive + repulsive potentials, and the randomised escape
    field, P, start = local_minimum_setup()
    X, Y = np.meshgrid(np.linspace(-1.5, 1.5, 200), np.linspace(-0.5, 4.0, 300))
    U = np.minimum(field.potential(np.stack([X, Y], axis=-1)), 8.0)
    fig, ax = plt.subplots(figsize=(5, 7))
    ax.contour(X, Y, U, levels=40, linewidths=0.6)
    _draw_obstacles(ax, field.obstacles)
    plain = descend(field, start, rng=None)
    esc = descend(field, start, rng=np.random.default_rng(seed))
    ax.plot(esc.path[:, 0], esc.path[:, 1], color="tab:orange", lw=1.2, label="with random escape")
    ax.plot(plain.path[:, 0], plain.path[:, 1], color="tab:red", lw=2, label="gradient descent")
    ax.plot(*P, "kx", ms=10, label="predicted local minimum")
    ax.plot(*field.goal, "r*", ms=12, label="goal")
    ax.set_aspect("equal")
    ax.set_title("APF local minimum (003 Fig. S12.5)")
    ax.legend(loc="lower left", fontsize=7)
    files.append(out / "apf_local_minimum.png")
    fig.savefig(files[-1], dpi=110, bbox_inches="tight")
    plt.close(fig)
    # Fig. S12.7: navigation function, 1- and 2-adjacency
    occ, s0, g0 = fig_s12_7_grid()
    fig, axs = plt.subplots(1, 2, figsize=(9, 4.5))
    for ax, adj in zip(axs, (1, 2)):
        val = navigation_function(occ, g0, adj)
        ax.imshow(occ, cmap="Greys", origin="upper")
        for (r, c), v in np.ndenumerate(val):
            if v != UNREACHED:
                ax.text(c, r, str(v), ha="center", va="center", fontsize=8)
        cells = np.array(descend_grid(val, s0, adj))
        ax.plot(cells[:, 1], cells[:, 0], color="tab:red", lw=2)
        ax.set_title(f"{adj}-adjacency: {len(cells) - 1} moves")
        ax.set_xticks(range(occ.shape[1]), [str(i + 1) for i in range(occ.shape[1])])
        ax.set_yticks(range(occ.shape[0]), [str(i + 1) for i in range(occ.shape[0])])
    files.append(out / "navigation_function.png")
    fig.savefig(files[-1], dpi=110, bbox_inches="tight")
    plt.close(fig)
    return files


def _odom_xyth(bag: Any, topic: str) -> np.ndarray:
    from rc2_control.nodes._mobile_msgs import planar_pose

    return np.array([planar_pose(m.pose.pose) for _t, m in bag.messages(topic)]).reshape(-1, 3)


def _path_xyth(bag: Any, topic: str) -> np.ndarray:
    from rc2_control.nodes._mobile_msgs import planar_pose

    msgs = bag.messages(topic)
    return np.array([planar_pose(ps.pose) for ps in msgs[-1][1].poses]).reshape(-1, 3) if msgs else np.zeros((0, 3))


def _strobe(ax: Axes, Q: np.ndarray, radius: float, frames: int, color: str) -> None:
    for k in np.linspace(0, Q.shape[0] - 1, frames).astype(int):
        x, y, th = Q[k]
        ax.add_patch(CirclePatch((x, y), radius, fill=False, color=color, lw=0.8))
        ax.plot([x, x + radius * math.cos(th)], [y, y + radius * math.sin(th)], color=color, lw=0.8)


def _save(fig: Any, path: Path) -> Path:
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path


def mobile_plots_from_bag(bag_dir: str | Path, out_dir: str | Path, kind: str) -> list[Path]:
    """PNGs of the base scenarios: ``unicycle`` (diffdrive_rrt), ``apf`` (diffdrive_apf_laser), ``grid``
    (grid_navigation_function); the tree of the unicycle RRT is rebuilt from the scenario's seed."""
    from rc2_bringup import bagio
    from rc2_planning.motion_problems import (
        DIFFDRIVE_RADIUS,
        FIG_S12_4_BOUNDS,
        FIG_S12_4_GOAL,
        FIG_S12_4_START,
        FIG_S12_6_GOAL,
        fig_s12_4_obstacles,
        fig_s12_6_obstacles,
    )

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    with bagio.Bag(bag_dir) as bag:
        if kind == "grid":
            return [_grid_plot(bag, out)]
        gt = _odom_xyth(bag, "/ground_truth/odom")
        plan = _path_xyth(bag, "/plan") if kind == "unicycle" else np.zeros((0, 3))
    files: list[Path] = []
    if kind == "unicycle":
        from rc2_planning.rrt import UnicycleRRT

        obs = fig_s12_4_obstacles()
        rrt = UnicycleRRT(obs, FIG_S12_4_BOUNDS, 0.3, [(0.5, 0.0), (0.5, 1.0), (0.5, -1.0), (-0.5, 0.0),
                                                       (-0.5, 1.0), (-0.5, -1.0)], 1.0, check_step=0.01)
        res = rrt.plan(FIG_S12_4_START, FIG_S12_4_GOAL, np.random.default_rng(4), 4000, 0.2, 0.1)
        fig, ax = plt.subplots(figsize=(8, 5.5))
        _draw_obstacles(ax, obs)
        for ob in obs:
            assert isinstance(ob, Circle)
            ax.add_patch(CirclePatch(ob.center, ob.radius + 0.3, fill=False, ls="--", color="0.5"))
        for i, par in enumerate(res.parents.tolist()):
            if par >= 0:
                ax.plot(res.tree[[par, i], 0], res.tree[[par, i], 1], color="tab:blue", lw=0.4, alpha=0.6)
        ax.plot(plan[:, 0], plan[:, 1], color="0.35", lw=3, label="plan (/plan)")
        ax.plot(gt[:, 0], gt[:, 1], color="tab:red", lw=1, label="executed (ground truth)")
        ax.plot(*FIG_S12_4_GOAL, "r*", ms=12, label="goal")
        ax.set_xlim(FIG_S12_4_BOUNDS[0], FIG_S12_4_BOUNDS[1])
        ax.set_ylim(FIG_S12_4_BOUNDS[2], FIG_S12_4_BOUNDS[3])
        ax.set_aspect("equal")
        ax.set_title("diffdrive_rrt: unicycle RRT, motion primitives (tree: chords; dashed: grown by 0.3 m)")
        ax.legend(loc="upper left", fontsize=7)
        files.append(_save(fig, out / "tree.png"))
        goal = FIG_S12_4_GOAL
    else:
        obs = fig_s12_6_obstacles()
        goal = FIG_S12_6_GOAL
    fig, ax = plt.subplots(figsize=(8, 5))
    if kind == "apf":
        from rc2_planning.potential import PotentialField

        field = PotentialField((float(goal[0]), float(goal[1])), obs, ka=1.0, kr=0.02, eta0=0.6, rho=DIFFDRIVE_RADIUS)
        X, Y = np.meshgrid(np.linspace(-0.5, 4.5, 250), np.linspace(-1.5, 1.5, 150))
        ax.contour(X, Y, np.minimum(field.potential(np.stack([X, Y], axis=-1)), 10.0), levels=30, linewidths=0.5)
    _draw_obstacles(ax, obs)
    ax.plot(gt[:, 0], gt[:, 1], color="tab:red", lw=1.2, label="executed (ground truth)")
    _strobe(ax, gt, DIFFDRIVE_RADIUS, 16, "tab:blue")
    ax.plot(*goal, "r*", ms=12, label="goal")
    ax.set_aspect("equal")
    ax.set_title(f"{'diffdrive_rrt' if kind == 'unicycle' else 'diffdrive_apf_laser'}: stroboscopic motion "
                 f"(disc rho = {DIFFDRIVE_RADIUS} m)")
    ax.legend(loc="upper left", fontsize=7)
    files.append(_save(fig, out / "motion.png"))
    return files


def _grid_plot(bag: Any, out: Path) -> Path:
    from rc2_planning.navfn import UNREACHED, navigation_function

    _t, m = bag.messages("/map")[-1]
    w, h, res = int(m.info.width), int(m.info.height), float(m.info.resolution)
    ox, oy = m.info.origin.position.x, m.info.origin.position.y
    occ = np.asarray(m.data, dtype=int).reshape(h, w) >= 50
    fig, axs = plt.subplots(1, 2, figsize=(10, 5))
    for ax, adj, topic in zip(axs, (1, 2), ("/plan_adjacency_1", "/plan")):
        val = navigation_function(occ, (h - 1, w - 1), adj)
        ax.imshow(occ, cmap="Greys", origin="lower", extent=(ox, ox + w * res, oy, oy + h * res))
        for (r, c), v in np.ndenumerate(val):
            if v != UNREACHED:
                ax.text(ox + (c + 0.5) * res, oy + (r + 0.5) * res, str(v), ha="center", va="center", fontsize=8)
        P = _path_xyth(bag, topic)
        ax.plot(P[:, 0], P[:, 1], color="tab:red", lw=2, marker="o", ms=3)
        ax.set_title(f"{adj}-adjacency ({topic}): {P.shape[0] - 1} moves")
        ax.set_aspect("equal")
    return _save(fig, out / "navigation_function.png")


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m rc2_bringup.plots_planning BAG_DIR OUT_DIR``."""
    ap = argparse.ArgumentParser(description="PNG plots of a planar_2r_prm run (C-space roadmap/path, "
                                             "workspace strobe)")
    ap.add_argument("bag", help="bag directory, or 'ch12' for the pure-layer figures (unicycle RRT, APF, navfn)")
    ap.add_argument("out")
    ap.add_argument("--planner", choices=("prm", "rrt", "unicycle", "apf", "grid"), default="prm",
                    help="the scenario: prm / rrt (planar_2r_*), unicycle (diffdrive_rrt), apf (diffdrive_apf_laser), "
                         "grid (grid_navigation_function) (default prm)")
    args = ap.parse_args(argv)
    if args.bag == "ch12":
        files = plot_chapter12(args.out)
    elif args.planner in ("unicycle", "apf", "grid"):
        files = mobile_plots_from_bag(args.bag, args.out, args.planner)
    else:
        files = plots_from_bag(args.bag, args.out, args.planner)
    for p in files:
        print(p)
    return 0


if __name__ == "__main__":
    from rc2_core.fastexit import exit_process

    exit_process(main())
