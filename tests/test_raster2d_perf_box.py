"""Issue 8 (performance) correctness checks: the cost-saving paths of the 2D kernels change no result.

- computing only the wet bounding box plus a halo gives bit-for-bit the results of computing the whole grid;
- the parallel kernels give bit-for-bit the same results on 1 and 2 numba threads (no reduction whose
  order depends on the thread count);
- the branch-free row functions of the common cells give the bits of the general per-cell code;
- the `threads` knob is checked.
No timing here (the speed is measured by experiments/benchmarks/run.py)."""
from __future__ import annotations

import math

import numba
import numpy as np
import pytest

from savage_hutter.core import raster2d as kernels
from savage_hutter.grids.raster2d import Raster2D
from raster2d_helpers import OUTFLOW, WALLS, centred_grid, tilted_plane

FIELDS = ("m", "px", "py", "peaks", "budget", "energy")


def dem_scene(order, law, **kw):
    """A rough inclined DEM with a closed block, a release in one corner, walls or outflow edges."""
    rng = np.random.default_rng(7)
    X, Y = centred_grid(64, 2.0)
    z = tilted_plane(28.0, 210.0, X, Y) + 0.3 * rng.standard_normal(X.shape) + 4.0 * np.exp(-(X ** 2 + Y ** 2) / 150.0)
    closed = (np.abs(X - 16.0) < 4.0) & (np.abs(Y + 4.0) < 8.0)
    h = np.where(np.hypot(X - 34.0, Y - 34.0) < 12.0, 2.0, 0.0)
    return Raster2D.from_arrays(z, 2.0, thickness=h, closed=closed, order=order, friction_law=law,
                                arrival_threshold=0.05, **kw)


LAWS = [{"law": "coulomb", "delta_deg": 18.0}, {"law": "voellmy", "mu": 0.2, "xi": 500.0}]


def assert_same(a: Raster2D, b: Raster2D):
    assert a.steps == b.steps
    assert a.time == b.time
    for name in FIELDS:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)


@pytest.mark.parametrize("order", [1, 2])
@pytest.mark.parametrize("law", LAWS, ids=lambda t: t["law"])
@pytest.mark.parametrize("boundary", ["walls", "outflow"])
def test_bounding_box_equals_full_grid(order, law, boundary):
    edges = WALLS if boundary == "walls" else OUTFLOW
    boxed = dem_scene(order, law, boundary=edges)
    full = dem_scene(order, law, boundary=edges, full_box=True)
    partial = []
    for t in (1.0, 4.0, 8.0):
        assert boxed.advance(t) == 0
        assert full.advance(t) == 0
        assert_same(boxed, full)
        ny, nx = boxed.m.shape
        partial.append(boxed.box[1] - boxed.box[0] < ny - 4 or boxed.box[3] - boxed.box[2] < nx - 4)
    assert partial[0], "the box covers the whole grid from the start: the test does not exercise it"
    if boundary == "walls":
        assert np.all(boxed.budget == 0.0)


def test_heap_at_rest_is_identical_with_full_grid():
    """A conical heap (27 deg flanks, delta = 30 deg) in a larger walled grid stays bit-for-bit at rest on the
    bounding box too."""
    X, Y = centred_grid(61, 0.25)
    h = np.maximum(0.0, 2.0 - math.tan(math.radians(27.0)) * np.hypot(X, Y))
    runs = [Raster2D.from_arrays(np.zeros_like(X), 0.25, thickness=h, boundary=WALLS, order=2, full_box=fb,
                                 friction_law={"law": "coulomb", "delta_deg": 30.0}) for fb in (False, True)]
    for run in runs:
        h0 = run.thickness.copy()
        assert run.advance(1e9, 300) == 1  # the step limit: at rest, the run goes on
        assert np.array_equal(run.thickness, h0)
    assert_same(*runs)


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs 2 numba threads")
@pytest.mark.parametrize("order", [1, 2])
def test_one_and_two_threads_bit_for_bit(order):
    law = {"law": "coulomb", "delta_deg": 18.0}
    one = dem_scene(order, law, boundary=OUTFLOW, threads=1)
    two = dem_scene(order, law, boundary=OUTFLOW, threads=2)
    for t in (2.0, 6.0):
        assert one.advance(t) == 0
        assert two.advance(t) == 0
        assert_same(one, two)
    assert one.max_stable_dt() == two.max_stable_dt()


