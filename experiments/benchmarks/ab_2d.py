"""Same-process A/B of the full 2D step between two source trees (issue 8).

    PYTHONPATH=/path/to/baseline python3 experiments/benchmarks/ab_2d.py [case index ...]

The baseline's savage_hutter is imported from PYTHONPATH; this script's own tree is copied (without caches)
to a temporary directory as the package `shp` and imported next to it, so both run in ONE process on the same
machine state, alternating, best of 4 (on a shared machine, rates of separate processes differ by up to 1.6x
from one run to the next; the ratio of one process is far steadier). Prints CPU-time and wall rates and their
ratios for the benchmark scene of bench2d.plane_scene (wet and mostly dry, orders 1 and 2, threads 1 and 2).
The first call compiles the copied tree cold (a few minutes).

    PYTHONPATH=/path/to/baseline python3 experiments/benchmarks/ab_2d.py avakot [T_END [THREADS ...]]

runs the shipped avaKot scenario (experiments/scenarios/avakot, real terrain) to T_END (default 80 s, where it has
come to rest) on each thread count (default 2 1), both trees alternating, best of 3 wall times."""
import math
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

TREE = Path(__file__).resolve().parents[2]
pk = tempfile.mkdtemp(prefix="ab2d_")
shutil.copytree(TREE / "savage_hutter", pk + "/shp", ignore=shutil.ignore_patterns("__pycache__"))
sys.path.insert(0, pk)
import numba
from savage_hutter.grids.raster2d import Raster2D as RB
from shp.grids.raster2d import Raster2D as RP
def tilted_plane(theta_deg, alpha_deg, x, y):
    a = math.radians(alpha_deg)
    return -math.tan(math.radians(theta_deg)) * (x * math.cos(a) + y * math.sin(a))
def scene(R, n, order, wet, threads):
    x = (np.arange(n) - (n - 1) / 2); X, Y = np.meshgrid(x, x)
    z = tilted_plane(30.0, 30.0, X, Y); r = 0.05 * n
    if wet: h = 1.0 + 0.5 * np.exp(-(X ** 2 + Y ** 2) / r ** 2)
    else:
        R2 = (X ** 2 + Y ** 2) / r ** 2; h = np.where(R2 < 1.0, 2.0 * (1.0 - R2), 0.0)
    return R.from_arrays(z, 1.0, thickness=h, boundary={e: "outflow" for e in ("west", "east", "south", "north")},
                         order=order, limiter="minmod", friction_law={"law": "coulomb", "delta_deg": 20.0}, threads=threads)
if len(sys.argv) > 1 and sys.argv[1] == "avakot":
    from savage_hutter.config import load_config as config_b
    from savage_hutter.runner import build_scene as build_b
    from shp.config import load_config as config_p
    from shp.runner import build_scene as build_p
    t_end = float(sys.argv[2]) if len(sys.argv) > 2 else 80.0
    config_path = TREE / "experiments" / "scenarios" / "avakot" / "config.toml"
    trees = (("base", config_b, build_b), ("new", config_p, build_p))
    for _, config, build in trees:
        build(config(config_path)).advance(2.0)  # compile
    for threads in [int(a) for a in sys.argv[3:]] or [2, 1]:
        numba.set_num_threads(threads)
        walls = {}
        for rep in range(3):
            for name, config, build in trees:
                run = build(config(config_path))
                w0 = time.perf_counter()
                run.advance(t_end)
                walls.setdefault(name, []).append(time.perf_counter() - w0)
                print(f"  {name} threads={threads}: {walls[name][-1]:.2f} s, {run.steps} steps", flush=True)
        b, p = min(walls["base"]), min(walls["new"])
        print(f"avaKot to t={t_end:g} s, threads={threads}: base {b:.2f} s new {p:.2f} s ({b / p:4.2f}x)", flush=True)
    sys.exit(0)
cases = [(600, 1, True, 1, 12), (600, 2, True, 1, 6), (1000, 1, False, 1, 150), (1000, 2, False, 1, 100),
         (1000, 1, True, 2, 5), (1000, 1, True, 1, 5), (1000, 2, True, 2, 3), (1000, 2, True, 1, 3)]
if len(sys.argv) > 1: cases = [cases[int(a)] for a in sys.argv[1:]]
for R in (RB, RP):
    for o in (1, 2): scene(R, 30, o, True, 1).advance(1e9, 2); scene(R, 30, o, True, 2).advance(1e9, 2)
for n, order, wet, threads, steps in cases:
    best = {}
    for rep in range(4):
        for name, R in (("base", RB), ("new", RP)):
            run = scene(R, n, order, wet, threads)
            run.advance(1e9, 1)
            c0 = time.process_time(); w0 = time.perf_counter()
            run.advance(1e9, steps)
            c = time.process_time() - c0; w = time.perf_counter() - w0
            b = best.setdefault(name, [1e9, 1e9]); b[0] = min(b[0], c); b[1] = min(b[1], w)
    rb = n * n * steps / best["base"][0] / 1e6; rp = n * n * steps / best["new"][0] / 1e6
    wb = n * n * steps / best["base"][1] / 1e6; wp = n * n * steps / best["new"][1] / 1e6
    print(f"n={n} order={order} {'wet' if wet else 'dry'} threads={threads}: cpu base {rb:6.1f} new {rp:6.1f} M/s ({rp/rb:4.2f}x); "
          f"wall base {wb:6.1f} new {wp:6.1f} M/s ({wp/wb:4.2f}x)", flush=True)
