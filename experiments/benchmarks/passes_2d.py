"""Where a 2D step's time goes: the cost of each pass of core/raster2d.advance, per cell, on the benchmark plane.

    python3 experiments/benchmarks/passes_2d.py [N [ORDER [THREADS]]]      (default 600 1 1)
    python3 experiments/benchmarks/passes_2d.py avakot [T [THREADS]]        (default 65 1: real terrain)

A development tool for issue 8 (not part of run.py; it calls the kernels' private row functions). On the state of
bench2d.plane_scene(N, ORDER) after 3 steps, or of the avaKot scenario at t = T, it times, median of 11 (rates per
computed cell, the cells of the wet box's row spans):

1. the passes of one stage as `advance` calls them: fill_ghosts, compute_fluxes, hold_and_update (its passes S, H,
   T and U row by row), _boundary_outflow, _accept, wet_box;
2. the passes S (still flags), H (held test) and U (update) of hold_and_update as separate sweeps over the rows,
   each twice: over every row of the box (the planes come from memory or the outer caches), and over one row
   repeated (the same count of row calls, every plane row in L1): the difference is what the pass waits for
   memory, the second number what its instructions cost (one thread, without resting material only).

Session 14 (AMD EPYC, Zen 5, one thread, 600 x 600, order 1): compute_fluxes 8.6, hold_and_update 12.5, _accept
3.7 ns a cell (40 M cell-updates/s for the stage); S 4.7 / 1.9, H 1.4, U 7.0 / 3.3 ns a cell (all rows / one
row): about half of the step is spent waiting for the some 75 plane rows (600 bytes) a cell-update moves.
avaKot at t = 65 s (one thread, 34578 computed cells, resting material): compute_fluxes 21, hold_and_update 90,
_accept 4 ns a cell: on real terrain hold_and_update's general per-cell code and its passes for resting material
dominate.
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

import numba
import numpy as np
from numba import njit

sys.path.insert(0, str(Path(__file__).resolve().parent))

import bench2d  # noqa: E402
from savage_hutter.core import raster2d as k  # noqa: E402


@njit(error_model="numpy")
def _sweep_still(m, px, py, dt, geo, work, box, par, law, params, spans, fixed):
    dx, dy, dry, g = par[k.P_DX], par[k.P_DY], par[k.P_DRY], par[k.P_G]
    curv, curv_force = k._curvature_flags(par)
    for row in range(box[0] - 1, box[1] + 1):
        j = fixed if fixed > 0 else row
        k._still_flags_row(m, px, py, px, py, 0.0, 1.0, geo, work, box, spans, j, law, params, False, dt, dx, dy, g,
                           curv, curv_force, dry, True)


@njit(error_model="numpy")
def _sweep_held(m, px, py, geo, work, box, par, law, params, spans, fixed):
    dx, dy, dry, g, kk, chi = par[k.P_DX], par[k.P_DY], par[k.P_DRY], par[k.P_G], par[k.P_K], par[k.P_CHI]
    for row in range(box[0] - 1, box[1]):
        j = fixed if fixed > 0 else row
        k._held_faces_row(m, px, py, geo, work, box, spans, j, j >= box[0], True, False, dx, dy, kk, g, law, params,
                          dry, chi)


@njit(error_model="numpy")
def _sweep_update(m, px, py, dt, geo, work, box, par, law, params, m_out, px_out, py_out, spans, bad, rest, fixed):
    for row in range(box[0], box[1]):
        j = fixed if fixed > 0 else row
        bad[j], rest[j] = k._update_cells_row(m, px, py, m, px, py, 0.0, 1.0, dt, geo, work, box, par, law, params,
                                              m_out, px_out, py_out, spans, j, False, True)


def _median_time(f, repeats=11) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def plane_run(n: int, order: int, threads: int):
    """bench2d's plane scene after 3 steps."""
    run = bench2d.plane_scene(n, order, threads=threads)
    run.advance(1e9, 3)
    return run, f"plane {n} x {n}, order {order}"


def avakot_run(t: float, threads: int):
    """The shipped avaKot scenario (real terrain, order 2) advanced to t seconds."""
    from savage_hutter.config import load_config
    from savage_hutter.runner import build_scene

    root = Path(__file__).resolve().parents[2]
    run = build_scene(load_config(root / "experiments" / "scenarios" / "avakot" / "config.toml"))
    numba.set_num_threads(threads)
    run.advance(t)
    return run, f"avaKot at t = {run.time:.1f} s"


