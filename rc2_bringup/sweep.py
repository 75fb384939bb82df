"""``rc2 sweep``: one scenario over a grid of parameters, each combination an isolated run, metrics per bag.

    rc2 sweep planar_2r_pid --grid controller.gains.kp=[100,100],[200,200],[400,400] \\
        --grid controller.gains.kd=[5,5],[20,20] --metric tracking_rms --metric final_error \\
        --workers 2 --duration 1 --out out/sweeps/pid

Every combination is one ``rc2 launch`` (:func:`rc2_bringup.api.launch`, its own ROS domain and
bag) in ``OUT/runs/ID``; its row is kept in ``OUT/runs/ID/result.json``. A second call with the
same ``--out`` skips the combinations already finished (resumable) and runs the others again; a
failed run is a row with ``status: failed`` and does not stop the sweep. At the end
``OUT/results.csv`` holds one row per combination (parameters, status, metrics) and
``OUT/summary.png`` one panel per metric.

Executors: a local process pool (``--workers K``, default); with ``--ray local`` or ``--ray
ADDRESS`` each run is a Ray task (``pip install ray``; optional) and nothing else changes.

Built-in metrics (``--metric NAME``), from each bag:

- ``tracking_rms``: RMS over time and joints of ``controller/reference`` position minus
  ``/joint_states`` position, states matched to references by header stamp [rad];
- ``final_error``: the Euclidean norm of that error at the last matched state [rad];
- ``settling_time``: the first stamp after which every joint's error stays within
  ``SETTLING_BAND_RAD`` [s] (NaN if it never does);
- ``detection_time``: header stamp of the first state at or after the first ``collision/detected``
  = true (matched by receive time) [s]; ``detection_delay``: that minus ``--collision-onset``;
- ``false_alarms``: rising edges of ``collision/detected`` before ``--collision-onset`` (all of
  them without an onset).

A user metric is a dotted path ``package.module.function`` (or ``package.module:function``)
called as ``function(bag)`` with the run's :class:`rc2_bringup.api.BagView`; it returns a number
or a mapping ``{name: number}``.
"""

from __future__ import annotations

import argparse
import csv
import hashlib
import importlib
import itertools
import json
import math
import random
import shutil
import sys
from collections.abc import Callable, Mapping
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any

import numpy as np
import yaml

SETTLING_BAND_RAD = 0.02  # settling band of settling_time [rad] (about 1 degree)


# --- grid -----------------------------------------------------------------------------------------


def split_values(text: str) -> list[str]:
    """``[1,2],[3,4],5`` -> ``["[1,2]", "[3,4]", "5"]``: commas at bracket depth 0 separate values."""
    out, depth, cur = [], 0, ""
    for ch in text:
        if ch in "[{":
            depth += 1
        elif ch in "]}":
            depth -= 1
        if ch == "," and depth == 0:
            out.append(cur)
            cur = ""
        else:
            cur += ch
    if cur or text.endswith(","):
        out.append(cur)
    return [v.strip() for v in out]


def parse_grid(specs: list[str]) -> dict[str, list[Any]]:
    """``["a.b=1,2", "c.d=[1,1],[2,2]"]`` -> ``{"a.b": [1, 2], "c.d": [[1, 1], [2, 2]]}`` (YAML values)."""
    grid: dict[str, list[Any]] = {}
    for spec in specs:
        key, sep, values = spec.partition("=")
        if not sep or not key.strip() or not values.strip():
            raise ValueError(f"--grid {spec!r}: expected KEY=V1,V2,...")
        grid[key.strip()] = [yaml.safe_load(v) for v in split_values(values)]
    return grid


def combinations(grid: Mapping[str, list[Any]], n_random: int | None = None, seed: int = 0) -> list[dict[str, Any]]:
    """Every combination of the grid (last key fastest), or ``n_random`` of them drawn without replacement."""
    keys = list(grid)
    combos = [dict(zip(keys, vals)) for vals in itertools.product(*(grid[k] for k in keys))]
    if n_random is not None and n_random < len(combos):
        rng = random.Random(seed)
        combos = [combos[i] for i in sorted(rng.sample(range(len(combos)), n_random))]
    return combos


def run_id(index: int, params: Mapping[str, Any]) -> str:
    digest = hashlib.sha1(json.dumps(params, sort_keys=True).encode()).hexdigest()[:8]
    return f"run{index:04d}-{digest}"


