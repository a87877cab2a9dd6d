"""The fast paths of the 1D step (issue 8) give the bits of the general code: the window around the wet cells
(core/chute1d._window: dry cells cost nothing) those of every cell, and the branch-free loops for Coulomb
friction (`_coulomb_locks`, `_coulomb_cells`) those of the per-cell code of every law."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from numba import njit

from conftest import make_chute
from savage_hutter.core import chute1d as kernels
from savage_hutter.core.boundary1d import NG
from savage_hutter.core.friction_projection import project_momentum
from savage_hutter.core.riemann import hll_flux, hll_flux_of_speeds, hll_wave_speeds, largest_speed
from savage_hutter.friction.dispatch import COULOMB


def _run_both(make, max_steps, t_stop=1e9, switch=kernels.set_every_cell):
    """The same chute stepped on the fast paths and with `switch` on: (fast, switched, statuses)."""
    windowed, every = make(), make()
    switch(every.work, True)
    statuses = (windowed.advance(t_stop, max_steps), every.advance(t_stop, max_steps))
    return windowed, every, statuses


def _assert_same_bits(a, b):
    for name in ("h", "q", "h_max", "speed_max", "budget"):
        x, y = getattr(a, name), getattr(b, name)
        assert np.array_equal(x, y), name
        assert np.array_equal(np.signbit(x), np.signbit(y)), name
    assert a.time == b.time and a.steps == b.steps


boxes = st.lists(st.tuples(st.integers(0, 159), st.integers(1, 12), st.floats(1e-6, 3.0), st.floats(-8.0, 8.0)),
                 min_size=1, max_size=3)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(boxes=boxes, order=st.sampled_from([1, 2]), theta=st.floats(-40.0, 40.0), delta=st.floats(5.0, 40.0),
       left=st.sampled_from(["wall", "outflow"]), right=st.sampled_from(["wall", "outflow"]),
       bed=st.sampled_from([0.0, 0.3]), chunks=st.sampled_from([1, 7]),
       switch=st.sampled_from([kernels.set_every_cell, kernels.set_general_paths]),
       limiter=st.sampled_from(["minmod", "van_leer", "mc"]), curved=st.booleans(), negative_zeros=st.booleans(),
       trim=st.booleans())
def test_fast_paths_give_the_bits_of_the_general_code(boxes, order, theta, delta, left, right, bed, chunks, switch,
                                                       limiter, curved, negative_zeros, trim):
    """Releases anywhere on a 160-cell chute (at its edges too), moving or at rest, walls and outflow edges, a bed
    bump, a curved bed, both orders and every limiter, dry cells holding -0.0, in one call or in chunks of 7 steps,
    with the rear of the flow removed between chunks (a caller changing the state, as the erosion model does, so
    that the window shrinks): state, peaks, budgets, time and step count bit for bit equal to the run that
    computes every cell (set_every_cell) or that takes the general per-cell code (set_general_paths)."""
    cells = 160

    def make():
        profile = ({"profile": "slope_to_flat", "transition_start": 5.0, "radius": 8.0, "final_slope_deg": 0.0}
                   if curved else {})
        chute = make_chute(domain={"x_min": 0.0, "x_max": cells * 0.1, "cells": cells, "slope_deg": theta,
                                   **({"bed_offset": {"shape": "bump", "center": 8.0, "width": 1.0,
                                                      "amplitude": bed}} if bed else {}), **profile},
                           initial={"shape": "box", "x_start": 0.0, "x_end": 0.1, "thickness": 1.0},
                           friction={"law": "coulomb", "delta_deg": delta},
                           numerics={"order": order, "limiter": limiter}, boundary={"left": left, "right": right})
        chute.h[:] = -0.0 if negative_zeros else 0.0
        chute.q[:] = -0.0 if negative_zeros else 0.0
        for start, width, h, u in boxes:
            cells_ = slice(NG + start, NG + min(start + width, cells))
            chute.h[cells_] = h
            chute.q[cells_] = h * u
        chute.h_max[:] = chute.h
        chute.speed_max[:] = 0.0
        return chute

    windowed, every = make(), make()
    switch(every.work, True)
    for _ in range(120 // chunks):
        status = windowed.advance(1e9, chunks)
        assert every.advance(1e9, chunks) == status
        _assert_same_bits(windowed, every)
        if status != kernels.STATUS_STEP_LIMIT:
            break
        wet = np.nonzero(windowed.h[NG:-NG] != 0.0)[0]
        if trim and wet.size > 3:
            rear = slice(NG, NG + wet[wet.size // 3])
            for chute in (windowed, every):
                chute.h[rear] = 0.0
                chute.q[rear] = 0.0


@pytest.mark.parametrize("side", ["left", "right"])
@pytest.mark.parametrize("order", [1, 2])
def test_window_reaches_an_inflow_edge_before_its_inflow_starts(tmp_path, side, order):
    """An inflow series that is zero for the first 2 s, into a chute dry but for a small box in its middle: the
    window holds the inflow edge from the start (the ghosts of the second stage are those of t + dt), and the run
    gives the bits of every cell's."""
    series = tmp_path / "ramp.csv"
    series.write_text("t,q\n0,0\n2,0\n2.5,0.5\n6,0.5\n6.5,0\n10,0\n")
    boundary = {"left": "outflow", "right": "outflow", side: {"inflow": {"file": str(series)}}}

    def make():
        return make_chute(domain={"x_min": 0.0, "x_max": 40.0, "cells": 400, "slope_deg": 25.0},
                          initial={"shape": "box", "x_start": 19.0, "x_end": 21.0, "thickness": 0.5},
                          friction={"law": "coulomb", "delta_deg": 20.0}, numerics={"order": order},
                          boundary=boundary)

    windowed, every, statuses = _run_both(make, 10**6, t_stop=8.0)
    assert statuses == (kernels.STATUS_OK, kernels.STATUS_OK)
    assert windowed.budget[0 if side == "left" else 1] != 0.0  # mass crossed the inflow edge
    _assert_same_bits(windowed, every)


