"""Numba kernels for the Aranson–Tsimring depth-averaged order-parameter model (physics.md §9).

Dimensionless equations (the seed lecture's units: lengths in grain diameters, time in the order-parameter
relaxation time), x downhill, y across the slope:

    A_t = Λ A + ∇²A + a(δ) A² − (3/4) A³,   Λ = δ − 1 − π²/(4h²),   a(δ) = 8(2 − δ)/(3π),
    δ   = δ0 − β h_x,
    h_t + ∂x J = 0,   J = α A h³   (downhill; the transverse flux is neglected, as in the lecture).

Sign convention: x points downhill and J > 0 carries grains downhill. A layer that thickens downhill
(h_x > 0) has a gentler free surface, so δ falls (β > 0). A ≥ 0 is the fluidised amplitude (ρ = 1 at the
bed, ρ = 1 − A at the surface), A = 0 the solid.

Scheme (one step of length dt, "IMEX-LI": linearly implicit Euler for A, then explicit upwind for h):

1. δ and Λ from hⁿ (central h_x, one-sided at a non-periodic boundary; δ optionally clipped to
   [dlo, dhi], see below). The reaction is split by sign,
   growth G = max(Λ, 0) + max(a, 0) Aⁿ explicit, decay D = −min(Λ, 0) − min(a, 0) Aⁿ + (3/4)(Aⁿ)² implicit:

       (1 + dt D) Aⁿ⁺¹ − dt ∇²_h Aⁿ⁺¹ = Aⁿ (1 + dt G).

   The fixed points of this map are exactly the zeros of the cubic and the stability of A = 0 is decided
   by the sign of Λ exactly, so the discrete phase diagram (h_min, h_c) is the continuum one at any dt.
   The matrix is an M-matrix, so Aⁿ⁺¹ ≥ 0 whenever Aⁿ ≥ 0, for any dt: diffusion, the (arbitrarily
   stiff) decay −π²/(4h²) of thin layers and the cubic saturation impose no step limit. The step is
   first order in time. In 1D the Laplacian is one tridiagonal (cyclic when periodic) solve; in 2D it is
   factored into an x sweep and a y sweep (locally one-dimensional backward Euler, splitting error
   O(dt²) per step, still unconditionally stable and positive).
2. Mass: first-order upwind finite volumes with the donor cell on the uphill side (J ≥ 0),
   J_{i+1/2} = α Aⁿ⁺¹_i hⁿ_i³, limited to at most hⁿ_i Δx/dt so that no cell gives away more than it has.
   Cells exchange mass only through faces, so the total changes only through the boundaries (to
   round-off), and h ≥ 0 always. The limiter never acts under the step limit below.

Stability limit (the only one): the explicit mass update and the explicit coupling δ(h_x) form a
hyperbolic pair with the largest characteristic speed

    s = ½ [u + sqrt(u² + 4 β α h³ |A − 8A²/(3π)|)],   u = 3 α A h²,

and the step obeys dt ≤ cfl Δx / max(s) (cfl ≤ 0.9, default 0.5), together with a user cap dt_max (an
accuracy choice: the A dynamics is first order in dt). With α = 0 only dt_max applies.

Well-posedness and the δ clip: the single-mode cubic is meant for δ near 1. Far below (δ ≲ 0.4 at
h = 10) the flowing branch disappears and for δ ≲ −0.7 a spurious second branch with A+ ≈ (4/3) a(δ) > 1.18
appears, on which ∂A+/∂δ < 0 and A − 8A²/(3π) < 0: there the slope coupling is anti-diffusive and the
initial-value problem is ill posed (grid-dependent spikes, not a scheme instability). Large β|h_x| reaches
it. Clipping δ to [dlo, dhi] (the driver's ``delta_range``, default: no clip) keeps the problem well posed.

Boundary codes (x faces): 0 = no-flux (J = 0, ∂A/∂n = 0), 1 = periodic, 2 = fixed flux (left only): J0
enters the first cell, 3 = outflow (the donor flux leaves; ∂A/∂n = 0). In y (2D): 0 = no-flux, 1 = periodic.

The order parameter on a fixed-flux inlet face (`inlet_mode`, `inlet_face_value`): INLET_FLUX is the lecture's
literal condition J = α A h³ = J0 on the face, A_f = min(J0/(α h0³), cap) with h0 the first cell's thickness,
imposed through a ghost value; INLET_NEUMANN is ∂A/∂n = 0; INLET_FIXED a given A_f. The drivers default to
INLET_FLUX with cap = 2/√3 (docs/order_parameter.md, "Fixed flux: the inlet default"). With ∂A/∂n = 0 the
fixed-flux problem has no grid limit when the inlet layer is solid: the unstable region the feed makes is one
cell wide, narrower than the critical nucleus once Δx ≤ 0.125, so J0 piles up in the first cell (a one-cell
tower); the literal condition converges ("Fixed flux: second look"). A = J0/(αh³) on the face makes a loaded
layer below h_c creep on the unstable branch A− ≈ J0/(αh³) rather than rest: that is the model's response to
the lecture's condition, not a defect of the scheme.

Seed: A = 0 is invariant, so a linearly unstable solid (Λ > 0) would never fluidise in exact arithmetic.
The parameter `seed` ε ≥ 0 (default 0) raises A to at least ε before each step in cells where Λ > 0 —
the model's stand-in for the noise that triggers a real unstable layer; it never touches a stable or
metastable solid (Λ < 0).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

BC_NOFLUX = 0
BC_PERIODIC = 1
BC_FLUX = 2
BC_OUTFLOW = 3
# the order parameter on a fixed-flux inlet face (see `inlet_face_value`)
INLET_NEUMANN = 0
INLET_FLUX = 1
INLET_FIXED = 2

_A_COEF = 8.0 / (3.0 * math.pi)
_QUARTER_PI2 = 0.25 * math.pi * math.pi
_H_FLOOR = 1e-6


@njit(cache=True, error_model="numpy")
def _solve_line(low, diag, up, rhs, periodic, cp, dp, work, out):
    """Tridiagonal solve (Thomas), or cyclic by Sherman–Morrison when `periodic`.

    Row i: low[i] x[i-1] + diag[i] x[i] + up[i] x[i+1] = rhs[i]; low[0] and up[n-1] couple the ends
    when periodic and are ignored otherwise. Diagonally dominant systems only (no pivoting).
    """
    n = diag.shape[0]
    if n == 1:
        out[0] = rhs[0] / (diag[0] + (low[0] + up[0] if periodic else 0.0))
        return
    if not periodic:
        cp[0] = up[0] / diag[0]
        dp[0] = rhs[0] / diag[0]
        for i in range(1, n):
            m = diag[i] - low[i] * cp[i - 1]
            cp[i] = up[i] / m if i < n - 1 else 0.0
            dp[i] = (rhs[i] - low[i] * dp[i - 1]) / m
        out[n - 1] = dp[n - 1]
        for i in range(n - 2, -1, -1):
            out[i] = dp[i] - cp[i] * out[i + 1]
        return
    # cyclic: A = T + u v^T with u = (g, 0.., up[n-1]), v = (1, 0.., low[0]/g)
    g = -diag[0]
    alpha = up[n - 1]
    beta = low[0]
    # modified diagonal in `work`
    for i in range(n):
        work[i] = diag[i]
    work[0] = diag[0] - g
    work[n - 1] = diag[n - 1] - alpha * beta / g
    # solve T y = rhs
    cp[0] = up[0] / work[0]
    dp[0] = rhs[0] / work[0]
    for i in range(1, n):
        m = work[i] - low[i] * cp[i - 1]
        cp[i] = up[i] / m if i < n - 1 else 0.0
        dp[i] = (rhs[i] - low[i] * dp[i - 1]) / m
    out[n - 1] = dp[n - 1]
    for i in range(n - 2, -1, -1):
        out[i] = dp[i] - cp[i] * out[i + 1]
    # solve T z = u, z stored via dp/cp reuse into `work` after y is kept in out
    # forward sweep for u = (g, 0, ..., alpha)
    cp[0] = up[0] / work[0]
    dp[0] = g / work[0]
    for i in range(1, n):
        m = work[i] - low[i] * cp[i - 1]
        cp[i] = up[i] / m if i < n - 1 else 0.0
        ui = alpha if i == n - 1 else 0.0
        dp[i] = (ui - low[i] * dp[i - 1]) / m
    # back substitution into dp (z)
    for i in range(n - 2, -1, -1):
        dp[i] = dp[i] - cp[i] * dp[i + 1]
    fact = (out[0] + beta / g * out[n - 1]) / (1.0 + dp[0] + beta / g * dp[n - 1])
    for i in range(n):
        out[i] -= fact * dp[i]


@njit(cache=True, error_model="numpy")
def _hx_line(h, i, dx, periodic):
    n = h.shape[0]
    if n == 1:
        return 0.0
    if periodic:
        return (h[(i + 1) % n] - h[(i - 1) % n]) / (2.0 * dx)
    if i == 0:
        return (h[1] - h[0]) / dx
    if i == n - 1:
        return (h[n - 1] - h[n - 2]) / dx
    return (h[i + 1] - h[i - 1]) / (2.0 * dx)


@njit(cache=True, error_model="numpy")
def _reaction(A, h, delta):
    """(G, D): explicit growth rate and implicit decay rate of the linearly implicit A step."""
    hh = max(h, _H_FLOOR)
    lam = delta - 1.0 - _QUARTER_PI2 / (hh * hh)
    a = _A_COEF * (2.0 - delta)
    g = max(lam, 0.0) + max(a, 0.0) * A
    d = -min(lam, 0.0) - min(a, 0.0) * A + 0.75 * A * A
    return g, d


@njit(cache=True, error_model="numpy")
def _seeded(A, h, delta, seed):
    a0 = A if A > 0.0 else 0.0
    if seed > 0.0 and a0 < seed:
        hh = max(h, _H_FLOOR)
        if delta - 1.0 - _QUARTER_PI2 / (hh * hh) > 0.0:
            a0 = seed
    return a0


@njit(cache=True, error_model="numpy")
def _speed(A, h, alpha, beta):
    """Largest characteristic speed of the explicit (A, h) coupling (see the module docstring)."""
    if alpha <= 0.0 or A <= 0.0:
        return 0.0
    u = 3.0 * alpha * A * h * h
    s = abs(A - _A_COEF * A * A)
    return 0.5 * (u + math.sqrt(u * u + 4.0 * beta * alpha * h * h * h * s))


@njit(cache=True, error_model="numpy")
def stable_dt_1d(A, h, dx, alpha, beta, cfl, dt_max):
    smax = 0.0
    for i in range(A.shape[0]):
        s = _speed(A[i], h[i], alpha, beta)
        if s > smax:
            smax = s
    if smax > 0.0:
        return min(dt_max, cfl * dx / smax)
    return dt_max


@njit(cache=True, error_model="numpy")
def _mass_update_line(h, A, dx, dt, alpha, left, right, J0, flux):
    """Upwind conservative update of one x line in place; returns (mass in at left, mass out at right)
    per unit cross-slope width (already multiplied by dt)."""
    n = h.shape[0]
    cap = dx / dt
    for i in range(n):
        a = A[i] if A[i] > 0.0 else 0.0
        f = alpha * a * h[i] * h[i] * h[i]
        lim = h[i] * cap
        flux[i] = f if f < lim else lim  # face i+1/2
    if right == BC_PERIODIC:
        fin = flux[n - 1]
        fout = flux[n - 1]
    else:
        if left == BC_FLUX:
            fin = J0
        else:
            fin = 0.0
        if right == BC_OUTFLOW:
            fout = flux[n - 1]
        else:
            fout = 0.0
            flux[n - 1] = 0.0
    r = dt / dx
    prev = fin
    for i in range(n):
        cur = flux[i]
        h[i] = h[i] + r * (prev - cur)
        if h[i] < 0.0:  # round-off only
            h[i] = 0.0
        prev = cur
    if right == BC_PERIODIC:
        return 0.0, 0.0
    return fin * dt, fout * dt


@njit(cache=True, error_model="numpy")
def inlet_face_value(inlet_mode, inlet_value, J0, alpha, h0):
    """A on the inlet face of a fixed-flux inlet: INLET_NEUMANN -> -1 (none, ∂A/∂n = 0); INLET_FLUX -> the
    amplitude that carries J0 in the first cell's thickness, J0/(α h0³), capped at `inlet_value`;
    INLET_FIXED -> `inlet_value`."""
    if inlet_mode == INLET_FIXED:
        return inlet_value
    if inlet_mode == INLET_FLUX:
        if alpha <= 0.0 or h0 <= 0.0:
            return inlet_value
        return min(J0 / (alpha * h0 * h0 * h0), inlet_value)
    return -1.0


@njit(cache=True, error_model="numpy")
def step_1d(A, h, dx, dt, delta0, beta, alpha, dlo, dhi, seed, left, right, J0, low, diag, up, rhs, cp, dp, work, out, flux,
            inlet_mode=0, inlet_value=0.0):
    """One step of the scheme in place. Returns (mass_in, mass_out) of the step.

    A fixed-flux inlet with inlet_mode != INLET_NEUMANN imposes A on the inlet face (`inlet_face_value`) by a
    ghost value A_g = 2 A_f − A_0 (diagonal +r, right-hand side +2 r A_f: still an M-matrix)."""
    n = A.shape[0]
    periodic = left == BC_PERIODIC
    r = dt / (dx * dx)
    for i in range(n):
        delta = min(max(delta0 - beta * _hx_line(h, i, dx, periodic), dlo), dhi)
        a0 = _seeded(A[i], h[i], delta, seed)
        g, d = _reaction(a0, h[i], delta)
        rhs[i] = a0 * (1.0 + dt * g)
        diag[i] = 1.0 + dt * d + 2.0 * r
        low[i] = -r
        up[i] = -r
    if not periodic:
        a_face = inlet_face_value(inlet_mode, inlet_value, J0, alpha, h[0]) if left == BC_FLUX else -1.0
        if a_face >= 0.0:
            diag[0] += r
            rhs[0] += 2.0 * r * a_face
        else:
            diag[0] -= r
        diag[n - 1] -= r
    _solve_line(low, diag, up, rhs, periodic, cp, dp, work, out)
    for i in range(n):
        A[i] = out[i] if out[i] > 0.0 else 0.0
    if alpha > 0.0:
        return _mass_update_line(h, A, dx, dt, alpha, left, right, J0, flux)
    return 0.0, 0.0


@njit(cache=True, error_model="numpy")
def advance_1d(A, h, dx, t, t_stop, dt_max, cfl, delta0, beta, alpha, dlo, dhi, seed, left, right, J0, max_steps,
               h_max, u_max, inlet_mode, inlet_value):
    """Advance (A, h) in place from t to t_stop. Returns (t, steps, mass_in, mass_out).

    h_max and u_max are updated after every step with h and the depth-averaged velocity J/h = α A h².
    """
    n = A.shape[0]
    low = np.empty(n)
    diag = np.empty(n)
    up = np.empty(n)
    rhs = np.empty(n)
    cp = np.empty(n)
    dp = np.empty(n)
    work = np.empty(n)
    out = np.empty(n)
    flux = np.empty(n)
    steps = 0
    m_in = 0.0
    m_out = 0.0
    while t < t_stop and steps < max_steps:
        dt = stable_dt_1d(A, h, dx, alpha, beta, cfl, dt_max)
        if t + dt >= t_stop:
            dt = t_stop - t
        elif t + 2.0 * dt > t_stop:
            dt = 0.5 * (t_stop - t)
        mi, mo = step_1d(A, h, dx, dt, delta0, beta, alpha, dlo, dhi, seed, left, right, J0,
                         low, diag, up, rhs, cp, dp, work, out, flux, inlet_mode, inlet_value)
        m_in += mi
        m_out += mo
        t += dt
        steps += 1
        for i in range(n):
            if h[i] > h_max[i]:
                h_max[i] = h[i]
            ui = alpha * A[i] * h[i] * h[i]
            if ui > u_max[i]:
                u_max[i] = ui
    return t, steps, m_in, m_out


@njit(cache=True, error_model="numpy")
def advance_2d(A, h, dx, dy, t, t_stop, dt_max, cfl, delta0, beta, alpha, dlo, dhi, seed, west, east, ybc, J0, max_steps,
               h_max, u_max, inlet_mode, inlet_value):
    """Advance 2D fields A[j, i], h[j, i] (j across the slope, i downhill) in place from t to t_stop.

    h_max and u_max (same shape) are updated after every step with h and the downhill velocity α A h².

    Returns (t, steps, mass_in, mass_out), masses per unit Δy summed over rows times Δy (i.e. area units
    times thickness: Σ over rows of dt J Δy).
    """
    ny, nx = A.shape
    nmax = max(nx, ny)
    low = np.empty(nmax)
    diag = np.empty(nmax)
    up = np.empty(nmax)
    rhs = np.empty(nmax)
    cp = np.empty(nmax)
    dp = np.empty(nmax)
    work = np.empty(nmax)
    out = np.empty(nmax)
    flux = np.empty(nx)
    steps = 0
    m_in = 0.0
    m_out = 0.0
    xper = west == BC_PERIODIC
    yper = ybc == BC_PERIODIC
    while t < t_stop and steps < max_steps:
        smax = 0.0
        for j in range(ny):
            for i in range(nx):
                s = _speed(A[j, i], h[j, i], alpha, beta)
                if s > smax:
                    smax = s
        dt = dt_max
        if smax > 0.0:
            dt = min(dt_max, cfl * dx / smax)
        if t + dt >= t_stop:
            dt = t_stop - t
        elif t + 2.0 * dt > t_stop:
            dt = 0.5 * (t_stop - t)
        rx = dt / (dx * dx)
        ry = dt / (dy * dy)
        # x sweep with the reaction
        for j in range(ny):
            hrow = h[j]
            for i in range(nx):
                delta = min(max(delta0 - beta * _hx_line(hrow, i, dx, xper), dlo), dhi)
                a0 = _seeded(A[j, i], hrow[i], delta, seed)
                g, d = _reaction(a0, hrow[i], delta)
                rhs[i] = a0 * (1.0 + dt * g)
                diag[i] = 1.0 + dt * d + 2.0 * rx
                low[i] = -rx
                up[i] = -rx
            if not xper:
                a_face = inlet_face_value(inlet_mode, inlet_value, J0, alpha, hrow[0]) if west == BC_FLUX else -1.0
                if a_face >= 0.0:
                    diag[0] += rx
                    rhs[0] += 2.0 * rx * a_face
                else:
                    diag[0] -= rx
                diag[nx - 1] -= rx
            _solve_line(low[:nx], diag[:nx], up[:nx], rhs[:nx], xper, cp[:nx], dp[:nx], work[:nx], out[:nx])
            for i in range(nx):
                A[j, i] = out[i] if out[i] > 0.0 else 0.0
        # y sweep (pure diffusion)
        if ny > 1:
            for i in range(nx):
                for j in range(ny):
                    rhs[j] = A[j, i]
                    diag[j] = 1.0 + 2.0 * ry
                    low[j] = -ry
                    up[j] = -ry
                if not yper:
                    diag[0] -= ry
                    diag[ny - 1] -= ry
                _solve_line(low[:ny], diag[:ny], up[:ny], rhs[:ny], yper, cp[:ny], dp[:ny], work[:ny], out[:ny])
                for j in range(ny):
                    A[j, i] = out[j] if out[j] > 0.0 else 0.0
        if alpha > 0.0:
            for j in range(ny):
                mi, mo = _mass_update_line(h[j], A[j], dx, dt, alpha, west, east, J0, flux)
                m_in += mi * dy
                m_out += mo * dy
        t += dt
        steps += 1
        for j in range(ny):
            for i in range(nx):
                if h[j, i] > h_max[j, i]:
                    h_max[j, i] = h[j, i]
                ui = alpha * A[j, i] * h[j, i] * h[j, i]
                if ui > u_max[j, i]:
                    u_max[j, i] = ui
    return t, steps, m_in, m_out