@pytest.mark.parametrize("order", [1, 2])
def test_pipeline_chunks_bit_for_bit(order):
    """hold_and_update runs the still flags, held test, slope break and update row by row in chunks, with the rows
    at the chunk boundaries done first: any chunk size gives the results of one chunk over the whole box (the
    order of the passes keeps every input as separate sweeps give it). Walls, so that material comes to rest
    and the step faces and resting-material paths run too, and two threads where there are two."""
    law = {"law": "coulomb", "delta_deg": 18.0}
    threads = min(2, numba.config.NUMBA_NUM_THREADS)
    small = dem_scene(order, law, boundary=WALLS, threads=threads, _pipe_rows=4)
    whole = dem_scene(order, law, boundary=WALLS, threads=1, _pipe_rows=10 ** 6)
    rest = []
    for t in (1.0, 4.0, 10.0):
        assert small.advance(t) == 0
        assert whole.advance(t) == 0
        assert_same(small, whole)
        wet = small.thickness > 1e-3
        rest.append(np.sum(wet & (small.velocity_x == 0.0) & (small.velocity_y == 0.0)))
        assert small.box[1] - small.box[0] >= 3 * 4, "the box has fewer than three chunks of 4 rows"
    assert rest[-1] > 0, "no material at rest: the test does not exercise the resting-material paths"
    for bad in (3, 0, 4.0, True):
        with pytest.raises(ValueError, match="_pipe_rows"):
            dem_scene(order, law, boundary=WALLS, _pipe_rows=bad)


@pytest.mark.parametrize("order", [1, 2])
@pytest.mark.parametrize("slope_break", ["keep_speed", "map_velocity"])
def test_common_paths_give_the_bits_of_the_general_code(order, slope_break):
    """The branch-free row functions of the still flags and the update (`_still_row`, `_update_row`; the latter
    adds the slope-break momentum in the rows that have a slope break, the former treats the stage's step faces
    as walls when the state holds resting material) give bit for bit, the sign of zero included, what the
    general per-cell code gives (`_common_paths=False`). The bed is rough on its northern half (a slope break at
    nearly every cell there) and a plane on its southern half; the release spans both, and walls bring material
    to rest (the test fails with the step faces left out of `_still_row`, or the slope-break add out of
    `_update_row`)."""
    rng = np.random.default_rng(11)
    X, Y = centred_grid(64, 2.0)
    z = tilted_plane(24.0, 250.0, X, Y) + np.where(Y > 0.0, 0.3 * rng.standard_normal(X.shape), 0.0)
    h = np.where(np.hypot(X, Y - 20.0) < 14.0, 2.0, 0.0)
    law = {"law": "coulomb", "delta_deg": 20.0}
    runs = [Raster2D.from_arrays(z, 2.0, thickness=h, order=order, friction_law=law, boundary=WALLS,
                                 slope_break=slope_break, arrival_threshold=0.05, _common_paths=common)
            for common in (True, False)]
    for t in (1.0, 3.0, 8.0):
        for run in runs:
            assert run.advance(t) == 0
        assert_same(*runs)
        for name in ("px", "py"):
            np.testing.assert_array_equal(np.signbit(getattr(runs[0], name)), np.signbit(getattr(runs[1], name)),
                                          err_msg=name)
        wet = runs[0].thickness > 1e-3
        assert np.any(wet & (runs[0].speed == 0.0)), "no material at rest: the resting-material paths do not run"
    moving = (runs[0].thickness > 1e-3) & (runs[0].speed > 0.0)
    assert np.any(moving & (Y > 2.0)) and np.any(moving & (Y < -2.0)), "the flow does not cross both halves"
    with pytest.raises(ValueError, match="_common_paths"):
        Raster2D.from_arrays(z, 2.0, thickness=h, _common_paths=1)


def test_threads_knob_is_checked_and_restores_the_default():
    law = {"law": "coulomb", "delta_deg": 18.0}
    for bad in (0, -1, 1.5, True, numba.config.NUMBA_NUM_THREADS + 1):
        with pytest.raises(ValueError):
            dem_scene(1, law, boundary=WALLS, threads=bad)
    before = numba.get_num_threads()
    run = dem_scene(1, law, boundary=WALLS, threads=1)
    run.advance(0.5)
    assert numba.get_num_threads() == before


