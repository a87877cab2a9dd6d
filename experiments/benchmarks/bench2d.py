"""2D benchmarks of issue 8 (performance), run by experiments/benchmarks/run.py.

Sections (each rewritten in BENCHMARKS.md by run.py):
- throughput_2d: cell-updates/s of the full 2D step (core.raster2d.advance: ghosts, fluxes, locks, stage
  updates, friction, peaks, wet box), one thread, order 1 and 2, on a wet and a mostly dry domain, next to
  the C reference kernel (experiments/benchmarks/c_reference/hll2d.c, the bare first-order HLL + Coulomb
  update, gcc -O3 -ffast-math -march=native, skipped without a C compiler; its vectorised sweep is the reference,
  its scalar sweep is shown beside it) and the same bare model in numba (numba_reference.py), run in the same
  benchmark; memory per cell; output cost.
- scaling_2d: 1 and 2 threads at 1000 x 1000, the project and both references.
- startup_2d: a fresh process to the first 2D step, cold (numba cache cleared) and warm.
- pyclaw_2d: PyClaw classic (clawpack, Fortran) second order on a 2D shallow-water dam break of the same size
  as the project's second-order run (skipped when clawpack is not installed: `pip install .[pyclaw]`).
- crop_2d: a 50 x 50-cell release on a 2000 x 2000 DEM against the same release on a 250 x 250 crop.
- work_precision_2d: error against wall time, order 1 and 2, for the 2D inclined-plane dam break (Mangeney,
  exact solution) and the 2D parabolic cap (Hutter et al. 1993 paraboloid, frictionless, where the similarity
  solution is exact).

A cell-update is one cell advanced by one full time step (all Runge-Kutta stages). Per-core rates are given
from the wall time and from the process CPU time of a one-thread run: on this shared machine other processes
take cores, and the CPU time is the better measure of what one core does (the wall time is the honest upper
bound). Ratios are taken between numbers of the same run.
"""
from __future__ import annotations

import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(HERE))

from savage_hutter import analytic  # noqa: E402
from timing import fmt_time, time_to_reach  # noqa: E402
from savage_hutter.core import raster2d as k2d  # noqa: E402
from savage_hutter.grids.raster2d import Raster2D  # noqa: E402

OUTFLOW = {e: "outflow" for e in ("west", "east", "south", "north")}
WALLS = {e: "wall" for e in ("west", "east", "south", "north")}
COULOMB = {"law": "coulomb", "delta_deg": 20.0}


def tilted_plane(theta_deg, alpha_deg, x, y):
    a = math.radians(alpha_deg)
    return -math.tan(math.radians(theta_deg)) * (x * math.cos(a) + y * math.sin(a))


def plane_scene(n: int, order: int, wet: bool = True, threads=None, limiter="minmod") -> Raster2D:
    """n x n cells of 1 m on a 30 deg plane falling towards azimuth 30 deg, Coulomb 20 deg, outflow edges.
    wet: a 1 m layer with a 0.5 m Gaussian hump (every cell flows); else a paraboloid of radius 0.05 n in the
    middle (about 1 % of the cells wet at the start)."""
    x = (np.arange(n) - (n - 1) / 2)
    X, Y = np.meshgrid(x, x)
    z = tilted_plane(30.0, 30.0, X, Y)
    r = 0.05 * n
    if wet:
        h = 1.0 + 0.5 * np.exp(-(X ** 2 + Y ** 2) / r ** 2)
    else:
        R2 = (X ** 2 + Y ** 2) / r ** 2
        h = np.where(R2 < 1.0, 2.0 * (1.0 - R2), 0.0)
    return Raster2D.from_arrays(z, 1.0, thickness=h, boundary=OUTFLOW, order=order, limiter=limiter,
                                friction_law=COULOMB, threads=threads)


def timed_steps(make, steps: int, repeats: int, skip: int = 0):
    """Best wall and CPU time of `advance(1e9, steps)` over repeats (fresh run each, after `skip` untimed steps);
    returns (wall, cpu, run)."""
    best_wall = best_cpu = math.inf
    run = None
    for _ in range(repeats):
        run = make()
        if skip:
            run.advance(1e9, skip)
        w0, c0 = time.perf_counter(), time.process_time()
        status = run.advance(1e9, steps)
        wall, cpu = time.perf_counter() - w0, time.process_time() - c0
        if status not in (k2d.STATUS_OK, k2d.STATUS_STEP_LIMIT):
            raise RuntimeError(f"advance failed with status {status}")
        best_wall, best_cpu = min(best_wall, wall), min(best_cpu, cpu)
    return best_wall, best_cpu, run


def warm_up() -> float:
    t0 = time.perf_counter()
    for order in (1, 2):
        plane_scene(20, order).advance(1e9, 2)
        plane_scene(20, order, wet=False).advance(1e9, 2)
    return time.perf_counter() - t0


# ---------------------------------------------------------------------------------------------
# C reference
def build_c_reference(out_dir: Path) -> tuple[Path | None, str]:
    cc = shutil.which(os.environ.get("CC", "gcc")) or shutil.which("cc")
    if cc is None:
        return None, "no C compiler found"
    src = HERE / "c_reference" / "hll2d.c"
    exe = out_dir / "hll2d"
    flags = ["-O3", "-ffast-math", "-march=native"]
    for extra in (["-fopenmp"], []):
        cmd = [cc, *flags, *extra, "-o", str(exe), str(src), "-lm"]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode == 0:
            version = subprocess.run([cc, "--version"], capture_output=True, text=True).stdout.splitlines()[0]
            return exe, f"`{Path(cc).name} {' '.join(flags + extra)}` ({version})"
    return None, f"compilation failed: {proc.stderr.strip()[:200]}"


C_KERNELS = {"vector": "C reference, vectorised (bare 1st-order HLL + Coulomb, flat metric)",
             "scalar": "C reference, scalar (the same sweep with if/else HLL, not vectorised)"}


