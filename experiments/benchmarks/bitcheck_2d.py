"""Bit-identity check of the 2D raster solver between two source trees (issue 8, performance work).

    python3 experiments/benchmarks/bitcheck_2d.py --base /path/to/baseline/tree [--tree /path/to/this/tree]
        [--only NAME ...] [--quick]

Runs every reference scene below in a separate process per tree (PYTHONPATH = the tree, so each process imports
that tree's savage_hutter), and compares the interior h, px, py, the peak fields (h_max, speed_max, arrival
time), the time, the step count, the boundary budgets and the kinetic energy with np.array_equal (NaN equal to
NaN), and the sign bits of the float fields. Exit status 1 on any difference.

The scenes cover both orders, every friction law the 2D solver takes, every limiter, walls and closed cells,
periodic edges, inflow edges (state and flux), curvature modes, the full box, the eager (non-lazy) geometry,
threads 1 and 2, the 2D hard cases (experiments/hard_cases/cases.toml, quick sizes, via the configs) and the
shipped avaKot scenario run to rest (real terrain: resting material, step faces, slope breaks).
"""
from __future__ import annotations

import argparse
import copy
import math
import os
import pickle
import subprocess
import sys
import tempfile
import tomllib
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
THIS_TREE = HERE.parents[1]

OUTFLOW = {e: "outflow" for e in ("west", "east", "south", "north")}
WALLS = {e: "wall" for e in ("west", "east", "south", "north")}
PERIODIC = {e: "periodic" for e in ("west", "east", "south", "north")}
LAWS = {
    "coulomb": {"law": "coulomb", "delta_deg": 20.0},
    "pouliquen": {"law": "pouliquen", "preset": "ge14"},
    "voellmy": {"law": "voellmy", "mu": 0.3, "xi": 500.0},
    "mu_i": {"law": "mu_i", "preset": "ge14"},
    "order_parameter": {"law": "order_parameter", "mu_static_deg": 25.0, "mu_dynamic_deg": 18.0,
                        "grain_length": 0.01, "relaxation_time": 0.1},
}


# ---------------------------------------------------------------------------------------------
# scenes (run in the child process)
def _plane(theta, alpha, X, Y):
    a = math.radians(alpha)
    return -math.tan(math.radians(theta)) * (X * math.cos(a) + Y * math.sin(a))


def _grid(n, d=1.0):
    x = (np.arange(n) - (n - 1) / 2) * d
    return np.meshgrid(x, x)


def _bumpy(n, seed=3):
    X, Y = _grid(n)
    rng = np.random.default_rng(seed)
    z = _plane(28.0, 30.0, X, Y) + 2.0 * np.exp(-((X - 5) ** 2 + (Y + 3) ** 2) / 40.0) \
        + 0.05 * rng.standard_normal(X.shape)
    return X, Y, z


def _release(X, Y, cx=0.0, cy=0.0, r=6.0, h=2.0):
    R2 = ((X - cx) ** 2 + (Y - cy) ** 2) / r ** 2
    return np.where(R2 < 1.0, h * (1.0 - R2), 0.0)