# --- metrics --------------------------------------------------------------------------------------


def _tracking(bag: Any) -> tuple[np.ndarray, np.ndarray]:
    """(stamps [s], error (N, n) [rad]) of reference minus state at the states' stamps."""
    js = bag["/joint_states"]
    ref = bag.raw.joint_states("controller/reference")
    common, i_js, i_ref = np.intersect1d(js.stamp_ns, ref.stamp_ns, return_indices=True)
    err = ref.position[i_ref] - js.position[i_js]
    return common.astype(np.float64) * 1e-9, err


def tracking_rms(bag: Any) -> float:
    _t, e = _tracking(bag)
    return float(np.sqrt(np.mean(e**2))) if e.size else math.nan


def final_error(bag: Any) -> float:
    _t, e = _tracking(bag)
    return float(np.linalg.norm(e[-1])) if e.size else math.nan


def settling_time(bag: Any) -> float:
    t, e = _tracking(bag)
    if not e.size:
        return math.nan
    outside = np.flatnonzero(np.max(np.abs(e), axis=1) > SETTLING_BAND_RAD)
    if outside.size == 0:
        return float(t[0])
    if outside[-1] == len(t) - 1:
        return math.nan
    return float(t[outside[-1] + 1])


def _detections(bag: Any) -> list[tuple[int, bool]]:
    if "/collision/detected" not in bag.topics:
        return []
    return [(t, bool(m.data)) for t, m in bag["/collision/detected"].messages]


def _rising(bag: Any) -> list[int]:
    out, last = [], False
    for t, v in _detections(bag):
        if v and not last:
            out.append(t)
        last = v
    return out


def _stamp_at_receive(bag: Any, receive_ns: int) -> float:
    js = bag["/joint_states"]
    k = int(np.searchsorted(js.receive_ns, receive_ns))
    return float(js.t[min(k, len(js.t) - 1)]) if len(js.t) else math.nan


def detection_time(bag: Any, onset: float | None = None) -> float:
    js_t = None
    for t in _rising(bag):
        s = _stamp_at_receive(bag, t)
        if onset is None or s >= onset:
            js_t = s
            break
    return math.nan if js_t is None else js_t


def detection_delay(bag: Any, onset: float | None = None) -> float:
    if onset is None:
        raise ValueError("detection_delay needs --collision-onset")
    return detection_time(bag, onset) - onset


def false_alarms(bag: Any, onset: float | None = None) -> float:
    stamps = [_stamp_at_receive(bag, t) for t in _rising(bag)]
    return float(sum(1 for s in stamps if onset is None or s < onset))


BUILTIN: dict[str, Callable[..., float]] = {
    "tracking_rms": tracking_rms, "final_error": final_error, "settling_time": settling_time,
    "detection_time": detection_time, "detection_delay": detection_delay, "false_alarms": false_alarms,
}
ONSET_METRICS = {"detection_time", "detection_delay", "false_alarms"}


def resolve_metric(name: str) -> Callable[..., Any]:
    """A built-in name, or ``package.module.function`` / ``package.module:function``."""
    if name in BUILTIN:
        return BUILTIN[name]
    mod, sep, func = name.partition(":") if ":" in name else name.rpartition(".")
    if not sep or not mod:
        raise ValueError(f"unknown metric {name!r} (built-ins: {', '.join(BUILTIN)})")
    fn = getattr(importlib.import_module(mod), func, None)
    if not callable(fn):
        raise ValueError(f"metric {name!r}: {mod} has no function {func}")
    return fn  # type: ignore[no-any-return]


def compute_metrics(bag: Any, names: list[str], onset: float | None) -> dict[str, float]:
    out: dict[str, float] = {}
    for name in names:
        fn = resolve_metric(name)
        value = fn(bag, onset) if name in ONSET_METRICS else fn(bag)
        if isinstance(value, Mapping):
            out.update({str(k): float(v) for k, v in value.items()})
        else:
            out[name] = float(value)
    return out


# --- one run (a worker task: plain arguments in, a plain dict out) ---------------------------------