def run_c(exe: Path, n: int, steps: int, threads: int, repeats: int, kernel: str = "vector") -> dict:
    """Best (wall) of `repeats` runs of the C reference; kernel "vector" (branch-free row loops that gcc vectorises:
    the reference of must-show 1) or "scalar" (the same sweep with if/else HLL)."""
    best = None
    for _ in range(repeats):
        out = subprocess.run([str(exe), str(n), str(steps), str(threads), kernel], capture_output=True, text=True,
                             check=True)
        r = json.loads(out.stdout.strip().splitlines()[-1])
        if best is None or r["wall_s"] < best["wall_s"]:
            best = dict(r, cpu_best=min(r["cpu_s"], best["cpu_best"]) if best else r["cpu_s"])
        else:
            best["cpu_best"] = min(best["cpu_best"], r["cpu_s"])
    return best


def run_numba_reference(n: int, steps: int, threads: int, repeats: int) -> dict:
    """Best (wall) of `repeats` runs of numba_reference.py's bare kernel (compiled or loaded from its cache first)."""
    import numba_reference

    numba_reference.warm_up()
    runs = [numba_reference.run(n, steps, threads) for _ in range(repeats)]
    best = min(runs, key=lambda r: r["wall_s"])
    return dict(best, rate_cpu=n * n * steps / min(r["cpu_s"] for r in runs))


# ---------------------------------------------------------------------------------------------
def memory_per_cell(run: Raster2D) -> dict:
    arrays = {name: value for name, value in vars(run).items() if isinstance(value, np.ndarray)}
    total = sum(a.nbytes for a in arrays.values())
    cells = run.z.size
    big = {name: a.nbytes / cells for name, a in arrays.items() if a.nbytes / cells >= 1.0}
    return {"bytes_per_cell": total / cells, "by_array": big}


def rss_bytes() -> int:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) * 1024
    return 0


def output_cost(n: int, frames: int) -> dict:
    """Per-frame cost of the 2D NetCDF writer of the runner (output.raster_writer, what `savage-hutter run`
    writes per frame: h, u, v, volume, kinetic energy; compressed) against the cost of a step."""
    from savage_hutter.output import raster_writer

    run = plane_scene(n, 2)
    run.advance(1e9, 1)
    tmp = Path(tempfile.mkdtemp(prefix="sh_out_"))
    try:
        writer = raster_writer(tmp / "x.nc", run.x, run.y, run.z, {"title": "bench"}, "double", "", None, 0.01)
        times = []
        for _ in range(frames):
            run.advance(1e9, 1)
            t0 = time.perf_counter()
            writer.write_frame(run.time, h=run.thickness, u=run.velocity_x, v=run.velocity_y, volume=run.volume(),
                               kinetic_energy=run.kinetic_energy())
            times.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        writer.close("ok", {"h_max": run.h_max, "speed_max": run.speed_max, "pressure_max": run.pressure_max,
                            "arrival_time": run.arrival_time, "deposit": run.thickness}, {"steps": run.steps})
        close = time.perf_counter() - t0
        size = sum(p.stat().st_size for p in tmp.iterdir())
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    wall, _, _ = timed_steps(lambda: plane_scene(n, 2), 5, 1)
    return {"n": n, "frames": frames, "frame_s": float(np.median(times)), "close_s": close, "step_s": wall / 5,
            "file_bytes": size}


def bench_throughput(quick: bool, c_exe: Path | None) -> dict:
    n_wet = 300 if quick else 600
    n_dry = 500 if quick else 1000
    target = 4e6 if quick else 2e7
    repeats = 1 if quick else 3
    rows = []
    cases = [("wet (every cell flows)", n_wet, True), ("mostly dry (1 % wet at t = 0)", n_dry, False)]
    for label, n, wet in cases:
        for order in (1, 2):
            steps = max(5, int(target / (n * n * (1 if wet else 0.05))))
            if not wet:
                steps = min(steps, 400)
            wall, cpu, run = timed_steps(lambda: plane_scene(n, order, wet, threads=1), steps, repeats)
            box = run.box
            box_cells = (box[1] - box[0]) * (box[3] - box[2])
            wet_end = float(np.mean(run.thickness > 0))
            rows.append({"case": label, "n": n, "order": order, "steps": run.steps, "wall_s": wall, "cpu_s": cpu,
                         "rate_wall": n * n * run.steps / wall, "rate_cpu": n * n * run.steps / cpu,
                         "wet_end": wet_end, "box_fraction_end": box_cells / (n * n)})
            if wet:
                # the same number of steps after one untimed step: what the steps of a long run cost, without the
                # first step from rest (every resting cell tested as a step in the bed) and the first touch of the
                # run's fresh arrays
                f_wall, f_cpu, _ = timed_steps(lambda: plane_scene(n, order, wet, threads=1), steps, repeats, skip=1)
                rows[-1].update(flow_wall_s=f_wall, flow_rate_wall=n * n * steps / f_wall,
                                flow_rate_cpu=n * n * steps / f_cpu)
            flowing = (f"; flowing {rows[-1]['flow_rate_wall'] / 1e6:.1f} M/s (wall) "
                       f"{rows[-1]['flow_rate_cpu'] / 1e6:.1f} M/s (cpu)" if wet else "")
            print(f"  {label:30s} n={n} order={order} steps={run.steps} wall={fmt_time(wall)} cpu={fmt_time(cpu)} "
                  f"{rows[-1]['rate_wall'] / 1e6:6.1f} M/s (wall) {rows[-1]['rate_cpu'] / 1e6:6.1f} M/s (cpu) "
                  f"wet {100 * wet_end:.1f} %{flowing}", flush=True)
    c_rows = {}
    if c_exe is not None:
        steps = rows[0]["steps"]
        for kernel in C_KERNELS:
            c_row = run_c(c_exe, n_wet, steps, 1, repeats, kernel)
            c_row["rate_cpu"] = c_row["cells"] * c_row["steps"] / c_row["cpu_best"]
            c_rows[kernel] = c_row
            print(f"  C reference ({kernel}) n={n_wet} steps={steps}: {c_row['updates_per_s'] / 1e6:.1f} M/s (wall) "
                  f"{c_row['rate_cpu'] / 1e6:.1f} M/s (cpu)", flush=True)
    numba_row = run_numba_reference(n_wet, rows[0]["steps"], 1, repeats)
    print(f"  numba reference n={n_wet}: {numba_row['updates_per_s'] / 1e6:.1f} M/s (wall) "
          f"{numba_row['rate_cpu'] / 1e6:.1f} M/s (cpu)", flush=True)
    mem_run = plane_scene(n_wet, 2)
    mem = memory_per_cell(mem_run)
    rss0 = rss_bytes()
    big = plane_scene(n_dry, 2)
    rss1 = rss_bytes()
    mem["rss_per_cell"] = (rss1 - rss0) / big.z.size
    mem["rss_n"] = n_dry
    del big, mem_run
    out = output_cost(n_wet, 3 if quick else 5)
    print(f"  memory {mem['bytes_per_cell']:.0f} B/cell (arrays), RSS growth {mem['rss_per_cell']:.0f} B/cell; "
          f"output {fmt_time(out['frame_s'])} per frame vs {fmt_time(out['step_s'])} per step", flush=True)
    return {"rows": rows, "c": c_rows, "numba": numba_row, "memory": mem, "output": out, "n_wet": n_wet}