def scene_plane(order=2, limiter="minmod", law="coulomb", threads=1, boundary=None, closed=False, curvature=True,
                curvature_force=False, full_box=False, lazy=True, n=48, wet=False, **kw):
    from savage_hutter.grids.raster2d import Raster2D

    X, Y, z = _bumpy(n)
    if wet:
        h = 1.0 + 0.5 * np.exp(-(X ** 2 + Y ** 2) / 25.0)
    else:
        h = _release(X, Y, -4.0, 2.0)
    mask = None
    if closed:
        mask = np.zeros(z.shape, dtype=bool)
        mask[n // 2 + 4:n // 2 + 8, n // 2 - 3:n // 2 + 6] = True  # a block in the path
        mask[5, :] = True  # a wall row with a gap
        mask[5, n // 2 - 2:n // 2 + 2] = False
    return Raster2D.from_arrays(z, 1.0, thickness=h, closed=mask, boundary=boundary or OUTFLOW, order=order,
                                limiter=limiter, friction_law=LAWS[law], threads=threads, curvature=curvature,
                                curvature_force=curvature_force, full_box=full_box, lazy_geometry=lazy, **kw)


def scene_heap(order=2, threads=1, delta=30.0):
    """A cone below the friction angle on a flat walled floor (at rest: tests the locks)."""
    from savage_hutter.grids.raster2d import Raster2D

    n = 40
    X, Y = _grid(n)
    z = np.zeros(X.shape)
    h = np.maximum(0.0, 4.0 - 0.3 * np.sqrt(X ** 2 + Y ** 2))
    return Raster2D.from_arrays(z, 1.0, thickness=h, boundary=WALLS, order=order, threads=threads,
                                friction_law={"law": "coulomb", "delta_deg": delta})


def scene_inflow(order=2, threads=1, flux=False):
    from savage_hutter.grids.raster2d import Raster2D

    ny, nx = 24, 60
    x = np.arange(nx) * 1.0
    X, Y = np.meshgrid(x, np.arange(ny) * 1.0)
    z = -0.4 * X
    closed = np.zeros(z.shape, dtype=bool)
    closed[0, :] = closed[-1, :] = True
    inflow = {"flux": 1.5} if flux else {"thickness": 0.5, "velocity": 3.0}
    return Raster2D.from_arrays(z, 1.0, thickness=np.zeros(z.shape), closed=closed, order=order, threads=threads,
                                boundary={"west": {"inflow": inflow}, "east": "outflow", "south": "wall",
                                          "north": "wall"},
                                friction_law={"law": "coulomb", "delta_deg": 15.0})


def scene_inflow_series(order=2, threads=1):
    from savage_hutter.grids.raster2d import Raster2D

    n = 30
    X, Y = np.meshgrid(np.arange(n) * 1.0, np.arange(n) * 1.0)
    z = -0.3 * Y - 0.1 * X
    return Raster2D.from_arrays(z, 1.0, thickness=np.zeros(z.shape), order=order, threads=threads,
                                boundary={"south": {"inflow": {"series": [[0.0, 0.3, 2.0], [0.5, 0.8, 4.0],
                                                                          [2.0, 0.1, 1.0]]}},
                                          "north": {"inflow": {"thickness": 0.2, "velocity": 1.0}},
                                          "west": "wall", "east": "outflow"},
                                friction_law={"law": "coulomb", "delta_deg": 12.0})


def scene_bench(order=1, threads=1, wet=True, n=120):
    sys.path.insert(0, str(Path(os.environ["BITCHECK_TREE"]) / "experiments" / "benchmarks"))
    import bench2d

    return bench2d.plane_scene(n, order, wet, threads=threads)


def _avakot_config():
    from savage_hutter.config import load_config

    return load_config(Path(os.environ["BITCHECK_TREE"]) / "experiments" / "scenarios" / "avakot" / "config.toml")


def scene_avakot():
    """The shipped avaKot scenario (real terrain, resting material, slope breaks), from the tree's config; `child`
    runs it to rest (its t_end and rest_fraction: 2614 steps, some 12 s)."""
    from savage_hutter.runner import build_scene

    return build_scene(_avakot_config())


def scenes(quick=False):
    """name -> (builder, kwargs, steps, chunks); steps None: run to the config's t_end (or rest) in one call."""
    out = {"avakot_to_rest": (scene_avakot, {}, None, 1)}
    for order in (1, 2):
        for threads in (1, 2):
            out[f"bench_wet_o{order}_t{threads}"] = (scene_bench, dict(order=order, threads=threads), 30, 3)
            out[f"bench_dry_o{order}_t{threads}"] = (scene_bench, dict(order=order, threads=threads, wet=False),
                                                    60, 3)
        for law in LAWS:
            out[f"law_{law}_o{order}"] = (scene_plane, dict(order=order, law=law), 120, 4)
        out[f"walls_closed_o{order}"] = (scene_plane, dict(order=order, boundary=WALLS, closed=True), 200, 4)
        out[f"walls_closed_o{order}_t2"] = (scene_plane, dict(order=order, boundary=WALLS, closed=True, threads=2),
                                            200, 4)
        out[f"periodic_o{order}"] = (scene_plane, dict(order=order, boundary=PERIODIC, wet=True), 60, 3)
        out[f"periodic_dry_o{order}_t2"] = (scene_plane, dict(order=order, boundary=PERIODIC, threads=2), 150, 3)
        out[f"mixed_edges_o{order}"] = (scene_plane, dict(order=order, boundary={"west": "wall", "east": "outflow",
                                                                                  "south": "periodic",
                                                                                  "north": "periodic"}), 150, 3)
        out[f"inflow_o{order}"] = (scene_inflow, dict(order=order), 150, 3)
        out[f"inflow_o{order}_t2"] = (scene_inflow, dict(order=order, threads=2), 150, 3)
        out[f"inflow_flux_o{order}"] = (scene_inflow, dict(order=order, flux=True), 150, 3)
        out[f"inflow_series_o{order}"] = (scene_inflow_series, dict(order=order), 150, 3)
        out[f"heap_rest_o{order}"] = (scene_heap, dict(order=order), 200, 2)
        out[f"heap_slump_o{order}_t2"] = (scene_heap, dict(order=order, threads=2, delta=12.0), 200, 2)
        out[f"no_curvature_o{order}"] = (scene_plane, dict(order=order, curvature=False), 100, 2)
        out[f"curvature_force_o{order}"] = (scene_plane, dict(order=order, curvature_force=True), 100, 2)
        out[f"full_box_o{order}"] = (scene_plane, dict(order=order, full_box=True, closed=True), 100, 2)
        out[f"eager_geometry_o{order}"] = (scene_plane, dict(order=order, lazy=False, closed=True), 100, 2)
        out[f"chi_k_o{order}"] = (scene_plane, dict(order=order, shape_factor=1.1, earth_pressure=0.7,
                                                    source_thickness="starting"), 100, 2)
        out[f"dxdy_o{order}"] = (scene_plane, dict(order=order, dy=0.7), 100, 2)
    for limiter in ("none", "minmod", "van_leer", "mc"):
        out[f"limiter_{limiter}"] = (scene_plane, dict(order=2, limiter=limiter, closed=True), 150, 3)
        out[f"limiter_{limiter}_wet_t2"] = (scene_plane, dict(order=2, limiter=limiter, wet=True, threads=2), 40, 2)
    return out


def hard_cases(quick=True):
    """The 2D hard cases of experiments/hard_cases/cases.toml: name -> (case, order)."""
    root = Path(os.environ["BITCHECK_TREE"])
    raw = tomllib.loads((root / "experiments" / "hard_cases" / "cases.toml").read_text())
    out = {}
    for case in raw.get("case", []):
        text = (root / "experiments" / "hard_cases" / case["config"]).read_text()
        cfg = tomllib.loads(text)
        if cfg.get("scene", {}).get("dimension", 1) != 2:
            continue
        for order in case.get("orders", [1, 2]):
            out[f"hard_{case['name']}_o{order}"] = (case, order)
    return out


def build_hard(case, order, quick=True):
    from savage_hutter.config import load_config
    from savage_hutter.grids.raster2d import scene_from_config

    base = Path(os.environ["BITCHECK_TREE"]) / "experiments" / "hard_cases"
    raw = copy.deepcopy(tomllib.loads((base / case["config"]).read_text()))
    raw.pop("output", None)
    raw.setdefault("numerics", {})["order"] = order
    if quick:
        for dotted, value in case.get("quick", {}).items():
            section, key = dotted.split(".", 1)
            raw.setdefault(section, {})[key] = value
    cfg = load_config(raw, base_dir=base)
    if cfg["scene"]["equations"] != "saint_venant" or "erosion" in cfg:
        return None, None
    run, _ = scene_from_config(cfg)
    steps = case.get("steps") or 0
    return run, (steps, cfg["time"]["t_end"])


def snapshot(run, status):
    return {"h": run.thickness, "px": run.px[run.interior].copy(), "py": run.py[run.interior].copy(),
            "h_max": run.h_max.copy(), "speed_max": run.speed_max.copy(), "arrival": run.arrival_time,
            "time": np.array([run.time]), "steps": np.array([run.steps]), "budget": run.budget.copy(),
            "energy": run.energy.copy(), "status": np.array([status]), "box": run.box.copy()}


def child(names, out_path, quick):
    import savage_hutter

    results = {"__file__": savage_hutter.__file__}
    table = scenes(quick)
    hard = hard_cases(quick)
    for name in names:
        try:
            if name in table:
                builder, kwargs, steps, chunks = table[name]
                run = builder(**kwargs)
                status = 0
                if steps is None:
                    status = run.advance(float(_avakot_config()["time"]["t_end"]))
                else:
                    for k in range(chunks):  # several calls: the chunked advance must give the same
                        status = run.advance(1e9, steps // chunks)
                results[name] = snapshot(run, status)
            else:
                case, order = hard[name]
                run, (steps, t_end) = build_hard(case, order, quick)
                if run is None:
                    results[name] = "skipped (not a saint_venant raster scene)"
                    continue
                status = 0
                frames = 8
                for k in range(1, frames + 1):
                    if steps:
                        status = run.advance(math.inf, min(steps, 400) * k // frames - run.steps)
                    else:
                        t = min(t_end, 4.0) * k / frames
                        status = run.advance(t, 3000)
                results[name] = snapshot(run, status)
        except Exception as exc:  # noqa: BLE001 - reported as a result to compare
            results[name] = f"error: {type(exc).__name__}: {exc}"
    with open(out_path, "wb") as f:
        pickle.dump(results, f)


def run_tree(tree, names, quick):
    fd, path = tempfile.mkstemp(suffix=".pkl", prefix="bitcheck_")
    os.close(fd)
    env = dict(os.environ, PYTHONPATH=str(tree), BITCHECK_TREE=str(tree))
    cmd = [sys.executable, str(Path(__file__).resolve()), "--child", path, "--tree", str(tree)]
    if quick:
        cmd.append("--quick")
    cmd += ["--only", *names]
    subprocess.run(cmd, env=env, check=True, cwd=str(tree))
    with open(path, "rb") as f:
        res = pickle.load(f)
    os.unlink(path)
    return res


def compare(a, b):
    if isinstance(a, str) or isinstance(b, str):
        return a == b, f"{a!s:.80} | {b!s:.80}"
    bad = []
    for key in a:
        floats = np.asarray(a[key]).dtype.kind == "f"
        same = np.array_equal(a[key], b[key], equal_nan=floats)
        if same and floats:  # and the sign bits (-0.0 == +0.0 for array_equal)
            same = np.array_equal(np.signbit(a[key]), np.signbit(b[key]))
        if not same:
            x, y = np.asarray(a[key], float), np.asarray(b[key], float)
            diff = np.nanmax(np.abs(x - y)) if x.shape == y.shape else "shape"
            bad.append(f"{key} (max diff {diff})")
    return not bad, ", ".join(bad)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--base", help="baseline tree")
    ap.add_argument("--tree", default=str(THIS_TREE), help="tree under test (default: this script's)")
    ap.add_argument("--only", nargs="*", help="scene names (or substrings)")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--child", help=argparse.SUPPRESS)
    args = ap.parse_args()
    os.environ.setdefault("BITCHECK_TREE", args.tree)
    if args.child:
        child(args.only, args.child, args.quick)
        return 0
    os.environ["BITCHECK_TREE"] = args.tree
    names = list(scenes(args.quick)) + list(hard_cases(True))
    if args.only:
        names = [n for n in names if any(s == n or s in n for s in args.only)]
    if args.base is None:
        ap.error("--base is needed")
    res_base = run_tree(Path(args.base).resolve(), names, args.quick)
    res_tree = run_tree(Path(args.tree).resolve(), names, args.quick)
    print(f"baseline: {res_base.pop('__file__')}\ntree:     {res_tree.pop('__file__')}")
    failed = 0
    for name in names:
        ok, why = compare(res_base[name], res_tree[name])
        a = res_base[name]
        info = a if isinstance(a, str) else f"steps {int(a['steps'][0])}, t = {a['time'][0]:.4g}, " \
                                            f"wet {int(np.sum(a['h'] > 0))}"
        print(f"{'OK  ' if ok else 'DIFF'} {name:34s} {info}" + ("" if ok else f"  <- {why}"))
        failed += not ok
    print(f"{len(names) - failed} of {len(names)} scenes bit-identical")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