def run_one(scenario: str, run_dir: str, params: dict[str, Any], metrics: list[str], duration: float | None,
            onset: float | None, index: int) -> dict[str, Any]:
    """Launch one combination into ``run_dir`` and return its result row (also written as result.json)."""
    from rc2_bringup import api

    rd = Path(run_dir)
    bag_dir = rd / "bag"
    if bag_dir.exists():  # left by a run that was killed: start it again
        shutil.rmtree(bag_dir)
    rd.mkdir(parents=True, exist_ok=True)
    row: dict[str, Any] = {"run": rd.name, "index": index, "params": params}
    try:
        run = api.launch(scenario, set=params, duration=duration, record=bag_dir)
        (rd / "launch.log").write_text(run.output)
        row.update(returncode=run.returncode, wall_s=round(run.wall_s, 3))
        if run.ok:
            with run:
                row["metrics"] = compute_metrics(run.bag, metrics, onset)
            row["status"] = "ok"
        else:
            row.update(status="failed", error=f"rc2 launch exited {run.returncode} (see {rd / 'launch.log'})")
    except Exception as exc:  # a metric or the run itself: reported in the row, the sweep goes on
        row.update(status="failed", error=f"{type(exc).__name__}: {exc}")
    (rd / "result.json").write_text(json.dumps(row, indent=1, default=float))
    return row


def finished(run_dir: Path) -> dict[str, Any] | None:
    f = run_dir / "result.json"
    try:
        row = json.loads(f.read_text())
    except (OSError, ValueError):
        return None
    return row if row.get("status") == "ok" else None


# --- executors ------------------------------------------------------------------------------------


def execute(tasks: list[tuple[Any, ...]], workers: int, ray_address: str | None,
            report: Callable[[dict[str, Any]], None]) -> list[dict[str, Any]]:
    rows: list[dict[str, Any]] = []
    if ray_address is not None:
        import ray

        ray.init(address=None if ray_address == "local" else ray_address,
                 num_cpus=workers if ray_address == "local" else None, include_dashboard=False,
                 log_to_driver=False)
        try:
            remote = ray.remote(num_cpus=1)(run_one)
            pending = [remote.remote(*t) for t in tasks]
            while pending:
                done, pending = ray.wait(pending, num_returns=1)
                row = ray.get(done[0])
                rows.append(row)
                report(row)
        finally:
            ray.shutdown()
        return rows
    if workers <= 1:
        for t in tasks:
            row = run_one(*t)
            rows.append(row)
            report(row)
        return rows
    with ProcessPoolExecutor(max_workers=workers) as pool:
        futures = [pool.submit(run_one, *t) for t in tasks]
        for fut in as_completed(futures):
            row = fut.result()
            rows.append(row)
            report(row)
    return rows


# --- table and plot -------------------------------------------------------------------------------


def _cell(v: Any) -> str:
    return json.dumps(v) if isinstance(v, (list, dict)) else str(v)


def write_table(path: Path, rows: list[dict[str, Any]], keys: list[str]) -> list[str]:
    metric_names: list[str] = []
    for r in rows:
        for m in r.get("metrics", {}):
            if m not in metric_names:
                metric_names.append(m)
    header = ["run", *keys, "status", "returncode", "wall_s", *metric_names, "error"]
    with path.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        for r in sorted(rows, key=lambda r: r["index"]):
            w.writerow([r["run"], *[_cell(r["params"].get(k)) for k in keys], r.get("status", ""),
                        r.get("returncode", ""), r.get("wall_s", ""),
                        *[repr(r.get("metrics", {}).get(m, math.nan)) for m in metric_names], r.get("error", "")])
    return metric_names


