"""Cold-compile time per numba function of a 2D run (issue 8: CI compiles every kernel cold).

    python3 experiments/benchmarks/compile_prof.py [TREE]

Copies TREE's savage_hutter (default: this checkout) without its numba caches to a temporary directory, points
NUMBA_CACHE_DIR there, runs a small 2D scene at order 1 and 2 (every 2D kernel of a Saint-Venant run), and
prints the compile time of each function, exclusive of the functions it calls (numba's "numba:compile"
events), largest first. An inlined function's time is part of its caller's."""
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

src = sys.argv[1] if len(sys.argv) > 1 else str(Path(__file__).resolve().parents[2])
pk = tempfile.mkdtemp(prefix="cprof_")
shutil.copytree(src + "/savage_hutter", pk + "/savage_hutter", ignore=shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc"))
os.environ["NUMBA_CACHE_DIR"] = pk + "/cache"
sys.path.insert(0, pk)
import numpy as np
from numba.core import event

t0 = time.perf_counter()
with event.install_recorder("numba:compile") as rec:
    from savage_hutter.grids.raster2d import Raster2D
    x = np.arange(30) - 14.5; X, Y = np.meshgrid(x, x)
    z = -0.5 * X
    h = np.where(X**2 + Y**2 < 25, 1.0, 0.0)
    for order in (1, 2):
        R = Raster2D.from_arrays(z, 1.0, thickness=h, boundary={e: "outflow" for e in ("west", "east", "south", "north")},
                                 order=order, limiter="minmod", friction_law={"law": "coulomb", "delta_deg": 20.0})
        R.advance(1e9, 3)
total = time.perf_counter() - t0
rows = []
for ts, ev in rec.buffer:
    key = ev.data["dispatcher"].py_func.__qualname__ if "dispatcher" in ev.data else str(ev.data)
    mod = ev.data["dispatcher"].py_func.__module__ if "dispatcher" in ev.data else ""
    if ev.is_start:
        rows.append([mod + "." + key, ts, None])
    else:
        for r in reversed(rows):
            if r[0] == mod + "." + key and r[2] is None:
                r[2] = ts; break
# exclusive time: subtract nested compiles
rows.sort(key=lambda r: r[1])
excl = {}
for a in rows:
    d = a[2] - a[1]
    inner = sum(b[2] - b[1] for b in rows if b is not a and b[1] > a[1] and b[2] < a[2]
                and not any(c is not a and c is not b and c[1] < b[1] and c[2] > b[2] and c[1] > a[1] for c in rows))
    excl[a[0]] = excl.get(a[0], 0.0) + d - inner
for k, v in sorted(excl.items(), key=lambda kv: -kv[1])[:25]:
    print(f"{v:7.2f} s  {k}")
print(f"total {total:.1f} s, sum excl {sum(excl.values()):.1f}")