def markdown_throughput(res: dict, info: str, c_info: str, quick: bool) -> str:
    rows, c_rows = res["rows"], res["c"] or {}
    c = c_rows.get("vector")
    lines = ["## 2D cell-update throughput, memory and output cost" + (" (QUICK run)" if quick else ""), "", info, "",
             "Full 2D step of `Raster2D.advance(1e9, steps)` (ghosts, HLL fluxes with the terrain metric and tensor "
             "pressure, locked faces, stage updates with gravity and implicit Coulomb friction, film-speed bound, "
             "peaks, wet box), ONE numba thread, best of the repeats; the scene of `bench2d.plane_scene`: 1 m cells "
             "on a 30 deg plane falling towards azimuth 30 deg, Coulomb 20 deg, outflow edges, order 2 with minmod. "
             "Rates count every cell of the grid (on the mostly dry grid, the cells outside the wet box cost "
             "nothing). `cpu` rates use the process CPU time, `wall` rates the wall time; the machine is shared "
             "with other engineers' test runs, so the wall time includes waiting for a core. The runs start at "
             "t = 0 of a fresh run, so they include its first step from rest (every resting cell is tested as a "
             "step in the bed) and the first touch of its fresh arrays; `flowing` is the same number of steps after "
             "one untimed step, what the steps of a long run cost.", "",
             "| case | cells | order | steps | wet at end (%) | box at end (%) | wall time | M cell-updates/s (wall) | "
             "M cell-updates/s (cpu) | flowing: M cell-updates/s (cpu) |",
             "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        flowing = f"{r['flow_rate_cpu'] / 1e6:.1f}" if "flow_rate_cpu" in r else "-"
        lines.append(f"| {r['case']} | {r['n']}x{r['n']} | {r['order']} | {r['steps']} | {100 * r['wet_end']:.1f} | "
                     f"{100 * r['box_fraction_end']:.1f} | {fmt_time(r['wall_s'])} | {r['rate_wall'] / 1e6:.1f} | "
                     f"{r['rate_cpu'] / 1e6:.1f} | {flowing} |")
    wet1, wet2 = rows[0], rows[1]
    for kernel, r in c_rows.items():
        lines.append(f"| {C_KERNELS[kernel]} | {res['n_wet']}x{res['n_wet']} | 1 | "
                     f"{r['steps']} | 100 | - | {fmt_time(r['wall_s'])} | {r['updates_per_s'] / 1e6:.1f} | "
                     f"{r['rate_cpu'] / 1e6:.1f} | - |")
    nb = res.get("numba")
    if nb is not None:
        lines.append(f"| numba reference (the same bare model, `numba_reference.py`) | {res['n_wet']}x{res['n_wet']} | 1 | "
                     f"{nb['steps']} | 100 | - | {fmt_time(nb['wall_s'])} | {nb['updates_per_s'] / 1e6:.1f} | "
                     f"{nb['rate_cpu'] / 1e6:.1f} | - |")
    lines += ["", "Ratios (same run):", ""]
    if nb is not None:
        lines.append(f"- project first order / the bare model in numba: {wet1['rate_cpu'] / nb['rate_cpu']:.2f} (cpu): "
                     "what the full step's physics and bookkeeping cost against the bare HLL + Coulomb sweep in the "
                     "same compiler.")
    if c is not None:
        lines.append(f"- project first order / C reference (vectorised): {wet1['rate_cpu'] / c['rate_cpu']:.2f} (cpu), "
                     f"{wet1['rate_wall'] / c['updates_per_s']:.2f} (wall); target >= 0.5. C compiled with {c_info}. "
                     "The references time their steps after one untimed step (the first write to fresh memory "
                     "costs this VM page faults that varied 2.6x between runs), as the project's `flowing` rates: "
                     "the like-for-like ratio is the flowing one below.")
        if "scalar" in c_rows:
            s_ = c_rows["scalar"]
            lines.append(f"- against the scalar C sweep (the same model, if/else HLL, not vectorised): "
                         f"{wet1['rate_cpu'] / s_['rate_cpu']:.2f} (cpu); the vectorised sweep is "
                         f"{c['rate_cpu'] / s_['rate_cpu']:.1f}x the scalar one.")
    else:
        lines.append(f"- C reference skipped: {c_info}.")
    lines.append(f"- project first order, absolute: {wet1['rate_cpu'] / 1e6:.1f} M cell-updates/s per core (cpu), "
                 f"{wet1['rate_wall'] / 1e6:.1f} (wall); target >= 50.")
    if "flow_rate_cpu" in wet1:
        ratio = f", {wet1['flow_rate_cpu'] / c['rate_cpu']:.2f} of the vectorised C reference" if c is not None else ""
        lines.append(f"- flowing steps alone, first order: {wet1['flow_rate_cpu'] / 1e6:.1f} M cell-updates/s per core "
                     f"(cpu){ratio}; second order {wet2['flow_rate_cpu'] / 1e6:.1f}.")
    lines.append(f"- second order / first order: {wet2['rate_cpu'] / wet1['rate_cpu']:.2f} (cpu), "
                 f"{wet2['rate_wall'] / wet1['rate_wall']:.2f} (wall); target >= 0.3.")
    mem, out = res["memory"], res["output"]
    parts = ", ".join(f"{k} {v:.0f}" for k, v in sorted(mem["by_array"].items(), key=lambda kv: -kv[1]))
    lines += ["", f"Memory: {mem['bytes_per_cell']:.0f} bytes per cell in the arrays of a Raster2D run ({parts}); "
              f"the resident set grew by {mem['rss_per_cell']:.0f} bytes per cell when a {mem['rss_n']}x{mem['rss_n']} "
              "run was built (the work planes are touched only where the box computes).",
              "", f"Output (excluded from the rates above): one frame of the runner's NetCDF writer (h, u, v, volume, "
              f"kinetic energy; compressed) at {out['n']}x{out['n']} costs {fmt_time(out['frame_s'])} (median of "
              f"{out['frames']}), against {fmt_time(out['step_s'])} per order-2 step; closing the file with the peak "
              f"fields {fmt_time(out['close_s'])}; {out['file_bytes'] / 1e6:.1f} MB for {out['frames']} frames."]
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------------
def bench_scaling(quick: bool, c_exe: Path | None) -> dict:
    import numba

    n = 500 if quick else 1000
    steps = 4 if quick else 10
    repeats = 1 if quick else 4  # round-robin; the best of 4: two runs of 2 gave 1.37x and 1.72x for the same code
    have = numba.config.NUMBA_NUM_THREADS
    rows = []
    # from rest: the run's first steps, the first of which tests every resting cell as a step in the bed
    # (core/raster2d._step_holds) and costs several later steps; flowing: the same number of steps after one
    # untimed step, the cost of the steps of a long run
    for order in (1, 2):
        for label, skip in (("from rest", 0), ("flowing", 1)):
            best = {}
            for _ in range(repeats):  # round-robin over the thread counts
                for threads in (1, 2):
                    if threads > have:
                        continue
                    wall, cpu, run = timed_steps(lambda: plane_scene(n, order, threads=threads), steps, 1, skip)
                    best[threads] = min(best.get(threads, math.inf), wall)
            for threads, wall in sorted(best.items()):
                rows.append({"what": f"project, order {order}, {label}", "threads": threads, "wall_s": wall,
                             "rate": n * n * steps / wall, "speedup": best[1] / wall})
                print(f"  order {order} {label} threads {threads}: {fmt_time(wall)} {n * n * steps / wall / 1e6:.1f} "
                      f"M/s speed-up {best[1] / wall:.2f}", flush=True)
    if c_exe is not None:
        for kernel in C_KERNELS:
            best = {t: run_c(c_exe, n, steps, t, repeats, kernel) for t in (1, 2)}
            for t, r in best.items():
                rows.append({"what": f"C reference, {kernel}", "threads": t, "wall_s": r["wall_s"],
                             "rate": r["updates_per_s"], "speedup": best[1]["wall_s"] / r["wall_s"]})
                print(f"  C {kernel} threads {t}: {r['updates_per_s'] / 1e6:.1f} M/s", flush=True)
    best = {t: run_numba_reference(n, steps, t, repeats) for t in (1, 2) if t <= have}
    for t, r in best.items():
        rows.append({"what": "numba reference (bare model)", "threads": t, "wall_s": r["wall_s"],
                     "rate": r["updates_per_s"], "speedup": best[1]["wall_s"] / r["wall_s"]})
        print(f"  numba reference threads {t}: {r['updates_per_s'] / 1e6:.1f} M/s", flush=True)
    return {"n": n, "steps": steps, "rows": rows, "numba_threads": have}


def markdown_scaling(res: dict, info: str, quick: bool) -> str:
    n = res["n"]
    lines = ["## 2D scaling on 2 cores" + (" (QUICK run)" if quick else ""), "", info, "",
             f"The wet scene of the throughput section at {n}x{n} ({n * n / 1e6:g} M cells), {res['steps']} steps, "
             "`Raster2D(threads=1 | 2)` (numba prange over rows), wall time, best of the repeats; 'from rest': "
             "the first steps of the run, whose first step tests every resting cell as a step in the bed "
             "(`core/raster2d._step_holds`, several times a later step); 'flowing': the same number of steps "
             "after one untimed step, what the steps of a long run cost; the repeats go "
             "round-robin over the thread counts. The C reference splits the rows between OpenMP threads, the numba "
             "reference (the same bare model, `numba_reference.py`) between numba threads; both time their steps "
             "after one untimed step, like the project's 'flowing' rows. "
             "The machine's 2 cores are shared with other engineers' processes, which caps any 2-thread speed-up "
             "(see the load average).", "",
             "| code | threads | wall time | M cell-updates/s | speed-up |", "|---|---:|---:|---:|---:|"]
    for r in res["rows"]:
        lines.append(f"| {r['what']} | {r['threads']} | {fmt_time(r['wall_s'])} | {r['rate'] / 1e6:.1f} | {r['speedup']:.2f} |")
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------------
STARTUP_PROBE = """
import json, time
t0 = time.perf_counter()
import numpy as np
from savage_hutter.grids.raster2d import Raster2D
t1 = time.perf_counter()
x = np.arange(40.0)
X, Y = np.meshgrid(x, x)
h = np.where((X - 20) ** 2 + (Y - 20) ** 2 < 36, 1.0, 0.0)
run = Raster2D.from_arrays(-0.5 * X, 1.0, thickness=h, order=ORDER, friction_law={"law": "coulomb", "delta_deg": 20.0})
t2 = time.perf_counter()
run.advance(1e9, 1)
t3 = time.perf_counter()
run.advance(1e9, 1)
t4 = time.perf_counter()
import landlab
t5 = time.perf_counter()
print(json.dumps({"imports": t1 - t0, "build": t2 - t1, "first_step": t3 - t2, "second_step": t4 - t3,
                  "landlab_import": t5 - t4}))
"""


def _probe(order: int) -> dict:
    start = time.perf_counter()
    proc = subprocess.run([sys.executable, "-c", STARTUP_PROBE.replace("ORDER", str(order))], cwd=ROOT,
                          capture_output=True, text=True)
    total = time.perf_counter() - start
    if proc.returncode != 0:
        raise RuntimeError(proc.stderr)
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    out["total"] = total
    return out


def bench_startup(quick: bool, clear_cache) -> dict:
    deleted = clear_cache()
    cold = _probe(2)
    warm = min((_probe(2) for _ in range(1 if quick else 3)), key=lambda p: p["total"])
    print(f"  2D cold: {json.dumps({k: round(v, 3) for k, v in cold.items()})}", flush=True)
    print(f"  2D warm: {json.dumps({k: round(v, 3) for k, v in warm.items()})}", flush=True)
    return {"cold": cold, "warm": warm, "deleted": deleted}


def markdown_startup(res: dict, info: str, quick: bool) -> str:
    lines = ["## 2D start-up" + (" (QUICK run)" if quick else ""), "", info, "",
             "A fresh `python -c` process imports `savage_hutter.grids.raster2d`, builds a 40x40 Raster2D (order 2, "
             "Coulomb) from arrays and calls `advance(1e9, 1)` twice, then imports landlab (which the config/CLI path "
             "and the landlab component need; the from-arrays path does not). Cold: every numba cache file of "
             f"savage_hutter deleted first ({res['deleted']} files), so the 2D kernels are compiled in the first step; "
             "warm: a following process, which loads them from the cache" + ("" if quick else " (best of 3)") + ".", "",
             "| case | imports | build | first step | second step | landlab import | process total |",
             "|---|---:|---:|---:|---:|---:|---:|"]
    for name in ("cold", "warm"):
        p = res[name]
        lines.append(f"| {name} | {p['imports']:.2f} s | {p['build'] * 1e3:.0f} ms | {p['first_step']:.2f} s | "
                     f"{p['second_step'] * 1e6:.0f} us | {p['landlab_import']:.2f} s | {p['total']:.2f} s |")
    w = res["warm"]
    lines += ["", f"Warm 2D time to the first step (imports + build + first step): "
              f"{w['imports'] + w['build'] + w['first_step']:.2f} s, plus {w['landlab_import']:.2f} s for landlab "
              "when it is used. The 1D warm start is in the 1D start-up section."]
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------------
def bench_pyclaw(quick: bool) -> dict | None:
    """PyClaw run in a scratch directory (PyClaw writes pyclaw.log into the working directory)."""
    cwd = os.getcwd()
    scratch = tempfile.mkdtemp(prefix="sh_pyclaw_")
    os.chdir(scratch)
    try:
        return _bench_pyclaw(quick)
    finally:
        os.chdir(cwd)
        shutil.rmtree(scratch, ignore_errors=True)


def _bench_pyclaw(quick: bool) -> dict | None:
    try:
        from clawpack import pyclaw, riemann
    except ImportError:
        return None
    n = 150 if quick else 300
    results = {}
    for order in (1, 2):
        solver = pyclaw.ClawSolver2D(riemann.shallow_roe_with_efix_2D)
        solver.order = order
        solver.limiters = pyclaw.limiters.tvd.MC
        solver.dimensional_split = False
        solver.transverse_waves = 2
        solver.bc_lower[0] = solver.bc_upper[0] = pyclaw.BC.extrap
        solver.bc_lower[1] = solver.bc_upper[1] = pyclaw.BC.extrap
        solver.cfl_desired = 0.45
        solver.cfl_max = 0.5
        x = pyclaw.Dimension(-0.5 * n, 0.5 * n, n, name="x")
        y = pyclaw.Dimension(-0.5 * n, 0.5 * n, n, name="y")
        domain = pyclaw.Domain([x, y])
        state = pyclaw.State(domain, 3)
        state.problem_data["grav"] = 9.81 * math.cos(math.radians(30.0))
        X, Y = state.grid.p_centers
        state.q[0] = 1.0 + 0.5 * np.exp(-(X ** 2 + Y ** 2) / (0.05 * n) ** 2)
        state.q[1] = 0.0
        state.q[2] = 0.0
        claw = pyclaw.Controller()
        claw.solution = pyclaw.Solution(state, domain)
        claw.solver = solver
        claw.tfinal = (4.0 if quick else 8.0) * n / 300
        claw.num_output_times = 1
        claw.output_format = None
        claw.keep_copy = False
        claw.verbosity = 0
        t0, c0 = time.perf_counter(), time.process_time()
        claw.run()
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        steps = solver.status["numsteps"]
        results[order] = {"n": n, "steps": steps, "wall_s": wall, "cpu_s": cpu, "rate_wall": n * n * steps / wall,
                          "rate_cpu": n * n * steps / cpu}
        print(f"  PyClaw classic order {order}: n={n} steps={steps} {n * n * steps / wall / 1e6:.2f} M/s (wall) "
              f"{n * n * steps / cpu / 1e6:.2f} M/s (cpu)", flush=True)
    steps = max(5, int((4e6 if quick else 2e7) / (n * n)))
    proj = {}
    for order in (1, 2):
        wall, cpu, run = timed_steps(lambda: plane_scene(n, order, threads=1), steps, 1 if quick else 2)
        proj[order] = {"n": n, "steps": steps, "wall_s": wall, "cpu_s": cpu, "rate_wall": n * n * steps / wall,
                       "rate_cpu": n * n * steps / cpu}
        print(f"  project order {order}: {proj[order]['rate_wall'] / 1e6:.2f} M/s (wall)", flush=True)
    import clawpack

    return {"pyclaw": results, "project": proj, "version": getattr(clawpack, "__version__", "?")}


def markdown_pyclaw(res: dict | None, info: str, quick: bool) -> str:
    head = ["## PyClaw baseline (2D shallow water)" + (" (QUICK run)" if quick else ""), "", info, ""]
    if res is None:
        return "\n".join(head + ["Skipped: clawpack is not installed (`pip install .[pyclaw]`, needs gfortran)."])
    n = res["pyclaw"][2]["n"]
    lines = head + [
        f"PyClaw {res['version']} `ClawSolver2D` (classic Clawpack wave propagation, Fortran kernels), "
        "`riemann.shallow_roe_with_efix_2D`, unsplit with transverse waves (`transverse_waves = 2`), MC limiter at "
        f"order 2, CFL 0.45, extrapolation boundaries, on {n}x{n} cells with the project benchmark's wet initial "
        "layer (1 m plus a 0.5 m hump; g cos 30 deg, flat bed, no friction: PyClaw has no Coulomb source), no "
        f"output. The project runs its wet benchmark scene (30 deg plane, Coulomb, terrain metric) at the same "
        "size, one thread. Rates = cells x steps / time.", "",
        "| code | order | steps | wall time | M cell-updates/s (wall) | M cell-updates/s (cpu) |",
        "|---|---:|---:|---:|---:|---:|"]
    for who, key in (("PyClaw classic", "pyclaw"), ("savage_hutter 2D", "project")):
        for order in (1, 2):
            r = res[key][order]
            lines.append(f"| {who} | {order} | {r['steps']} | {fmt_time(r['wall_s'])} | {r['rate_wall'] / 1e6:.2f} | "
                         f"{r['rate_cpu'] / 1e6:.2f} |")
    p2, c2 = res["project"][2], res["pyclaw"][2]
    lines += ["", f"Second order, project / PyClaw: {p2['rate_wall'] / c2['rate_wall']:.1f}x (wall), "
              f"{p2['rate_cpu'] / c2['rate_cpu']:.1f}x (cpu); target >= 10x. First order: "
              f"{res['project'][1]['rate_wall'] / res['pyclaw'][1]['rate_wall']:.1f}x (wall)."]
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------------
def dem(n: int, d: float) -> np.ndarray:
    """A smooth rough slope: a 20 deg plane falling to +x with a few long-wave undulations (deterministic)."""
    x = np.arange(n) * d
    X, Y = np.meshgrid(x, x)
    z = -math.tan(math.radians(20.0)) * X
    for k, (a, lx, ly, ph) in enumerate(((6.0, 400.0, 700.0, 0.3), (3.0, 230.0, 310.0, 1.1), (1.5, 90.0, 120.0, 2.0))):
        z += a * np.sin(2 * np.pi * X / lx + ph) * np.cos(2 * np.pi * Y / ly + 0.5 * k)
    return z


def first_touch_cost(mb: int = 256) -> dict:
    """Seconds per MB to write fresh memory (first touch: page faults) and to write it again."""
    a = np.empty(mb * 131072)
    t0 = time.perf_counter()
    a[:] = 0.0
    first = time.perf_counter() - t0
    t0 = time.perf_counter()
    a[:] = 1.0
    again = time.perf_counter() - t0
    return {"mb": mb, "first_s_per_mb": first / mb, "again_s_per_mb": again / mb}


def bench_crop(quick: bool) -> dict:
    touch = first_touch_cost()
    print(f"  first touch of fresh memory: {1e3 * touch['first_s_per_mb']:.2f} ms/MB; again "
          f"{1e3 * touch['again_s_per_mb']:.3f} ms/MB", flush=True)
    big_n = 1000 if quick else 2000
    crop_n, rel_n, d, t_end = 250, 50, 5.0, 10.0
    z_big = dem(big_n, d)
    off = (big_n - crop_n) // 2
    h_big = np.zeros((big_n, big_n))
    # the release: 50 x 50 cells, 40 cells in from the crop's upslope (west) edge, centred across
    r0, c0 = off + (crop_n - rel_n) // 2, off + 40
    jj, ii = np.mgrid[0:rel_n, 0:rel_n]
    cap = 1.0 - ((jj - (rel_n - 1) / 2) ** 2 + (ii - (rel_n - 1) / 2) ** 2) / (rel_n / 2) ** 2
    h_big[r0:r0 + rel_n, c0:c0 + rel_n] = 3.0 * np.clip(cap, 0.0, None) + 0.5
    sl = (slice(off, off + crop_n), slice(off, off + crop_n))
    kw = dict(boundary=OUTFLOW, order=2, friction_law={"law": "coulomb", "delta_deg": 18.0})
    # warm-up (loads the numba caches of the construction and the step, so neither timed run pays for it)
    warm = Raster2D.from_arrays(z_big[sl][:60, :60], d, thickness=h_big[sl][:60, :60] * 0 + 0.1, **kw)
    warm.advance(0.2)
    del warm
    out = {}
    for name, z, h in (("crop", z_big[sl], h_big[sl]), ("full", z_big, h_big)):
        rss0 = rss_bytes()
        t0 = time.perf_counter()
        run = Raster2D.from_arrays(z, d, thickness=h, **kw)
        build = time.perf_counter() - t0
        rss1 = rss_bytes()
        geo_built = int(run.geo_count[0])
        t0 = time.perf_counter()
        status = run.advance(t_end)
        wall = time.perf_counter() - t0
        rss2 = rss_bytes()
        if status != 0:
            raise RuntimeError(f"crop benchmark {name}: status {status}")
        out[name] = {"n": z.shape[0], "build_s": build, "advance_s": wall, "steps": run.steps,
                     "h": run.thickness if name == "crop" else run.thickness[sl],
                     "mb": memory_per_cell(run)["bytes_per_cell"] * run.z.size / 1e6, "mb_work": run.work.nbytes / 1e6,
                     "rss_build_mb": (rss1 - rss0) / 1e6, "rss_advance_mb": (rss2 - rss1) / 1e6,
                     "geo_build": geo_built / run.m.size, "geo_end": int(run.geo_count[0]) / run.m.size}
        print(f"  {name}: {z.shape[0]}x{z.shape[1]} build {fmt_time(build)} advance {fmt_time(wall)} "
              f"total {fmt_time(build + wall)} ({run.steps} steps); memory touched: build "
              f"{out[name]['rss_build_mb']:.0f} MB, advance {out[name]['rss_advance_mb']:.0f} MB; geometry computed "
              f"on {100 * out[name]['geo_end']:.1f} % of the cells", flush=True)
        del run
    diff = float(np.max(np.abs(out["full"]["h"] - out["crop"]["h"])))
    edge = out["crop"]["h"]
    reached_edge = bool(np.any(edge[[0, -1], :] > 0) or np.any(edge[:, [0, -1]] > 0))
    for v in out.values():
        del v["h"]
    c, f = out["crop"], out["full"]
    ratios = {"build": f["build_s"] / c["build_s"], "advance": f["advance_s"] / c["advance_s"],
              "total": (f["build_s"] + f["advance_s"]) / (c["build_s"] + c["advance_s"])}
    print(f"  ratio large / crop: build {ratios['build']:.2f}, advance {ratios['advance']:.2f}, "
          f"total {ratios['total']:.2f} (target <= 2)", flush=True)
    return {"big_n": big_n, "crop_n": crop_n, "rel_n": rel_n, "d": d, "t_end": t_end, "runs": out,
            "max_diff": diff, "reached_edge": reached_edge, "touch": touch, "ratios": ratios}


def markdown_crop(res: dict, info: str, quick: bool) -> str:
    c, f = res["runs"]["crop"], res["runs"]["full"]
    r = res["ratios"]
    lines = ["## 2D cost against the DEM size: a small release on a large DEM" + (" (QUICK run, smaller DEM)" if quick else ""),
             "", info, "",
             f"A {res['rel_n']}x{res['rel_n']}-cell release (a 0.5 m slab plus a 3 m cap) on a {res['big_n']}x{res['big_n']} "
             f"DEM of {res['d']:g} m cells (a 20 deg slope with undulations), order 2, Coulomb 18 deg, outflow edges, "
             f"run to t = {res['t_end']:g} s; the same release on the central {res['crop_n']}x{res['crop_n']} crop. "
             "Default numba threads, numba caches loaded by a warm-up run before timing. Only the wet bounding box "
             "plus 3 cells is computed, and the bed geometry only on a rectangle around it that grows with the flow "
             "(core/geometry2d.py): the state, geometry, work and peak planes are lazily mapped zero pages, written "
             "only there.", "",
             "| DEM | arrays (MB, mapped) | build | advance | total | steps | memory touched: build / advance (MB) "
             "| geometry computed (% of cells) |", "|---|---:|---:|---:|---:|---:|---:|---:|"]
    for label, v in ((f"{c['n']}x{c['n']} crop", c), (f"{f['n']}x{f['n']}", f)):
        lines.append(f"| {label} | {v['mb']:.0f} | {fmt_time(v['build_s'])} | {fmt_time(v['advance_s'])} | "
                     f"{fmt_time(v['build_s'] + v['advance_s'])} | {v['steps']} | {v['rss_build_mb']:.0f} / "
                     f"{v['rss_advance_mb']:.0f} | {100 * v['geo_end']:.1f} |")
    lines += ["", f"Ratio large / crop: build {r['build']:.2f}, advance {r['advance']:.2f}, total (build + advance) "
              f"**{r['total']:.2f}** (target <= 2). Largest |h_full - h_crop| on the crop: {res['max_diff']:.1e} m"
              + (" (the flow reached the crop's edge)." if res["reached_edge"] else " (the flow stayed inside the crop)."),
              "", f"Context: on this machine (a virtual machine) the first write to newly allocated memory costs "
              f"{1e3 * res['touch']['first_s_per_mb']:.2f} ms per MB (page faults), a second write "
              f"{1e3 * res['touch']['again_s_per_mb']:.3f} ms per MB (the cost varies between runs of the VM: 1 to 9 ms "
              f"per MB has been seen). The {f['n']}x{f['n']} build still writes a copy of the bed (8 B per cell: the "
              "geometry is computed from it later, so it must not change under the run; a read-only float64 bed "
              "without closed cells is used without a copy) and the open mask (1 B per cell); the eager "
              f"construction wrote about {f['mb'] - f['mb_work']:.0f} MB of state, geometry and peak planes plus the "
              "numpy temporaries of the bed metric. Memory touched is the growth of the resident set; numpy advises "
              "transparent huge pages for large arrays, so each plane is mapped in 2 MB pieces (128 rows of a 2004-wide "
              "plane): the box and the geometry rectangle of a few hundred rows map a few 2 MB pages in each of the "
              "36 planes. core/raster2d.fill_ghosts fills only the edge ghosts within reach of the box (since e3d27dd; "
              "before, it wrote the edge ghosts of every row and column each step, which mapped the state and stage "
              "planes over their whole extent). Reading `cos_theta` (or calling `ensure_geometry()`) computes the "
              "geometry of the whole grid on demand."]
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------------
# work-precision
THETA, DELTA, H0, T_DB = 30.0, 20.0, 1.0, 5.0
WP_SCHEMES = [("order 1", 1, "minmod"), ("order 2 minmod", 2, "minmod"), ("order 2 van_leer", 2, "van_leer")]


def dam_break_2d(dxi: float, order: int, limiter: str):
    """The Mangeney dam break on a 2D plane at azimuth 0: a strip of 4 rows, periodic across the slope (the bed is
    uniform across); along the fall line dxi (m along the bed), map cells c dxi."""
    c = math.cos(math.radians(THETA))
    cells = int(round(140.0 / dxi))
    xi = -60.0 + (np.arange(cells) + 0.5) * dxi
    X, Y = np.meshgrid(c * xi, np.arange(4) * c * dxi)
    z = tilted_plane(THETA, 0.0, X, Y)
    h = np.where(xi[None, :] < 0.0, H0, 0.0) * np.ones_like(X)
    run = Raster2D.from_arrays(z, c * dxi, thickness=h, order=order, limiter=limiter, threads=1,
                               boundary={"west": "outflow", "east": "outflow", "south": "periodic", "north": "periodic"},
                               friction_law={"law": "coulomb", "delta_deg": DELTA})
    return run, xi


def dam_break_error(run, xi, dxi) -> float:
    exact, _ = analytic.mangeney_dam_break(xi, T_DB, H0, THETA, DELTA)
    x_a, x_b = analytic.mangeney_fronts(T_DB, H0, THETA, DELTA)
    return float(np.sum(np.abs(run.thickness[1] - exact)) * dxi / ((x_b - x_a) * H0))


CAP_THETA, CAP_H0, CAP_G0, CAP_T = 35.0, 4.0, 80.0, 5.0


def cap_2d(d: float, order: int, limiter: str):
    """The Hutter et al. (1993) paraboloid on a 35 deg plane, frictionless (delta = 0.001 deg), as in
    tests/test_raster2d_similarity.py."""
    c = math.cos(math.radians(CAP_THETA))
    xs = np.arange(-110 * c, 140 * c + d, d)
    ys = np.arange(-105, 105 + d, d)
    ys -= ys.mean()
    X, Y = np.meshgrid(xs, ys)
    h0 = analytic.hutter_similarity(X / c, Y, 0.0, CAP_H0, CAP_G0, CAP_G0, CAP_THETA, 0.001)
    run = Raster2D.from_arrays(tilted_plane(CAP_THETA, 0.0, X, Y), d, thickness=h0, order=order, limiter=limiter,
                               threads=1, friction_law={"law": "coulomb", "delta_deg": 0.001})
    return run, (X / c, Y)


def cap_error(run, coords) -> float:
    exact = analytic.hutter_similarity(coords[0], coords[1], CAP_T, CAP_H0, CAP_G0, CAP_G0, CAP_THETA, 0.001)
    return float(math.sqrt(np.sum((run.thickness - exact) ** 2) / np.sum(exact ** 2)))


def bench_work_precision(quick: bool) -> dict:
    problems = {
        "dam_break": (dam_break_2d, dam_break_error, T_DB, [1.0, 0.5, 0.25] if quick else [2.0, 1.0, 0.5, 0.25, 0.125, 0.0625]),
        "parabolic_cap": (cap_2d, cap_error, CAP_T, [5.0, 2.5] if quick else [5.0, 2.5, 1.25, 0.625]),
    }
    out = {}
    for name, (make, error, t_end, ds) in problems.items():
        rows = []
        for d in ds:
            for label, order, limiter in WP_SCHEMES:
                best = math.inf
                repeats = 1 if (quick or d <= ds[-2]) else 2
                for _ in range(repeats):
                    run, coords = make(d, order, limiter)
                    t0 = time.perf_counter()
                    status = run.advance(t_end)
                    best = min(best, time.perf_counter() - t0)
                    if status != 0:
                        raise RuntimeError(f"{name} {label} d={d}: status {status}")
                err = error(run, coords, d) if name == "dam_break" else error(run, coords)
                rows.append({"problem": name, "scheme": label, "d": d, "cells": run.z.size, "steps": run.steps,
                             "error": err, "wall_s": best})
                print(f"  {name:14s} {label:17s} d={d:<7g} cells={run.z.size:<7d} steps={run.steps:<5d} "
                      f"error={100 * err:8.4f} % wall={fmt_time(best)}", flush=True)
        out[name] = rows
    return out


def plot_work_precision(res: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(12, 5))
    titles = {"dam_break": "2D inclined-plane dam break (Mangeney), t = 5 s, L1",
              "parabolic_cap": "2D parabolic cap (Hutter 1993, frictionless), t = 5 s, L2"}
    for ax, (name, rows) in zip(axes, res.items()):
        for (label, *_), marker in zip(WP_SCHEMES, "os^"):
            mine = sorted((r for r in rows if r["scheme"] == label), key=lambda r: -r["d"])
            ax.loglog([r["wall_s"] for r in mine], [100 * r["error"] for r in mine], marker=marker, label=label)
        ax.axhline(1.0, color="0.6", lw=0.8, ls=":")
        ax.set_xlabel("wall time of the time stepping (s), 1 thread")
        ax.set_ylabel("relative error of h (%)")
        ax.set_title(titles[name], fontsize=10)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def markdown_work_precision(res: dict, info: str, png: str, quick: bool) -> str:
    lines = ["## 2D work-precision: inclined-plane dam break and parabolic cap" + (" (QUICK run)" if quick else ""),
             "", info, "",
             "Dam break: the Mangeney problem of the 1D section (theta = 30 deg, delta = 20 deg, h0 = 1 m for xi < 0, "
             "t = 5 s) on a 2D plane at azimuth 0, a strip of 4 rows periodic across the slope; d = cell length along "
             "the bed (map cells d cos(theta)); error = the 1D section's relative L1 error of one row against the exact "
             "solution. Parabolic cap: the Hutter et al. (1993) paraboloid (H0 = 4 m, semi-axes 80 m) on a 35 deg plane, "
             "frictionless (delta = 0.001 deg, where the similarity solution is exact; tests/test_raster2d_similarity.py), "
             "t = 5 s, d = map cell size, relative L2 error of h over the grid. Wall time of `advance(t_end)`, one "
             "thread, best of 2 on the coarsest grid (one run on the others).", "",
             "| problem | scheme | d (m) | cells | steps | error (%) | wall time |", "|---|---|---:|---:|---:|---:|---:|"]
    for name, rows in res.items():
        for r in rows:
            lines.append(f"| {name} | {r['scheme']} | {r['d']:g} | {r['cells']} | {r['steps']} | "
                         f"{100 * r['error']:.4f} | {fmt_time(r['wall_s'])} |")
    lines += ["", "| problem | scheme | time to 1 % | time to 5 % |", "|---|---|---:|---:|"]
    verdicts = []
    for name, rows in res.items():
        t1 = {}
        for label, *_ in WP_SCHEMES:
            mine = [r for r in rows if r["scheme"] == label]
            a, a_text = time_to_reach(0.01, mine, "d")
            _, b_text = time_to_reach(0.05, mine, "d")
            t1[label] = a
            lines.append(f"| {name} | {label} | {a_text} | {b_text} |")
        best2 = min(v for k, v in t1.items() if k != "order 1")
        if math.isfinite(best2):
            if math.isfinite(t1["order 1"]):
                verdicts.append(f"{name}: second order reaches 1 % in {fmt_time(best2)}, first order in "
                                f"{fmt_time(t1['order 1'])} ({t1['order 1'] / best2:.1f}x longer).")
            else:
                verdicts.append(f"{name}: second order reaches 1 % in {fmt_time(best2)}; first order does not "
                                "reach it on these grids.")
        else:
            verdicts.append(f"{name}: no scheme reaches 1 % on these grids.")
    lines += [""] + [f"- {v}" for v in verdicts] + ["", f"![2D work-precision]({png})"]
    return "\n".join(lines)