def test_no_prange_with_a_conditional_bound():
    """numba runs a prange whose bounds contain a conditional expression (`prange(a, b if c else a)`) as a
    serial loop, silently (its parallel diagnostics list no loop id for it): that made the resting-material
    passes of `hold_faces` serial until session 10, and the first step of a release as slow on two threads as
    on one. Put such a loop under an `if` instead. A source check, since the diagnostics need a cold compile."""
    import ast
    from pathlib import Path

    import savage_hutter.core

    offenders = []
    for path in sorted(Path(savage_hutter.core.__file__).parent.glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if (isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "prange"
                    and any(isinstance(sub, ast.IfExp) for arg in node.args for sub in ast.walk(arg))):
                offenders.append(f"{path.name}:{node.lineno}")
    assert not offenders, offenders


def test_step_flags_row_follows_the_per_cell_rule():
    """`_step_flags_row` (the branch-free first part of the step faces) against the per-cell rule it replaced, on
    random rows with many zeros: W_STEP = W_STEP_ALT on the wet cells at rest, 0 on the others (a zero kept as
    it is), and the first and last wet cell with a neighbour at rest (all four sides) whose W_STEP_ALT is set."""
    from savage_hutter.core import raster2d as k

    rng = np.random.default_rng(5)
    ny, nx, j, dry = 5, 14, 2, 1e-6
    for trial in range(300):
        pick = lambda *values: rng.choice(np.array(values, dtype=float), size=(ny, nx))  # noqa: E731
        m = pick(0.0, 0.0, 0.5 * dry, 2.0, 3.0)
        px, py = pick(0.0, 0.0, 0.0, 0.7, -0.2), pick(0.0, 0.0, 0.0, -0.4, 0.1)
        geo = np.zeros((k.GEO_ROWS, ny, nx))
        geo[k.GEO_OPEN] = pick(1.0, 1.0, 1.0, 0.0)
        geo[k.GEO_C] = pick(1.0, 0.9)
        work = np.zeros((k.W_STEP_ALT + 1, ny, nx))
        work[k.W_STEP] = pick(0.0, 1.0, -0.0)
        work[k.W_STEP_ALT] = pick(0.0, 0.0, 1.0)
        a, b = 1 + trial % 3, nx - 1 - trial % 2
        step, fresh = work[k.W_STEP].copy(), work[k.W_STEP_ALT]
        pressing = []
        for i in range(a, b):
            wet = geo[k.GEO_OPEN, j, i] != 0.0 and geo[k.GEO_C, j, i] * m[j, i] > dry
            if wet and px[j, i] == 0.0 and py[j, i] == 0.0:
                step[j, i] = fresh[j, i]
            elif step[j, i] != 0.0:
                step[j, i] = 0.0
            if wet and any(px[jn, i_n] == 0.0 and py[jn, i_n] == 0.0 and fresh[jn, i_n] != 0.0
                           for jn, i_n in ((j, i - 1), (j, i + 1), (j - 1, i), (j + 1, i))):
                pressing.append(i - a)
        first, last = k._step_flags_row(m, px, py, geo, work, j, a, b, dry)
        assert (first, last) == ((pressing[0], pressing[-1]) if pressing else (b - a, -1)), trial
        np.testing.assert_array_equal(work[k.W_STEP], step)
        np.testing.assert_array_equal(np.signbit(work[k.W_STEP]), np.signbit(step))


@pytest.mark.parametrize("bent_row", [False, True])
def test_update_row_paths_give_the_bits_of_the_general_code(bent_row):
    """`_update_cells_row` with its branch-free path (`_update_row`, which also marks the films, whose speed bound
    the general loop then tests on its values first) against its general per-cell code alone, on random rows:
    thick moving cells, films (some beyond their bound), dry and empty cells, cells whose outflow empties them to
    round-off (m_stage slightly below 0, which the general path clamps to 0), resting, held and closed cells,
    locked and step faces, both stages of Heun's scheme. Bit for bit, the sign of zero included, and the same
    counts of bad and resting cells. Fails with the films' bound test left out."""
    from savage_hutter.core import raster2d as k
    from savage_hutter.friction.dispatch import COULOMB

    rng = np.random.default_rng(7)
    ny, nx, j, dry = 5, 26, 2, 1e-6
    par = np.zeros(k.PAR_ROWS)
    par[[k.P_DX, k.P_DY, k.P_DRY, k.P_LEVEL, k.P_G, k.P_K, k.P_CHI, k.P_CURV, k.P_TURN]] = (
        2.0, 2.0, dry, 1.0, 9.81, 1.0, 1.0, 1.0, 1.0)
    params = np.array([np.tan(np.radians(20.0))])
    box = np.array([1, ny - 1, 1, nx - 1])
    spans = np.zeros((k.SPAN_ROWS, ny), dtype=np.int64)
    kinds = {"margin": 0, "clamped": 0}
    for trial in range(400):
        pick = lambda *values: rng.choice(np.array(values, dtype=float), size=(ny, nx))  # noqa: E731
        dt = rng.uniform(0.005, 0.05)
        rx = dt / par[k.P_DX]
        m_b = pick(0.0, 0.0, 0.3 * dry, 3.0 * dry, 2e-4, 5e-3, 0.4, 2.0)
        px_b = m_b * pick(0.0, 0.0, 1.5, -0.8, 40.0) + pick(0.0, 0.0, 0.0, 1e-9)
        py_b = m_b * pick(0.0, 0.0, -1.2, 0.6, -30.0)
        stage_two = trial % 2 == 1
        w_a, w_b = (0.5, 0.5) if stage_two else (0.0, 1.0)
        m_a, px_a, py_a = (pick(0.0, 0.3 * dry, 2e-4, 0.4), 0.1 * px_b, py_b) if stage_two else (m_b, px_b, py_b)
        geo = np.zeros((k.GEO_ROWS, ny, nx))
        geo[k.GEO_OPEN] = pick(1.0, 1.0, 1.0, 1.0, 1.0, 0.0)
        geo[k.GEO_C] = pick(1.0, 0.93)
        geo[k.GEO_SX], geo[k.GEO_SY] = rng.normal(0.0, 0.3, (2, ny, nx))
        geo[[k.GEO_HXX, k.GEO_HXY, k.GEO_HYY]] = rng.normal(0.0, 0.05, (3, ny, nx))
        work = np.zeros((k.WORK_ROWS, ny, nx))
        for plane in (k.W_FXM, k.W_FYM):
            work[plane] = pick(0.0, 0.0, 1.0) * rng.normal(0.0, 0.05, (ny, nx))
        for plane in (k.W_FXN, k.W_FXT, k.W_FYN, k.W_FYT):
            work[plane] = rng.normal(0.0, 0.05, (ny, nx))
        # outflows that empty a cell to round-off: m_stage a few ulps either side of 0
        empty = rng.random(nx) < 0.15
        work[k.W_FXM, j, empty] = m_b[j, empty] / rx * (1.0 + rng.choice([-1e-15, 0.0, 1e-15, 3e-15], empty.sum()))
        work[k.W_FXM, j - 1][empty] = 0.0
        work[k.W_LX] = pick(0.0, 0.0, 0.0, 0.0, 1.0, k.STEP_LEFT, k.STEP_RIGHT)
        work[k.W_LY] = pick(0.0, 0.0, 0.0, 0.0, 1.0, k.STEP_LEFT, k.STEP_RIGHT)
        # the flags as `_cell_still` sets them: MOVING only on open wet cells with momentum
        can_move = (geo[k.GEO_OPEN] != 0.0) & (geo[k.GEO_C] * m_b > dry) & ((px_b != 0.0) | (py_b != 0.0))
        work[k.W_STILL] = np.where(can_move, pick(k.MOVING, k.MOVING, k.MOVING, k.HELD), pick(k.STILL, k.HELD))
        with np.errstate(divide="ignore", invalid="ignore"):
            work[k.W_UX] = np.where(m_b > 0.0, px_b / np.maximum(m_b, dry), 0.0)
            work[k.W_UY] = np.where(m_b > 0.0, py_b / np.maximum(m_b, dry), 0.0)
        if bent_row:
            work[k.W_PLANAR] = pick(1.0, 2.0)
            work[[k.W_TX, k.W_TY]] = np.where(work[k.W_PLANAR] == 2.0, rng.normal(0.0, 0.01, (2, ny, nx)), 0.0)
        else:
            work[k.W_PLANAR] = 1.0
        a, b = 1 + trial % 3, nx - 1 - trial % 2
        spans[2 * k.SPAN_CELLS], spans[2 * k.SPAN_CELLS + 1] = a, b
        spans[2 * k.SPAN_READ], spans[2 * k.SPAN_READ + 1] = a - 1, b + 1
        outputs = []
        for common_paths in (True, False):
            out = np.full((3, ny, nx), np.nan)
            counts = k._update_cells_row(m_a, px_a, py_a, m_b, px_b, py_b, w_a, w_b, dt, geo, work, box, par,
                                         COULOMB, params, out[0], out[1], out[2], spans, j, bent_row, common_paths)
            outputs.append((out, counts))
        (fast, fast_counts), (general, general_counts) = outputs
        assert fast_counts == general_counts, trial
        np.testing.assert_array_equal(fast, general, err_msg=str(trial))
        np.testing.assert_array_equal(np.signbit(fast), np.signbit(general), err_msg=str(trial))
        h_new = general[0, j, a:b] * geo[k.GEO_C, j, a:b]
        kinds["margin"] += int(np.sum((h_new < 1e4 * dry) & (geo[k.GEO_OPEN, j, a:b] != 0.0)))
        kinds["clamped"] += int(np.sum(empty[a:b] & (general[0, j, a:b] == w_a * m_a[j, a:b])))
    assert kinds["margin"] > 1000 and kinds["clamped"] > 50, kinds


@numba.njit
def _held_row_of_kernels(m, px, py, geo, work, j, a, b, y_face, any_rest, dx, dy, kk, g, law, params, dry, chi):
    """`_held_row` with y_face the literal that `hold_and_update` passes, so that the test runs (and CI compiles)
    the kernels' own overloads, not a plain-bool one of its own."""
    if y_face:
        kernels._held_row(m, px, py, geo, work, j, a, b, True, any_rest, dx, dy, kk, g, law, params, dry, chi)
    else:
        kernels._held_row(m, px, py, geo, work, j, a, b, False, any_rest, dx, dy, kk, g, law, params, dry, chi)


@numba.njit
def _face_criterion_of_kernels(m, geo, j, i, y_face, dx, dy, kk, g, law, params, dry):
    """`_face_criterion` with y_face a literal, as the kernels call it (see `_held_row_of_kernels`)."""
    if y_face:
        return kernels._face_criterion(m, geo, j, i, True, dx, dy, kk, g, law, params, dry)
    return kernels._face_criterion(m, geo, j, i, False, dx, dy, kk, g, law, params, dry)


@pytest.mark.parametrize("y_face", [False, True])
@pytest.mark.parametrize("any_rest", [False, True])
def test_held_row_gives_the_locks_and_fluxes_of_the_per_face_rule(y_face, any_rest):
    """`_held_row` (its branch-free pass for the open faces, then a loop that skips the static criterion where
    `_hold_face` does not read it) against the rule face by face, on random rows: the step marks of the stage,
    open faces between moving cells, dry faces, and every other face through its criterion (from the planes of
    `_rest_criteria_row` beside resting cells in a state with resting material, else computed) and `_hold_face`.
    Lock flags and fluxes bit for bit. Fails when the criterion is skipped at faces where one cell moves and the
    mass flux runs against both cells' velocities (there `_hold_face` gives the donor's upwind flux)."""
    from savage_hutter.core import raster2d as k
    from savage_hutter.friction.dispatch import COULOMB

    rng = np.random.default_rng(11)
    ny, nx, j, dry = 5, 26, 2, 1e-6
    dx = dy = 2.0
    kk, g, chi = 1.0, 9.81, 1.0
    params = np.array([np.tan(np.radians(20.0))])
    jn, di = (j + 1, 0) if y_face else (j, 1)
    lock_plane, fm_plane, fn_plane, ft_plane = ((k.W_LY, k.W_FYM, k.W_FYN, k.W_FYT) if y_face
                                                else (k.W_LX, k.W_FXM, k.W_FXN, k.W_FXT))
    crit_plane, drive_plane = (k.W_CRIT_Y, k.W_DRIVE_Y) if y_face else (k.W_CRIT_X, k.W_DRIVE_X)
    skipped = changed = 0
    for trial in range(300):
        pick = lambda *values: rng.choice(np.array(values, dtype=float), size=(ny, nx))  # noqa: E731
        m = pick(0.0, 0.3 * dry, 3.0 * dry, 2e-3, 0.4, 1.0, 2.0)
        px = m * pick(0.0, 0.0, 1.5, -0.8, 4.0)
        py = m * pick(0.0, 0.0, -1.2, 0.6, -3.0)
        geo = np.zeros((k.GEO_ROWS, ny, nx))
        geo[k.GEO_OPEN] = pick(1.0, 1.0, 1.0, 1.0, 1.0, 0.0)
        geo[k.GEO_C] = pick(1.0, 0.93)
        geo[k.GEO_SX], geo[k.GEO_SY] = rng.normal(0.0, 0.4, (2, ny, nx))
        work = np.zeros((k.WORK_ROWS, ny, nx))
        for plane in (fm_plane, fn_plane, ft_plane):
            work[plane] = rng.normal(0.0, 0.05, (ny, nx))
        work[lock_plane] = pick(0.0, 0.0, 0.0, 1.0, k.STEP_NEW_LEFT, k.STEP_NEW_RIGHT, k.STEP_LEFT, k.STEP_RIGHT)
        work[crit_plane] = pick(0.0, 1.0)
        work[drive_plane] = rng.normal(0.0, 1.0, (ny, nx))
        # the flags as `_cell_still` sets them: MOVING only on open wet cells with momentum
        can_move = (geo[k.GEO_OPEN] != 0.0) & (geo[k.GEO_C] * m > dry) & ((px != 0.0) | (py != 0.0))
        work[k.W_STILL] = np.where(can_move, pick(k.MOVING, k.MOVING, k.HELD), pick(k.STILL, k.HELD))
        with np.errstate(divide="ignore", invalid="ignore"):
            work[k.W_UX] = np.where(m > 0.0, px / np.maximum(m, dry), 0.0)
            work[k.W_UY] = np.where(m > 0.0, py / np.maximum(m, dry), 0.0)
        u_n, u_t = (work[k.W_UY], work[k.W_UX]) if y_face else (work[k.W_UX], work[k.W_UY])
        p_n = py if y_face else px
        a, b = 1 + trial % 3, nx - 2 - trial % 2
        expected = work.copy()
        lock, f_m, f_n, f_t = (expected[p] for p in (lock_plane, fm_plane, fn_plane, ft_plane))
        still, open_ = work[k.W_STILL], geo[k.GEO_OPEN]
        for i in range(a, b):
            i_n = i + di
            if any_rest and k.STEP_NEW_LEFT <= lock[j, i] < k.STEP_LEFT:
                lock[j, i] += k.STEP_LEFT - k.STEP_NEW_LEFT
                continue
            s1, s2, f = still[j, i], still[jn, i_n], f_m[j, i]
            against = k._against(f, u_n[j, i], u_n[jn, i_n])
            if s1 == k.MOVING and s2 == k.MOVING and not against:
                lock[j, i] = 0.0
                continue
            if k._dry_face(m, geo, j, i, jn, i_n, dry):
                lock[j, i] = 1.0
                continue
            if any_rest and k._beside_rest(m, px, py, geo, j, i, jn, i_n, dry):
                crit, dn = work[crit_plane, j, i], work[drive_plane, j, i]
            else:
                crit, dn = _face_criterion_of_kernels(m, geo, j, i, y_face, dx, dy, kk, g, COULOMB, params, dry)
            result = k._hold_face(crit, dn, s1, s2, open_[j, i], open_[jn, i_n], p_n[j, i], p_n[jn, i_n], u_n[j, i],
                                  u_n[jn, i_n], u_t[j, i], u_t[jn, i_n], f, f_n[j, i], f_t[j, i], chi)
            lock[j, i], f_m[j, i], f_n[j, i], f_t[j, i] = result
            one_moving = (s1 == k.MOVING) != (s2 == k.MOVING)
            skipped += int(one_moving and (not against or open_[j, i] == 0.0 or open_[jn, i_n] == 0.0))
            changed += int(one_moving and result[1] != f)
        _held_row_of_kernels(m, px, py, geo, work, j, a, b, y_face, any_rest, dx, dy, kk, g, COULOMB, params, dry, chi)
        for plane in (lock_plane, fm_plane, fn_plane, ft_plane):
            np.testing.assert_array_equal(work[plane], expected[plane], err_msg=f"trial {trial}, plane {plane}")
    # faces whose criterion the loop skips, and faces with one moving cell whose flux the rule replaces
    assert skipped > 500 and changed > 20, (skipped, changed)
