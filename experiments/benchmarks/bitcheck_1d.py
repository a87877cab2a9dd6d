"""Bit-identity check of the 1D chute solver between two source trees (issue 8, performance work).

    python3 experiments/benchmarks/bitcheck_1d.py --base /path/to/baseline/tree [--tree /path/to/this/tree]
        [--only NAME ...] [--t-cap SECONDS]

Runs every 1D Saint-Venant config shipped under experiments/ (erosion-coupled and order-parameter friction
scenes included; the reduced models, which have kernels of their own, are left out) and the synthetic scenes
below through `savage_hutter.runner.run` (config -> NetCDF), in one process per tree (PYTHONPATH = the tree),
with t_end capped at --t-cap (default 30 s). Compares every data variable and coordinate of the two NetCDF files
with np.array_equal (NaN equal to NaN) and the sign bits of float variables, and their global attributes (step
count, boundary budgets, status) but the wall time, creation time, version and config echo. Exit status 1 on any difference, on a scene that fails in
both trees, and when no scene was compared.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import tomllib
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
THIS_TREE = HERE.parents[1]

_BOX = {"shape": "box", "x_start": -1000.0, "x_end": 0.0, "thickness": 20.0}


def _dam(order, initial=None, boundary=None, law=None, cells=4000, t_end=20.0, **numerics):
    return {
        "domain": {"x_min": -1400.0, "x_max": 1400.0, "cells": cells, "slope_deg": 35.0},
        "initial": initial or _BOX,
        "friction": law or {"law": "coulomb", "delta_deg": 27.0},
        "numerics": dict({"order": order, "limiter": "minmod", "cfl": 0.45}, **numerics),
        "boundary": boundary or {"left": "outflow", "right": "outflow"},
        "time": {"t_end": t_end},
        "output": {"every": t_end / 5, "plots": []},
    }


def synthetic_scenes() -> dict:
    """The throughput benchmark's scenes (experiments/benchmarks/run.py) and small variations: both orders, every
    limiter, walls, a release that leaves through an outflow edge, a small box far from the edges, ramped
    inflows."""
    scenes = {}
    for order in (1, 2):
        scenes[f"dam_break_o{order}"] = _dam(order)
        scenes[f"small_box_o{order}"] = _dam(order, {"shape": "box", "x_start": -1.4, "x_end": 0.0,
                                                     "thickness": 20.0})
        scenes[f"uniform_sliding_o{order}"] = _dam(order, {"shape": "uniform", "thickness": 20.0,
                                                           "velocity": 1.0}, cells=2000, t_end=5.0)
        scenes[f"walls_o{order}"] = _dam(order, boundary={"left": "wall", "right": "wall"}, t_end=60.0)
        scenes[f"leaves_o{order}"] = _dam(order, {"shape": "box", "x_start": 1200.0, "x_end": 1390.0,
                                                  "thickness": 5.0}, t_end=30.0)
        scenes[f"stage_start_o{order}"] = _dam(order, source_thickness="stage_start")
        if order == 2:
            for limiter in ("van_leer", "mc"):
                scenes[f"dam_break_o2_{limiter}"] = _dam(order, limiter=limiter)
                scenes[f"walls_o2_{limiter}"] = _dam(order, boundary={"left": "wall", "right": "wall"}, t_end=60.0,
                                                     limiter=limiter)
        # a ramped inflow (zero until 2 s), on either side, into a chute dry but for a small box in its middle
        ramp = {"inflow": {"file": "RAMP_CSV"}}
        dry = {"shape": "box", "x_start": 0.0, "x_end": 1.4, "thickness": 1.0}
        scenes[f"ramped_inflow_left_o{order}"] = _dam(order, dry, {"left": ramp, "right": "outflow"}, t_end=10.0)
        scenes[f"ramped_inflow_right_o{order}"] = _dam(order, dry, {"left": "outflow", "right": ramp}, t_end=10.0)
    return scenes


RAMP_CSV = "t,q\n0,0\n2,0\n2.5,4\n6,4\n6.5,0\n10,0\n"


def shipped_configs() -> dict:
    """name -> path of every TOML under experiments/ that is a 1D scene (a [domain] table with cells)."""
    found = {}
    for path in sorted((THIS_TREE / "experiments").rglob("*.toml")):
        if "benchmarks" in path.parts:
            continue
        try:
            raw = tomllib.loads(path.read_text())
        except tomllib.TOMLDecodeError:
            continue
        domain = raw.get("domain", {})
        if not isinstance(domain, dict) or "cells" not in domain:
            continue
        found[str(path.relative_to(THIS_TREE / "experiments"))] = str(path)
    return found


CHILD = r"""
import json, sys, math, traceback
from pathlib import Path
from savage_hutter.config import load_config
from savage_hutter.runner import run
jobs = json.loads(sys.argv[1])
out_dir = Path(sys.argv[2])
t_cap = float(sys.argv[3])
report = {}
for name, source in jobs.items():
    try:
        cfg = load_config(source)
        if cfg["scene"]["dimension"] != 1 or (cfg["scene"]["equations"] != "saint_venant"):
            report[name] = "skipped: not a 1D Saint-Venant scene"
            continue
        overrides = []
        if cfg["time"]["t_end"] > t_cap:
            overrides.append(f"time.t_end={t_cap}")
        target = out_dir / (name.replace("/", "__") + ".nc")
        run(source, output=target, overrides=overrides, quiet=True)
        report[name] = "ok"
    except Exception as exc:
        report[name] = "error: " + "".join(traceback.format_exception_only(type(exc), exc)).strip()