def test_window_is_the_wet_cells_and_a_halo():
    """The cells a step computes: the wet ones and WINDOW_HALO on each side, the whole interior near an edge, at an
    inflow edge, with periodic edges and the like (full), and 2 NG cells at the left when nothing is wet."""
    n = 1000 + 2 * NG
    halo = kernels.WINDOW_HALO
    assert kernels._window(500, 510, n, False, False, False) == (500 - halo, 511 + halo)
    assert kernels._window(3 * NG + halo - 1, 510, n, False, False, False) == (NG, 511 + halo)
    assert kernels._window(500, 510, n, False, True, False) == (NG, 511 + halo)
    assert kernels._window(500, 510, n, False, False, True) == (500 - halo, n - NG)
    assert kernels._window(500, 510, n, True, False, False) == (NG, n - NG)
    assert kernels._window(-1, -1, n, False, False, False) == (NG, 3 * NG)
    assert kernels._window(-1, -1, n, False, False, True) == (n - 3 * NG, n - NG)
    assert kernels._window(-1, -1, n, False, True, True) == (NG, n - NG)
    assert kernels._wet_extent(np.zeros(n), np.zeros(n), NG, n - NG) == (-1, -1)
    h = np.zeros(n)
    q = np.zeros(n)
    h[40] = 1e-300
    q[70] = -0.5  # a momentum without mass counts as wet
    assert kernels._wet_extent(h, q, NG, n - NG) == (40, 70)


# ---- the branch-free Coulomb code against the per-cell code, on constructed inputs (ties included) ---------------
@njit(error_model="numpy")
def _projections(q_tilde, tau, mu, g_n, h_source, at_rest, fast, iterate, general):
    params = np.array([mu])
    for k in range(q_tilde.size):
        fast[k], iterate[k] = kernels._coulomb_projection(q_tilde[k], tau[k], mu, g_n[k], h_source[k], at_rest[k])
        general[k] = project_momentum(COULOMB, params, q_tilde[k], tau[k], h_source[k], h_source[k], g_n[k],
                                      at_rest[k])