def write_plot(path: Path, rows: list[dict[str, Any]], keys: list[str], metric_names: list[str]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = sorted(rows, key=lambda r: r["index"])
    n = max(1, len(metric_names))
    fig, axes = plt.subplots(n, 1, squeeze=False, figsize=(max(6.0, 0.5 * len(rows) + 3), 2.4 * n + 1.0))
    labels = ["\n".join(f"{k.split('.')[-1]}={_cell(r['params'].get(k))}" for k in keys) for r in rows]
    for ax, m in zip(axes[:, 0], metric_names or ["(no metric)"]):
        vals = [r.get("metrics", {}).get(m, math.nan) for r in rows]
        colors = ["tab:blue" if r.get("status") == "ok" else "tab:red" for r in rows]
        ax.bar(range(len(rows)), vals, color=colors)
        ax.set_ylabel(m)
        ax.grid(True, axis="y", alpha=0.3)
        ax.set_xticks(range(len(rows)), labels, fontsize="x-small")
    fig.suptitle(f"sweep: {len(rows)} runs (red: failed)")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


# --- command --------------------------------------------------------------------------------------


def sweep(scenario: str, grid: dict[str, list[Any]], metrics: list[str], out: Path, workers: int = 1,
          ray_address: str | None = None, n_random: int | None = None, seed: int = 0,
          duration: float | None = None, onset: float | None = None, fixed: Mapping[str, Any] | None = None,
          log: Callable[[str], None] = print) -> list[dict[str, Any]]:
    """Run the sweep; returns every row (finished earlier or now), in grid order.

    ``fixed`` overrides apply to every run (``--set``); they are part of each run's identity.
    """
    for m in metrics:
        resolve_metric(m)  # a bad name fails before anything runs
    combos = combinations(grid, n_random, seed)
    out.mkdir(parents=True, exist_ok=True)
    rows: list[dict[str, Any]] = []
    tasks = []
    for i, params in enumerate(combos):
        rd = out / "runs" / run_id(i, {**(fixed or {}), **params, "": [scenario, duration]})
        done = finished(rd)
        if done is not None:
            rows.append(done)
        else:
            tasks.append((scenario, str(rd), {**(fixed or {}), **params}, metrics, duration, onset, i))
    log(f"rc2 sweep: {len(combos)} combinations, {len(rows)} already finished, {len(tasks)} to run")

    def report(row: dict[str, Any]) -> None:
        text = ", ".join(f"{k}={v:.6g}" for k, v in row.get("metrics", {}).items())
        log(f"  {row['run']} {row['status']}: {text or row.get('error', '')}")

    rows += execute(tasks, workers, ray_address, report)
    rows.sort(key=lambda r: r["index"])
    names = write_table(out / "results.csv", rows, list(grid))
    write_plot(out / "summary.png", rows, list(grid), names)
    failed = sum(1 for r in rows if r.get("status") != "ok")
    log(f"rc2 sweep: wrote {out / 'results.csv'} and {out / 'summary.png'} ({failed} failed)")
    return rows


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="rc2 sweep", description="Run a scenario over a parameter grid; "
                                 "one bag per combination, metrics in one CSV table and a summary PNG.")
    ap.add_argument("scenario", help="scenario name or YAML path")
    ap.add_argument("--grid", action="append", default=[], metavar="KEY=V1,V2,...", required=True,
                    help="a parameter and its values (YAML; commas inside [...] belong to a value); repeatable")
    ap.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE",
                    help="a parameter override for every run (YAML value); repeatable")
    ap.add_argument("--random", type=int, default=None, metavar="N", help="run N random combinations of the grid")
    ap.add_argument("--seed", type=int, default=0, help="seed of --random")
    ap.add_argument("--metric", action="append", default=[], metavar="NAME",
                    help=f"built-in ({', '.join(BUILTIN)}) or package.module.function; repeatable")
    ap.add_argument("--workers", type=int, default=1, metavar="K", help="runs at once (default 1)")
    ap.add_argument("--ray", default=None, metavar="local|ADDRESS", help="run on Ray (optional dependency)")
    ap.add_argument("--duration", type=float, default=None, help="override the scenario's duration [sim s]")
    ap.add_argument("--collision-onset", type=float, default=None, metavar="S",
                    help="true collision time [sim s] for detection_delay / false_alarms")
    ap.add_argument("--out", default=None, help="sweep directory (default out/sweeps/SCENARIO)")
    return ap


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        grid = parse_grid(args.grid)
        fixed = {k: v[0] for k, v in parse_grid(args.sets).items()}
        out = Path(args.out) if args.out else Path("out") / "sweeps" / Path(args.scenario).stem
        rows = sweep(args.scenario, grid, args.metric, out, workers=args.workers, ray_address=args.ray,
                     n_random=args.random, seed=args.seed, duration=args.duration, onset=args.collision_onset,
                     fixed=fixed)
    except (ValueError, ImportError) as exc:
        sys.stderr.write(f"rc2 sweep: error: {exc}\n")
        return 2
    return 0 if all(r.get("status") == "ok" for r in rows) else 1