def main(run, label: str, threads: int) -> None:
    numba.set_num_threads(threads)
    run.ipar[k.I_THREADS] = threads
    order = int(run.ipar[k.I_ORDER])
    m, px, py, geo, work, box, par = run.m, run.px, run.py, run.geo, run.work, run.box, run.par
    law, params = int(run.law.law_id), run.law.params
    ny, nx = m.shape
    lim = run.ipar.copy()
    lim[k.I_LIMITER] = run.ipar[k.I_LIMITER] if order == 2 else k.LIMITER_NONE
    m1, px1, py1 = work[k.W_M1], work[k.W_PX1], work[k.W_PY1]
    bad, rest = np.zeros(ny, dtype=np.int64), np.zeros(ny, dtype=np.int64)
    spans = np.zeros((k.SPAN_ROWS, ny), dtype=np.int64)
    first, last = np.full(ny, -1.0), np.full(ny, -1.0)
    k.row_extent(m, box, first, last)
    k.set_spans(spans, first, last, box[0], box[1], box, run.ipar, ny, nx)
    any_rest = k._any_rest(m, px, py, geo, box, par[k.P_DRY])
    smx, smy = k.compute_fluxes(m, px, py, geo, work, box, par, lim, law, params, run.speed_rows, spans)
    dt = par[k.P_CFL] / (smx / par[k.P_DX] + smy / par[k.P_DY])
    flow = np.zeros(4)
    state = (m.copy(), px.copy(), py.copy(), run.peaks.copy(), run.row_stats.copy())
    cells = sum(max(k._cell_span(spans, box, j)[1] - k._cell_span(spans, box, j)[0], 0) for j in range(box[0], box[1]))
    print(f"{label}, {threads} thread(s), {cells} computed cells, resting material: {bool(any_rest)}; one stage "
          "(order 2: the first stage's passes), per computed cell:")
    passes = {
        "fill_ghosts": lambda: k.fill_ghosts(m, px, py, geo, run.ipar, par, run.series, run.modes, run.time, box),
        "compute_fluxes": lambda: k.compute_fluxes(m, px, py, geo, work, box, par, lim, law, params, run.speed_rows,
                                                   spans),
        "hold_and_update": lambda: k.hold_and_update(m, px, py, m, px, py, 0.0, 1.0, dt, geo, work, box, par, law,
                                                     params, lim[k.I_LIMITER], any_rest, m1, px1, py1, bad, rest,
                                                     spans, run.ipar),
        "_boundary_outflow": lambda: k._boundary_outflow(work, box, ny, nx, 1.0, flow, spans),
        "_accept": lambda: k._accept(*state[:3], m1, px1, py1, geo, state[3], box, par, run.time, state[4], spans,
                                     threads),
        "wet_box": lambda: k.wet_box(box.copy(), state[4], run.ipar, ny, nx, run.energy.copy(), spans.copy()),
    }
    total = 0.0
    for name, f in passes.items():
        t = _median_time(f)
        total += t
        print(f"  {name:18s} {t * 1e3:8.3f} ms {t / cells * 1e9:6.2f} ns/cell")
    print(f"  {'sum':18s} {total * 1e3:8.3f} ms {total / cells * 1e9:6.2f} ns/cell ({cells / total / 1e6:.1f} M/s)")
    if threads == 1 and not any_rest:
        saved = work.copy()
        print("passes of hold_and_update as sweeps: every row / one row repeated (in L1), ns/cell:")
        for name, f in (("S still flags", lambda fixed: _sweep_still(m, px, py, dt, geo, work, box, par, law, params,
                                                                      spans, fixed)),
                        ("H held test", lambda fixed: _sweep_held(m, px, py, geo, work, box, par, law, params, spans,
                                                                  fixed)),
                        ("U update", lambda fixed: _sweep_update(m, px, py, dt, geo, work, box, par, law, params, m1,
                                                                 px1, py1, spans, bad, rest, fixed))):
            every = _median_time(lambda: f(0)) / cells * 1e9
            one = _median_time(lambda: f((box[0] + box[1]) // 2)) / cells * 1e9
            print(f"  {name:18s} {every:6.2f} / {one:6.2f}")
        work[:] = saved


if __name__ == "__main__":
    if sys.argv[1:2] == ["avakot"]:
        t_run, n_threads = (float(sys.argv[2]) if len(sys.argv) > 2 else 65.0), (int(sys.argv[3]) if len(sys.argv) > 3
                                                                                  else 1)
        main(*avakot_run(t_run, n_threads), n_threads)
    else:
        n_cells, order_, n_threads = [int(a) for a in sys.argv[1:]] + [600, 1, 1][len(sys.argv) - 1:]
        main(*plane_run(n_cells, order_, n_threads), n_threads)