def test_coulomb_projection_gives_the_bits_of_project_momentum():
    """Random impulses and momenta, with ties (|q~| = tau mu g_n h exactly), zero momentum, zero and negative
    thickness, zero and negative normal gravity, NaN and inf, at rest and moving: where the branch-free projection
    does not hand the cell to the root finder (iterate), its q is project_momentum's bit for bit."""
    rng = np.random.default_rng(7)
    n = 20000
    mu = 0.4
    tau = rng.uniform(1e-4, 1e-1, n)
    g_n = rng.choice([9.81, 3.0, 0.0, -1.0], n, p=[0.7, 0.2, 0.05, 0.05])
    h_source = rng.choice([1.0, 1e-3, 0.0, -1e-9], n, p=[0.7, 0.2, 0.05, 0.05]) * rng.uniform(0.5, 2.0, n)
    scale = tau * (mu * g_n * h_source)
    q_tilde = np.where(rng.random(n) < 0.5, scale * rng.uniform(0.0, 3.0, n), rng.normal(0.0, 2.0, n))
    tie = rng.random(n) < 0.1
    q_tilde[tie] = scale[tie]  # |q~| = tau tau_b exactly: the ties of `<=` and `>=`
    q_tilde *= rng.choice([1.0, -1.0], n)
    q_tilde[rng.random(n) < 0.05] = 0.0
    q_tilde[:3] = [np.nan, np.inf, -np.inf]
    at_rest = rng.random(n) < 0.3
    fast, iterate, general = np.empty(n), np.empty(n, dtype=np.bool_), np.empty(n)
    _projections(q_tilde, tau, mu, g_n, h_source, at_rest, fast, iterate, general)
    sure = ~iterate
    assert sure.mean() > 0.9
    assert np.array_equal(fast[sure], general[sure], equal_nan=True)
    assert np.array_equal(np.signbit(fast[sure]), np.signbit(general[sure]))
    assert np.count_nonzero(general[sure] == 0.0) > 1000 and np.count_nonzero(general[sure] != 0.0) > 1000


@njit(error_model="numpy")
def _per_cell_locks(h, q, bed, g_sin, g_cos_face, dx, dt, params, dry, fresh_stage, drive, locked, still, hold, lo,
                    hi):
    for i in range(lo - 1, hi):
        kernels._lock_face(h, bed, g_sin, g_cos_face, dx, COULOMB, params, dry, h, drive, locked, i, False, False)
    for i in range(lo, hi):
        kernels._cell_still(h, q, g_cos_face, dt, COULOMB, params, dry, h, drive, still, hold, fresh_stage, i, False,
                            False)


@pytest.mark.parametrize("fresh_stage", [True, False])
def test_coulomb_locks_give_the_bits_of_the_per_cell_code(fresh_stage):
    """`_coulomb_locks` against `_lock_face` and `_cell_still` (walls aside, which `lock_interfaces` leaves to the
    per-cell code) on random rows: dry, film and thick cells, at rest and moving, a rough bed and slope, and faces
    where the driving equals the static limit exactly."""
    rng = np.random.default_rng(11)
    n = 4000
    mu = 0.5
    params = np.array([mu])
    dry = 1e-6
    h = rng.choice([0.0, 1e-7, 1.0], n, p=[0.2, 0.1, 0.7]) * rng.uniform(0.5, 2.0, n)
    q = np.where(rng.random(n) < 0.4, 0.0, rng.normal(0.0, 0.5, n)) * (h > 0)
    bed = rng.normal(0.0, 0.01, n)
    g_cos_face = rng.uniform(-0.5, 9.81, n)
    g_sin = rng.normal(0.0, 3.0, n)
    # ties: a flat surface and g sin equal on both sides of face i, set to the face's limit (as `_lock_face` forms it)
    for i in range(10, n - 10, 7):
        h[i + 1] = h[i]
        bed[i + 1] = bed[i]
        h_face = 0.5 * (h[i] + h[i + 1])
        if h_face > 0.0:
            g_sin[i] = g_sin[i + 1] = (mu * max(g_cos_face[i], 0.0) * h_face / h_face) * rng.choice([1.0, -1.0])
    lo, hi = 3, n - 3
    rows = [np.full(n, -7.0) for _ in range(8)]
    kernels._coulomb_locks(h, q, bed, g_sin, g_cos_face, 0.1, 0.01, mu, dry, fresh_stage, *rows[:4], lo, hi)
    _per_cell_locks(h, q, bed, g_sin, g_cos_face, 0.1, 0.01, params, dry, fresh_stage, *rows[4:], lo, hi)
    for name, fast, general in zip(("drive", "locked", "still", "hold"), rows[:4], rows[4:]):
        assert np.array_equal(fast, general), name
    assert 0 < np.count_nonzero(rows[1][lo - 1:hi]) < hi - lo + 1


@njit(error_model="numpy")
def _fluxes_both_ways(h_l, u_l, h_r, u_r, k, chi, out):
    for j in range(h_l.size):
        s_l, s_r = hll_wave_speeds(h_l[j], u_l[j], h_r[j], u_r[j], k[j], chi[j])
        out[0, j], out[1, j], out[2, j] = hll_flux_of_speeds(h_l[j], u_l[j], h_r[j], u_r[j], k[j], chi[j], s_l, s_r)
        out[3, j], out[4, j], out[5, j] = hll_flux(h_l[j], u_l[j], h_r[j], u_r[j], k[j], chi[j])


