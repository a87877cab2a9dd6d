"""Aranson–Tsimring order-parameter model (issue 6): physics.md §9 checks on reduced sizes.

Must-show items: (1) front speed at fixed h, (2) h_min and h_c, (3) fixed-flux inlet, (4) 2D avalanches
(reduced; the full runs and images are in experiments/order_parameter/), (6) mass, positivity, stiffness.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from savage_hutter.core import order_parameter as kern
from savage_hutter.models.order_parameter import (
    OrderParameter1D,
    OrderParameter2D,
    branch_amplitudes,
    front_speed,
    h_c,
    h_min,
    INLET_CAP,
    lam,
)


# --------------------------------------------------------------------------- closed forms (physics.md §9)
def test_closed_forms_match_reference_values():
    assert front_speed(1.05, 5.0) == pytest.approx(0.54042, abs=5e-6)
    assert h_min(1.05) == pytest.approx(3.04135, abs=5e-6)
    assert h_c(1.05) == pytest.approx(7.02481, abs=5e-6)
    assert front_speed(1.05, 10.0) == pytest.approx(0.7145, abs=1e-4)
    assert front_speed(1.02, 20.0) == pytest.approx(0.7093, abs=1e-4)
    # A± are the roots of the cubic
    for d, h in [(1.05, 5.0), (1.02, 20.0)]:
        L, a = lam(d, h), 8 * (2 - d) / (3 * math.pi)
        for A in branch_amplitudes(d, h):
            assert L * A + a * A * A - 0.75 * A ** 3 == pytest.approx(0.0, abs=1e-12)


def test_cyclic_tridiagonal_solver_against_dense():
    rng = np.random.default_rng(3)
    for n in (1, 2, 3, 7, 20):
        low, up = -rng.random(n), -rng.random(n)
        diag = 3.0 + rng.random(n)
        rhs = rng.random(n)
        for periodic in (False, True):
            M = np.diag(diag)
            for i in range(n):
                if i > 0:
                    M[i, i - 1] += low[i]
                if i < n - 1:
                    M[i, i + 1] += up[i]
            if periodic:
                M[0, n - 1] += low[0]
                M[n - 1, 0] += up[n - 1]
            out = np.empty(n)
            w = [np.empty(n) for _ in range(3)]
            kern._solve_line(low, diag, up, rhs, periodic, w[0], w[1], w[2], out)
            np.testing.assert_allclose(out, np.linalg.solve(M, rhs), rtol=1e-12, atol=1e-12)


# --------------------------------------------------------------------------- (1) front speed at fixed h
def _front_speed_run(delta, h, dx=0.25, dt=0.01, length=200.0, t_end=120.0):
    n = int(length / dx)
    x = (np.arange(n) + 0.5) * dx
    ap, _ = branch_amplitudes(delta, h)
    s = OrderParameter1D(h=h, A=np.where(x < 20.0, ap, 0.0), dx=dx, delta0=delta, alpha=0.0,
                         left="no_flux", right="no_flux", dt_max=dt)
    res = s.run(np.linspace(0.0, t_end, 61)[1:])
    pos = []
    for A in res.A:
        i = np.nonzero(A > 0.5 * ap)[0].max()
        pos.append(x[i] + (A[i] - 0.5 * ap) / (A[i] - A[i + 1]) * dx)
    k = len(pos) // 2
    return np.polyfit(res.t[k:], np.array(pos[k:]), 1)[0]


@pytest.mark.parametrize("delta,h,expected", [(1.05, 5.0, 0.54042), (1.05, 10.0, None), (1.02, 20.0, None)])
def test_front_speed_at_fixed_h(delta, h, expected):
    # (1.05, 10) and (1.02, 20) have Λ > 0 (the solid is unstable; the pushed front still wins)
    c_theory = front_speed(delta, h)
    if expected is not None:
        assert c_theory == pytest.approx(expected, abs=5e-6)
    else:
        assert lam(delta, h) > 0 and c_theory > 2 * math.sqrt(lam(delta, h))
    c = _front_speed_run(delta, h)
    assert c == pytest.approx(c_theory, rel=0.01)
    # measured: -0.23 %, -0.17 %, -0.18 % at dx = 0.25, dt = 0.01 (first order in dt)


# --------------------------------------------------------------------------- (2) phase diagram
def _flows(delta, h):
    """Does a uniform fluidised layer (A = 1.5) stay fluidised? (existence of the flowing branch)"""
    s = OrderParameter1D(h=h, A=1.5, dx=1.0, cells=8, delta0=delta, left="periodic", right="periodic",
                         dt_max=0.5)
    s.advance(3000.0)
    return s.A.mean() > 0.05


def _solid_unstable(delta, h):
    """Does a small random perturbation of the solid grow?"""
    A0 = 1e-6 * (1.0 + 0.5 * np.random.default_rng(1).random(32))
    s = OrderParameter1D(h=h, A=A0, dx=1.0, delta0=delta, left="no_flux", right="no_flux", dt_max=0.5)
    s.advance(200.0)
    return s.A.mean() > A0.mean()


def _bisect(pred, lo, hi, tol=2e-4):
    assert not pred(lo) and pred(hi)
    while hi - lo > tol * hi:
        mid = 0.5 * (lo + hi)
        if pred(mid):
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


@pytest.mark.parametrize("delta", [1.02, 1.05, 1.10])
def test_h_min_and_h_c_located_numerically(delta):
    hm = _bisect(lambda h: _flows(delta, h), 1.0, 30.0)
    hc = _bisect(lambda h: _solid_unstable(delta, h), 1.0, 30.0)
    assert hm == pytest.approx(h_min(delta), rel=0.01)
    assert hc == pytest.approx(h_c(delta), rel=0.01)
    if delta == 1.05:
        assert hm == pytest.approx(3.04135, rel=0.01) and hc == pytest.approx(7.02481, rel=0.01)
    # measured: within 7e-5 relative at all three δ (the bisection tolerance is 2e-4)


# --------------------------------------------------------------------------- (6) mass, positivity, stiffness
def _random_layer(rng, n, h_lo, h_hi):
    h = h_lo + (h_hi - h_lo) * rng.random(n)
    h[rng.random(n) < 0.1] = 0.0  # dry patches
    A = 1.5 * rng.random(n) * (rng.random(n) < 0.5)
    return h, A


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_periodic_mass_to_roundoff_positive_and_stable_for_stiff_parameters(seed):
    rng = np.random.default_rng(seed)
    h, A = _random_layer(rng, 200, 0.05, 6.0)  # thin layers: decay rate pi^2/(4 h^2) up to ~1e3
    s = OrderParameter1D(h=h, A=A, dx=0.5, delta0=1.05, beta=50.0, alpha=2.0, left="periodic",
                         right="periodic", dt_max=0.5, delta_range=(0.5, 1.8))
    m0 = s.mass()
    res = s.run(np.linspace(0.0, 50.0, 11)[1:])
    assert np.all(np.isfinite(res.h)) and np.all(np.isfinite(res.A))
    assert res.h.min() >= 0.0 and res.A.min() >= 0.0
    np.testing.assert_allclose(res.mass, m0, rtol=1e-13)
    assert res.A[1:].max() < 1.3  # A+ <= 1.2 for delta in [0.5, 1.8]; no overshoot


def _smooth_layer(n, dx, mean=5.0, seed=0):
    rng = np.random.default_rng(seed)
    x = (np.arange(n) + 0.5) * dx
    L = n * dx
    h = mean + sum(0.5 * rng.standard_normal() * np.cos(2 * np.pi * k * x / L + 6 * rng.random())
                   for k in range(1, 6))
    return np.clip(h, 0.1, None), np.clip(1.0 + 0.5 * np.sin(6 * np.pi * x / L), 0.0, None)


def test_large_beta_converges_with_the_time_step():
    # beta = 50: the slope coupling is stiff (diffusivity ~ alpha h^3 beta dA+/ddelta ~ 1e3); the step is
    # CFL-limited by the coupled speed, and halving it changes nothing beyond first-order time error.
    h, A = _smooth_layer(200, 0.5)
    out = {}
    for cfl in (0.5, 0.25, 0.1):
        s = OrderParameter1D(h=h, A=A, dx=0.5, delta0=1.05, beta=50.0, alpha=2.0, left="periodic",
                             right="periodic", dt_max=0.5, cfl=cfl, delta_range=(0.5, 1.8))
        s.advance(5.0)
        out[cfl] = s.h.copy()
    e1 = np.abs(out[0.5] - out[0.1]).max()
    e2 = np.abs(out[0.25] - out[0.1]).max()
    assert e1 < 0.1 and e2 < 0.6 * e1  # measured e1 = 0.05, e2 = 0.02 (h ~ 5)


def test_thin_layers_decay_without_overshoot():
    # decay rates pi^2/(4 h^2) up to 1e3 with dt = 0.5 (dt * rate = 500): monotone decay to the solid
    h = np.linspace(0.05, 1.0, 40)
    s = OrderParameter1D(h=h, A=1.5, dx=0.5, delta0=1.05, beta=10.0, alpha=5.0, left="no_flux",
                         right="no_flux", dt_max=0.5, delta_range=(0.5, 1.8))
    m0 = s.mass()
    res = s.run(np.arange(1, 21) * 0.5)
    assert np.all(np.diff(res.A.max(axis=1)) <= 0.0) and res.A[-1].max() < 1e-3
    assert res.h.min() >= 0.0
    np.testing.assert_allclose(res.mass, m0, rtol=1e-14)


@pytest.mark.parametrize("inlet_A", ["flux", "zero_gradient", 0.7])  # the default, the old default, a fixed A
def test_open_chute_mass_budget_and_positivity_with_inlet(inlet_A):
    rng = np.random.default_rng(5)
    h, A = _random_layer(rng, 150, 0.1, 5.0)
    s = OrderParameter1D(h=h, A=A, dx=0.5, delta0=1.08, beta=20.0, alpha=0.5, left={"flux": 2.0},
                         right="outflow", dt_max=0.2, delta_range=(0.5, 1.8), inlet_A=inlet_A)
    m0 = s.mass()
    res = s.run(np.linspace(0.0, 60.0, 13)[1:])
    assert res.h.min() >= 0.0 and res.A.min() >= 0.0
    np.testing.assert_allclose(res.mass - res.mass_in + res.mass_out, m0, rtol=1e-12)
    assert res.mass_in[-1] == pytest.approx(2.0 * 60.0, rel=1e-12)
    assert res.mass_out[-1] > 0.0


def test_2d_mass_and_positivity_stiff():
    rng = np.random.default_rng(7)
    h = 0.05 + 6.0 * rng.random((24, 40))
    A = 1.5 * rng.random((24, 40))
    for y_bc, x_bc in (("periodic", ("periodic", "periodic")), ("no_flux", ("no_flux", "no_flux"))):
        s = OrderParameter2D(h=h, A=A, dx=0.5, delta0=1.05, beta=50.0, alpha=2.0, west=x_bc[0], east=x_bc[1],
                             y=y_bc, dt_max=0.5, delta_range=(0.5, 1.8))
        m0 = s.mass()
        res = s.run([10.0, 20.0])
        assert res.h.min() >= 0.0 and res.A.min() >= 0.0 and np.all(np.isfinite(res.A))
        np.testing.assert_allclose(res.mass, m0, rtol=1e-13)


def test_uniform_flowing_layer_relaxes_to_branch_and_frozen_solid_stays_put():
    d, h = 1.05, 5.0
    s = OrderParameter1D(h=h, A=0.3, dx=1.0, cells=16, delta0=d, beta=1.0, alpha=0.1, left="periodic",
                         right="periodic", dt_max=0.2)
    s.advance(300.0)
    ap, _ = branch_amplitudes(d, h)
    np.testing.assert_allclose(s.A, ap, rtol=1e-10)
    np.testing.assert_allclose(s.h, h, rtol=1e-12)
    # a solid layer (A = 0) below h_c never moves, bit for bit
    h0 = np.linspace(3.0, 6.0, 30)
    s = OrderParameter1D(h=h0, A=0.0, dx=1.0, delta0=d, beta=1.0, alpha=1.0, left="no_flux", right="outflow")
    s.advance(100.0)
    assert np.array_equal(s.h, h0) and np.all(s.A == 0.0)


def test_bad_inputs_raise():
    with pytest.raises(ValueError):
        OrderParameter1D(h=1.0, A=0.0, dx=1.0, cells=4, delta0=1.0, alpha=-1.0)
    with pytest.raises(ValueError):
        OrderParameter1D(h=1.0, A=0.0, dx=1.0, cells=4, delta0=1.0, left="periodic", right="outflow")
    with pytest.raises(ValueError):
        OrderParameter1D(h=-1.0, A=0.0, dx=1.0, cells=4, delta0=1.0)
    with pytest.raises(ValueError):
        OrderParameter2D(h=np.ones((3, 3)), A=0.0, dx=1.0, delta0=1.0, y="outflow")
    for bad in ("neumann", ("flux", -1.0), ("fixed", 1.0), -0.5, float("nan"), True, ("flux",)):
        with pytest.raises(ValueError, match="inlet_A must be"):
            OrderParameter1D(h=1.0, A=0.0, dx=1.0, cells=4, delta0=1.0, left={"flux": 1.0}, inlet_A=bad)


def test_fixed_flux_inlet_default_is_the_literal_condition_with_cap_2_over_sqrt3():
    # The default inlet is A_f = min(J0/(alpha h0^3), cap). The cap 2/sqrt(3) = A+(delta = 2, h -> inf) is the
    # largest amplitude of a flowing layer for delta <= 2 (so it never clips the condition on one; inside the
    # delta clip [0.5, 1.8] the largest is 1.152) and lies below 3 pi/8, where A - 8A^2/(3 pi) changes sign.
    assert INLET_CAP == pytest.approx(2.0 / math.sqrt(3.0)) and INLET_CAP < 3.0 * math.pi / 8.0
    assert branch_amplitudes(2.0, 1e8)[0] == pytest.approx(INLET_CAP, rel=1e-9)
    sup = np.nanmax([branch_amplitudes(d, 1e8)[0] for d in np.linspace(0.0, 2.0, 401)])  # NaN: no flowing state
    assert sup <= INLET_CAP * (1 + 1e-12) and branch_amplitudes(1.8, 1e8)[0] < INLET_CAP
    for cls, kw in ((OrderParameter1D, dict(h=3.0, cells=8)), (OrderParameter2D, dict(h=np.full((3, 8), 3.0)))):
        s = cls(A=0.0, dx=0.5, delta0=1.2, alpha=0.025, **kw)
        assert s.inlet() == ("flux", INLET_CAP)
        assert cls(A=0.0, dx=0.5, delta0=1.2, inlet_A="zero_gradient", **kw).inlet() == "zero_gradient"
        assert cls(A=0.0, dx=0.5, delta0=1.2, inlet_A=None, **kw).inlet() == "zero_gradient"
        assert cls(A=0.0, dx=0.5, delta0=1.2, inlet_A=("flux", 1.5), **kw).inlet() == ("flux", 1.5)
        assert cls(A=0.0, dx=0.5, delta0=1.2, inlet_A=1, **kw).inlet() == 1.0
    # the face value: literal below the cap, the cap on a thin (or empty) first cell
    assert kern.inlet_face_value(kern.INLET_FLUX, INLET_CAP, 0.02, 0.025, 3.0) == pytest.approx(0.02 / (0.025 * 27))
    assert kern.inlet_face_value(kern.INLET_FLUX, INLET_CAP, 1.0, 0.05, 0.5) == INLET_CAP
    assert kern.inlet_face_value(kern.INLET_FLUX, INLET_CAP, 1.0, 0.05, 0.0) == INLET_CAP
    # 1D and 2D defaults agree (rows of a 2D run with uniform y are the 1D run)
    kw = dict(A=0.0, dx=0.5, delta0=1.2, beta=0.25, alpha=0.025, dt_max=0.2, delta_range=(0.5, 1.8), seed=1e-6)
    s1 = OrderParameter1D(h=3.0, cells=40, left={"flux": 0.02}, **kw)
    s2 = OrderParameter2D(h=np.full((2, 40), 3.0), west={"flux": 0.02}, **kw)
    s1.advance(200.0), s2.advance(200.0)
    np.testing.assert_allclose(s2.h, np.broadcast_to(s1.h, (2, 40)), rtol=1e-12)
    assert s1.run([210.0]).meta["inlet_A"] == ("flux", INLET_CAP)


def test_fixed_flux_default_inlet_cap_acts_on_a_thin_base_layer():
    # base layer h0 = 1 (below h_min(1.2) = 2.64): J0/(alpha h0^3) = 10.7, so the cap acts (A_f = 2/sqrt(3)) until
    # the first cell has thickened; mass is booked exactly, A stays below the cap, the flow becomes steady
    # (outflow = J0) at the same rate at dx = 0.5 and 0.25. (A dry chute, h0 = 0, is not grid-converged with
    # either inlet: docs/order_parameter.md, "the inlet default".)
    out = {}
    for dx in (0.5, 0.25):
        s = OrderParameter1D(h=1.0, A=0.0, dx=dx, cells=int(40 / dx), delta0=1.2, beta=0.25, alpha=0.15,
                             left={"flux": 1.6}, right="outflow", dt_max=0.2, delta_range=(0.5, 1.8), seed=1e-6)
        m0 = s.mass()
        res = s.run(np.arange(20.0, 301.0, 20.0))
        assert res.h.min() >= 0.0 and res.A.min() >= 0.0 and res.A.max() <= INLET_CAP
        np.testing.assert_allclose(res.mass - res.mass_in + res.mass_out, m0, rtol=1e-12)
        assert (res.mass_out[-1] - res.mass_out[-2]) / 20.0 == pytest.approx(1.6, rel=1e-4)
        out[dx] = res.mass_out[-1]
    assert out[0.25] == pytest.approx(out[0.5], rel=0.01)


# --------------------------------------------------------------------------- (4) 2D avalanches (reduced)
def _avalanche_2d(delta0, t_end=80.0):
    nx, ny, dx = 160, 60, 1.0
    x = (np.arange(nx) + 0.5) * dx
    y = (np.arange(ny) + 0.5) * dx
    X, Y = np.meshgrid(x, y)
    A0 = np.where((X - 70.0) ** 2 + (Y - 30.0) ** 2 < 100.0, 1.2, 0.0)
    s = OrderParameter2D(h=5.5, A=A0, dx=dx, delta0=delta0, beta=0.25, alpha=0.05, west="no_flux",
                         east="outflow", y="periodic", dt_max=0.1, delta_range=(0.5, 1.8))
    m0 = s.mass()
    res = s.run([t_end / 2, t_end])
    np.testing.assert_allclose(res.mass + res.mass_out, m0, rtol=1e-13)
    assert res.h.min() >= 0.0
    edges = []
    for A in res.A:
        cols = np.nonzero((A > 0.1).any(axis=0))[0]
        edges.append((x[cols.min()], x[cols.max()]))
    trace = np.abs(res.h[-1] - 5.5) > 0.05  # where the avalanche has moved grains
    return edges, trace, x


def test_2d_point_perturbation_downhill_only_then_uphill():
    # after the initial spreading of the seed (t < 40), the uphill edge retreats at delta0 = 1.03 and keeps
    # advancing uphill at 1.06; the downhill edge advances in both
    edges, _, _ = _avalanche_2d(1.03)
    (_, _), (up_mid, dn_mid), (up_end, dn_end) = edges
    assert up_end > up_mid + 5.0 and dn_end > dn_mid + 30.0
    edges, _, _ = _avalanche_2d(1.06)
    (_, _), (up_mid, dn_mid), (up_end, dn_end) = edges
    assert up_end < up_mid - 10.0 and dn_end > dn_mid + 30.0


# --------------------------------------------------------------------------- (3) fixed-flux inlet
# Period: the interval between onsets of outflow events (outflow rate rising through 5 % of J0) at the
# downhill end; in a periodic state J0 T = the mass one avalanche carries out (docs/order_parameter.md).
# The first-look measurements (recorded at dx = 0.5) used the inlet dA/dx = 0, the default before the literal
# inlet A = J0/(alpha h^3) became the default; they pin it with inlet_A="zero_gradient" (OLD_INLET).
OLD_INLET = "zero_gradient"


def _fed_chute(J0, t_end, cells=120, dx=0.5, h0=2.5, delta0=1.05, beta=1.0, alpha=0.05, inlet_A=OLD_INLET):
    s = OrderParameter1D(h=h0, A=0.0, dx=dx, cells=cells, delta0=delta0, beta=beta, alpha=alpha,
                         left={"flux": J0}, right="outflow", dt_max=0.2, delta_range=(0.5, 1.8), seed=1e-6,
                         inlet_A=inlet_A)
    m0 = s.mass()
    res = s.run(np.arange(1.0, t_end + 1.0))
    # round-off accumulates over the ~1e6 steps of the long low-flux runs: 1e-12 of the mass handled per 1e5 steps
    tol = 1e-12 * (m0 + res.mass_in[-1]) * max(1.0, res.steps / 1e5)
    np.testing.assert_allclose(res.mass - res.mass_in + res.mass_out, m0, rtol=0, atol=tol)
    assert res.h.min() >= 0.0
    out = np.diff(res.mass_out)  # outflow per unit time
    on = out > 0.05 * J0
    starts = res.t[1:][1:][on[1:] & ~on[:-1]]
    return out, starts


def _regular_period(J0, t_end, **kw):
    _, starts = _fed_chute(J0, t_end, **kw)
    iv = np.diff(starts)[-3:]
    assert iv.size == 3 and iv.std() < 0.02 * iv.mean()  # a regular sequence of avalanches
    return iv.mean()


# The lecture's avalanche parameters (h0, delta0, beta, alpha) = (3, 1.2, 0.25, 0.15): the initial layer lies in
# the bistable band (h_min(1.2) = 2.64 < 3 < h_c(1.2) = 3.51); the smallest flux of a steady flowing layer is
# alpha A+ h_min^3 = 1.25. Chute L = 100 (200 cells).
LECTURE = dict(cells=200, h0=3.0, delta0=1.2, beta=0.25, alpha=0.15)
# The release period against J0 with the old inlet at dx = 0.5 (T ~ J0^-0.72, not J0^-1: issue 6, blocked) is
# measured by experiments/order_parameter/fixed_flux_study.py (30 s of CPU, so not here); the strict xfail
# test_fixed_flux_period_exponent_with_the_literal_inlet below pins the unmet exponent with the default inlet.


def _max_amplitude_history(sim, times):
    """max_x A of `sim` at each of `times` (advancing it)."""
    history = np.empty(len(times))
    for k, t in enumerate(times):
        sim.advance(t)
        history[k] = sim.A.max()
    return history


# Why the exponent test above fails (docs/order_parameter.md, "Fixed flux: the diagnosis"): T = ΔM/J0 holds
# exactly in a periodic state, so T ∝ 1/J0 needs a J0-independent ΔM, i.e. stick-slip: a solid at rest (A = 0)
# while it loads, then a short avalanche on the flowing branch A+. In this model a loaded layer above h_c(δ)
# instead creeps (0 < A << A+, carrying mass) before, or instead of, an avalanche.
def _event_stats(J0, alpha, t_end):
    s = OrderParameter1D(h=3.0, A=0.0, dx=0.5, cells=200, delta0=1.2, beta=0.25, alpha=alpha, left={"flux": J0},
                         right="outflow", dt_max=0.2, delta_range=(0.5, 1.8), seed=1e-6, inlet_A=OLD_INLET)
    ts = np.arange(1.0, t_end + 1.0)
    Am = _max_amplitude_history(s, ts)
    half = ts.size // 2
    on = Am[half:] > 0.1 * Am[half:].max()
    up = np.flatnonzero(on[1:] & ~on[:-1]) + 1
    dn = np.flatnonzero(~on[1:] & on[:-1]) + 1
    dn = dn[dn > up[0]]
    n = min(up.size, dn.size)
    T = np.diff(ts[half:][up])[-4:]
    assert T.size == 4 and T.std() < 0.02 * T.mean()  # a regular sequence
    duration = (ts[half:][dn[:n]] - ts[half:][up[:n]])[-3:].mean()
    # max_x A half a period before each of the last 3 onsets (the middle of the loading phase)
    A_loading = Am[half:][up[-3:] - int(0.5 * T.mean())].min()
    return T.mean(), Am[half:].max(), duration, A_loading


def test_fixed_flux_events_are_creep_pulses_with_the_lecture_mobility():
    # alpha = 0.15: the "avalanches" never reach the flowing branch (A+ = 0.78) and last most of the period
    A_plus = branch_amplitudes(1.2, 3.0)[0]
    T, A_peak, duration, _ = _event_stats(0.05, 0.15, 26000.0)
    assert T == pytest.approx(286.0, rel=0.02)
    assert A_peak < 0.25 * A_plus and duration > 0.5 * T


def test_fixed_flux_avalanches_grow_out_of_a_creeping_wedge_at_small_mobility():
    # alpha = 0.025 (the lecture's numerics slide): real avalanches (A -> A+, duration << T), but the inlet
    # wedge is not at rest while it loads: half a period before each avalanche it creeps with A > 1e-3 (the
    # seed is 1e-6; a solid at rest has A = 0)
    A_plus = branch_amplitudes(1.2, 3.0)[0]
    T, A_peak, duration, A_loading = _event_stats(0.02, 0.025, 20000.0)
    assert A_peak > 0.9 * A_plus and duration < 0.15 * T
    assert A_loading > 1e-3


@pytest.mark.parametrize("inlet_A", ["flux", OLD_INLET])
def test_fixed_flux_steady_above_the_transition_lecture_parameters(inlet_A):
    # the default (literal) inlet and the old one: steady, outflow = J0, with no avalanche even while the chute
    # fills, above the fold flux alpha A+(h_min) h_min^3 = 1.25
    out, starts = _fed_chute(1.6, 1500.0, inlet_A=inlet_A, **LECTURE)
    assert starts.size <= 1 and np.abs(out[-300:] - 1.6).max() < 1e-6  # steady: outflow = J0


@pytest.mark.parametrize("dx", [0.5, 0.25])
def test_fixed_flux_transition_with_the_default_inlet_lecture_parameters(dx):
    # lecture set (alpha = 0.15), L = 100, default (literal) inlet: after the filling transient the flow is steady
    # at J0 = 0.7 (outflow = J0; a uniform layer on the middle branch A-(h), since 0.7 is below the fold flux
    # 1.25) and avalanching at 0.5, at dx = 0.5 and 0.25 alike; the transition is at 0.55-0.6
    # (docs/order_parameter.md, "Fixed flux: the inlet default")
    late = {}
    for J0 in (0.5, 0.7):
        s = OrderParameter1D(h=3.0, A=0.0, dx=dx, cells=int(100.0 / dx), delta0=1.2, beta=0.25, alpha=0.15,
                             left={"flux": J0}, right="outflow", dt_max=0.2, delta_range=(0.5, 1.8), seed=1e-6)
        s.advance(11000.0)
        o = s.mass_out
        s.advance(12000.0)
        late[J0] = ((s.mass_out - o) / 1000.0 / J0, s)
    assert np.ptp(late[0.5][1].h) > 0.5  # still avalanching: a loaded wedge, not a uniform layer
    r, s = late[0.7]
    assert r == pytest.approx(1.0, abs=1e-7) and np.ptp(s.h) < 1e-6
    assert s.A[0] == pytest.approx(branch_amplitudes(1.2, s.h[0])[1], rel=1e-6)
    assert 0.15 * s.A[0] * s.h[0] ** 3 == pytest.approx(0.7, rel=1e-6)


def test_fixed_flux_with_a_layer_below_h_min_periods_go_as_J0_to_the_minus_1_7():
    # delta0 = 1.05, beta = 1, alpha = 0.05, h0 = 2.5 < h_min(1.05) = 3.04 on L = 60: the avalanches carry only
    # the wedge the inlet builds, whose mass falls with J0 (J0 T = 93, 76, 52), so T ~ J0^-1.7 (measured 466,
    # 253, 116); steady flow at J0 = 1
    periods = {J0: _regular_period(J0, t_end) for J0, t_end in ((0.2, 6000.0), (0.3, 3000.0), (0.45, 1500.0))}
    J = np.array(sorted(periods))
    slope = np.polyfit(np.log(J), np.log([periods[j] for j in J]), 1)[0]
    assert slope == pytest.approx(-1.72, abs=0.1)
    assert periods[0.2] * 0.2 > periods[0.3] * 0.3 > periods[0.45] * 0.45  # mass per avalanche falls with J0
    out, starts = _fed_chute(1.0, 1000.0)
    assert starts.size <= 1 and np.abs(out[-300:] - 1.0).max() < 1e-6


# Second look (docs/order_parameter.md, "Fixed flux: second look"): the inlet condition, and the steady creep state.
# These runs were recorded with inlet_A = ("flux", 1.5); the cap never acts in them (A_f = J0/(alpha h0^3) < 0.07),
# so the default ("flux", 2/sqrt(3)) gives the same numbers bit for bit.
def _literal_chute(J0, L, dx, inlet_A="flux"):
    return OrderParameter1D(h=3.0, A=0.0, dx=dx, cells=int(round(L / dx)), delta0=1.2, beta=0.25, alpha=0.025,
                            left={"flux": J0}, right="outflow", dt_max=0.2, delta_range=(0.5, 1.8), seed=1e-6,
                            inlet_A=inlet_A)


def test_fixed_flux_inlet_literal_condition_has_a_grid_limit_the_default_does_not():
    # J0 fed into a resting solid with dA/dx = 0 cannot leave the first cell once the unstable region (one cell)
    # is narrower than the diffusive nucleus: a one-cell tower (h[0] = 70 at dx = 0.125, t = 600; 4.0 at 0.5).
    # The lecture's literal inlet J = alpha A h^3 = J0 (A on the face = J0/(alpha h0^3)) converges.
    towers = []
    for dx in (0.5, 0.125):
        s = _literal_chute(0.02, 40.0, dx, inlet_A=OLD_INLET)
        s.advance(600.0)
        towers.append(s.h[0])
    assert towers[1] > 10.0 * towers[0] > 30.0
    xs = np.arange(0.0, 10.0, 0.5)
    prof = {}
    for dx in (0.25, 0.125):
        s = _literal_chute(0.02, 40.0, dx)
        s.advance(600.0)
        prof[dx] = np.interp(xs, s.x, s.h)
    assert np.abs(prof[0.25] - prof[0.125]).max() < 0.01 * 3.0


def test_fixed_flux_small_flux_is_steady_creep_on_the_unstable_branch():
    # On a chute shorter than L* = pi/(2 sqrt(a A-)) (27.7 at J0 = 0.005) a small feed does not give avalanches:
    # the whole layer creeps steadily, outflow = J0, with Lambda < 0 everywhere (a linearly stable solid, h just
    # below h_c(1.2) = 3.512) and A on the unstable middle branch A-(h, delta), carrying J = J0.
    J0 = 0.005
    s = _literal_chute(J0, 20.0, 0.25)
    s.advance(100.0 / J0)
    m1, o1 = s.mass(), s.mass_out
    s.advance(120.0 / J0)
    assert (s.mass_out - o1) / (20.0 / J0) == pytest.approx(J0, rel=0.01) and abs(s.mass() - m1) < 0.1
    hx = np.gradient(s.h, s.dx)
    delta = np.clip(1.2 - 0.25 * hx, 0.5, 1.8)
    lam_loc = delta - 1.0 - math.pi ** 2 / (4.0 * s.h ** 2)
    A_minus = np.array([branch_amplitudes(d, h)[1] for d, h in zip(delta, s.h)])
    assert lam_loc.max() < 0.0 and h_c(1.2) - 0.05 < s.h.min() <= s.h.max() < h_c(1.2)
    np.testing.assert_allclose(s.A, A_minus, rtol=0.03)
    np.testing.assert_allclose(0.025 * s.A * s.h ** 3, J0, rtol=0.01)
    assert s.A.max() < 0.01 * branch_amplitudes(1.2, 3.5)[0]


def _literal_event_period(J0, L=100.0, dx=0.25):
    """Event period with the converged inlet: onsets of max_x A rising through 10 % of its largest value
    (second half of the run), mean of the last 4 intervals; asserts a regular sequence of real avalanches."""
    s = _literal_chute(J0, L, dx)
    ts = np.arange(1.0, 16 * 30.0 / J0 + 2000.0)
    Am = _max_amplitude_history(s, ts)
    half = ts.size // 2
    on = Am[half:] > 0.1 * Am[half:].max()
    iv = np.diff(ts[half:][np.flatnonzero(on[1:] & ~on[:-1]) + 1])[-4:]
    assert iv.size == 4 and iv.std() < 0.03 * iv.mean() and Am[half:].max() > 0.8 * branch_amplitudes(1.2, 3.5)[0]
    return iv.mean()


@pytest.mark.xfail(strict=True, reason="with the converged inlet A = J0/(alpha h^3) (dx = 0.25, L = 100, alpha = 0.025) "
                   "T = 355.5, 3795 at J0 = 0.04, 0.01: exponent -1.71 (-1.59 over 0.005-0.04): the avalanche sets off "
                   "when the creeping plateau outgrows L* ~ J0^-1/2; see docs/order_parameter.md, second look")
def test_fixed_flux_period_exponent_with_the_literal_inlet():
    J = (0.04, 0.01)
    slope = np.polyfit(np.log(J), np.log([_literal_event_period(j) for j in J]), 1)[0]
    assert slope == pytest.approx(-1.0, abs=0.1)