print(json.dumps(report))
"""


def run_tree(tree: Path, jobs: dict, out_dir: Path, t_cap: float) -> dict:
    env = dict(os.environ, PYTHONPATH=str(tree))
    proc = subprocess.run([sys.executable, "-c", CHILD, json.dumps(jobs), str(out_dir), str(t_cap)],
                          env=env, capture_output=True, text=True, cwd=str(tree))
    if proc.returncode != 0:
        sys.exit(f"child for {tree} failed:\n{proc.stderr[-3000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def compare(path_a: Path, path_b: Path) -> list[str]:
    import xarray as xr

    diffs = []
    with xr.open_dataset(path_a) as a, xr.open_dataset(path_b) as b:
        # the run's global attributes (steps, boundary budgets, status), but for its wall time, the creation time,
        # the version and the config echoed (an input; a tree older than 4dbed45 lists inflow keys in a set's order)
        for key in sorted((set(a.attrs) | set(b.attrs)) - {"wall_time_s", "history", "source", "config"}):
            if str(a.attrs.get(key)) != str(b.attrs.get(key)):
                diffs.append(f"attribute {key}: {a.attrs.get(key)!r} vs {b.attrs.get(key)!r}")
        names = sorted(set(a.variables) | set(b.variables))
        for v in names:
            if v not in a.variables or v not in b.variables:
                diffs.append(f"{v}: only in one file")
                continue
            x = a[v].values
            y = b[v].values
            if x.shape != y.shape:
                diffs.append(f"{v}: shape {x.shape} vs {y.shape}")
            elif not np.array_equal(x, y, equal_nan=x.dtype.kind == "f"):
                if x.dtype.kind == "f":
                    err = np.nanmax(np.abs(x - y))
                    diffs.append(f"{v}: differs, max |diff| {err:.3g}")
                else:
                    diffs.append(f"{v}: differs")
            elif x.dtype.kind == "f" and not np.array_equal(np.signbit(x), np.signbit(y)):
                diffs.append(f"{v}: sign bits differ")
    return diffs


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--base", required=True, type=Path)
    parser.add_argument("--tree", default=THIS_TREE, type=Path)
    parser.add_argument("--only", action="append", default=[])
    parser.add_argument("--t-cap", type=float, default=30.0)
    args = parser.parse_args()
    jobs = dict(shipped_configs())
    with tempfile.TemporaryDirectory(prefix="bitcheck1d_") as tmp:
        tmp = Path(tmp)
        ramp = tmp / "ramp.csv"
        ramp.write_text(RAMP_CSV)
        for name, raw in synthetic_scenes().items():
            path = tmp / f"{name}.toml"
            path.write_text(_toml(raw).replace("RAMP_CSV", str(ramp)))
            jobs[name] = str(path)
        if args.only:
            jobs = {k: v for k, v in jobs.items() if any(o in k for o in args.only)}
        out_a, out_b = tmp / "base", tmp / "tree"
        out_a.mkdir()
        out_b.mkdir()
        rep_a = run_tree(args.base.resolve(), jobs, out_a, args.t_cap)
        rep_b = run_tree(args.tree.resolve(), jobs, out_b, args.t_cap)
        failures = 0
        compared = 0
        for name in jobs:
            ra, rb = rep_a.get(name), rep_b.get(name)
            if ra != rb:
                print(f"DIFF {name}: base {ra!r}, tree {rb!r}")
                failures += 1
                continue
            if ra != "ok":
                print(f"  -- {name}: {ra}")
                if not ra.startswith("skipped"):
                    failures += 1  # the same error in both trees checks nothing
                continue
            file = name.replace("/", "__") + ".nc"
            diffs = compare(out_a / file, out_b / file)
            compared += 1
            if diffs:
                failures += 1
                print(f"DIFF {name}: " + "; ".join(diffs))
            else:
                print(f"  ok {name}")
        print(f"{compared} scenes compared, {failures} with differences or errors")
        return 1 if failures or compared == 0 else 0


def _toml_value(value) -> str:
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{k} = {_toml_value(v)}" for k, v in value.items()) + " }"
    return json.dumps(value)


def _toml(raw: dict) -> str:
    lines = []
    for table, values in raw.items():
        lines.append(f"[{table}]")
        lines += [f"{key} = {_toml_value(value)}" for key, value in values.items()]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    sys.exit(main())