@njit(error_model="numpy")
def _largest_two_ways(values, a, b):
    sequential = 0.0
    for j in range(a, b):
        sequential = max(sequential, values[j])
    return largest_speed(values, a, b), sequential


def test_branch_free_hll_and_largest_speed_give_the_bits_of_the_reference():
    """riemann.hll_flux_of_speeds (the vectorised form both solvers use) against the branching riemann.hll_flux on
    random states: wet, dry (0 and -0.0) and one-sided, supersonic both ways, shape factors 1 and 1.2; and
    largest_speed against a sequential max, NaN ignored, over ranges of every length modulo 4."""
    rng = np.random.default_rng(5)
    n = 20000
    h_l, h_r = (rng.choice([0.0, -0.0, 1e-9, 1.0], n, p=[0.2, 0.05, 0.05, 0.7]) * rng.uniform(0.1, 3.0, n)
                for _ in range(2))
    u_l, u_r = (rng.normal(0.0, 6.0, n) for _ in range(2))
    k = rng.uniform(0.5, 10.0, n)
    chi = rng.choice([1.0, 1.2], n)
    out = np.empty((6, n))
    _fluxes_both_ways(h_l, u_l, h_r, u_r, k, chi, out)
    assert np.array_equal(out[:3], out[3:])
    assert np.array_equal(np.signbit(out[:3]), np.signbit(out[3:]))
    speeds = np.abs(rng.normal(0.0, 3.0, 103))
    speeds[[5, 40]] = np.nan
    for a in range(4):
        for b in range(a, a + 9):
            fast, sequential = _largest_two_ways(speeds, a, b + 90)
            assert fast == sequential


@njit(error_model="numpy")
def _held_fluxes_per_face(flux_h, flux_ql, flux_qr, press_l, press_r, adv_l, adv_r, locked, still, criterion, hold,
                          drive, q_b, fresh_stage, lo, hi):
    # the rule as the per-face code of stage_update wrote it before `_held_fluxes` (385761f)
    for i in range(lo - 1, hi):
        if locked[i] != 0.0:
            continue
        if still[i] != 0.0 and still[i + 1] != 0.0 and fresh_stage:
            if drive[i] * flux_h[i] < 0.0:
                flux_h[i] = 0.0
                flux_ql[i] = press_l[i]
                flux_qr[i] = press_r[i]
            continue
        if still[i + 1] != 0.0 and still[i] == 0.0 and (criterion[i] != 0.0 or hold[i + 1] != 0.0):
            flux_h[i] = max(q_b[i], 0.0)
            flux_ql[i] = press_l[i] + (adv_l[i] if flux_h[i] > 0.0 else 0.0)
        elif still[i] != 0.0 and still[i + 1] == 0.0 and (criterion[i] != 0.0 or hold[i] != 0.0):
            flux_h[i] = min(q_b[i + 1], 0.0)
            flux_qr[i] = press_r[i] + (adv_r[i] if flux_h[i] < 0.0 else 0.0)


@pytest.mark.parametrize("fresh_stage", [True, False])
def test_held_fluxes_give_the_bits_of_the_per_face_rule(fresh_stage):
    """`_held_fluxes` against the per-face rule on random rows: locked and open faces, still and moving cells, the
    criterion and the held flags, momenta of both signs and zero, and fluxes of zero and against the driving."""
    rng = np.random.default_rng(3)
    n = 5000
    flux = [rng.choice([0.0, -0.0, 1.0], n, p=[0.2, 0.05, 0.75]) * rng.normal(0.0, 1.0, n) for _ in range(3)]
    rows = [rng.normal(0.0, 1.0, n) for _ in range(4)]
    flags = [rng.choice([0.0, 1.0], n, p=p) for p in ([0.6, 0.4], [0.5, 0.5], [0.5, 0.5], [0.6, 0.4])]
    drive = rng.choice([0.0, 1.0], n, p=[0.1, 0.9]) * rng.normal(0.0, 1.0, n)
    q_b = rng.choice([0.0, -0.0, 1.0], n, p=[0.2, 0.1, 0.7]) * rng.normal(0.0, 1.0, n)
    fast = [f.copy() for f in flux]
    kernels._held_fluxes(*fast, *rows, *flags, drive, q_b, fresh_stage, 3, n - 3)
    _held_fluxes_per_face(*flux, *rows, *flags, drive, q_b, fresh_stage, 3, n - 3)
    for a, b in zip(fast, flux):
        assert np.array_equal(a, b) and np.array_equal(np.signbit(a), np.signbit(b))
