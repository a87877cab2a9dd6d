"""Fused numba kernels of the 1D slope-aligned Savage-Hutter solver.

Equations (physics.md section 1; Savage & Hutter 1989), x along the bed, h normal to it:

    h_t + (h u)_x = 0
    (h u)_t + (chi h u^2 + 1/2 K g cos(theta) h^2)_x = g h sin(theta) - g cos(theta) h b_x - tau_b / rho

Space: finite volumes, HLL flux (`riemann.hll_flux`, as `hll_flux_of_speeds`) and hydrostatic reconstruction of
the bed offset b (Audusse, Bouchut, Bristeau, Klein & Perthame 2004). At second order the face values come from MUSCL
reconstruction of the Riemann invariants u -+ 2c (c = sqrt(K g cos(theta) h)) and of b, with Audusse's
centred source -g cos(theta) h_mean (b_{i+1/2-} - b_{i-1/2+}). Reconstructing the invariants rather than
(h, u) keeps a simple wave such as the Ritter fan (where u + 2c is constant) nearly exact up to the tip,
which halves the lag of a dam-break front; cells next to a dry cell are reconstructed at first order.

Sources: the along-slope gravity g sin(theta) h and the friction act on the same thickness, by default the
stage's *updated* thickness (physics.md section 1: using different thicknesses for the two makes the
dam-break front lag by 8-10 %). That choice is first order in time where h changes fast (a filling
front): on the Savage-Hutter cap it puts the 1e-3 H0 front 1.0 % ahead at dx = 0.05 m and CFL 0.45,
0.3 % at dx = 0.0125 m. `source_level = 0` uses the stage's starting thickness instead, which is a
consistent second-order method of lines (cap front 0.07 % at any CFL) but lets a dam-break tip lag
(2.2 % at dx = 0.25 m). See README, "Numerics".

Time: forward Euler (order 1) or Heun's SSP-RK2 (order 2), written as stages
U_new = w_a U_a + w_b (U_b + dt L(U_b)) with friction applied implicitly over w_b dt on the combined
momentum (`friction_projection.project_momentum`), which stops a flow exactly, never reverses it, and lets
a stage that stopped stay stopped.

Material held by friction. An interface is *locked* when the cells on both sides are at rest (q = 0
exactly, or dry) and the driving force across it, pressure and bed-slope terms included, does not exceed
the law's static stress (`lock_interfaces`). No mass crosses a locked interface, and a resting cell whose
two interfaces are locked keeps q = 0. This is the "zero flux through any interface where both sides are
held by friction" option of physics.md section 1: a Coulomb heap with |tan(theta) - (h + b)_x| <= tan(delta)
on the discrete surface stays bit-for-bit at rest, although the HLL mass flux between two resting cells
of different h is not zero.

Depth-averaged viscosity (Gray & Edwards 2014), optional: (nu h^(3/2) u_x)_x in the momentum equation,
implicit (`viscosity.viscous_momentum`, one tridiagonal solve per stage over the weight w_b dt), applied to
the predicted momentum of every cell before the friction projection. It adds no time-step limit. It is
switched on at run time by work[_W_FLAG, 0] (`set_viscosity`); an inviscid run takes the fused loop below
unchanged. A held pile keeps q = 0 bit for bit (no viscous stress across locked interfaces, and a resting
cell dragged by a moving neighbour is still held while the drag stays below its static stress).

Speed (issue 8). Dry cells cost nothing: each step computes only the window of cells around the wet ones
(`_window`: the cells with h != 0 or q != 0 and three dry cells on each side), whose result is that of the whole
chute bit for bit (`set_every_cell`). The per-cell loops are branch-free where they can be, so that LLVM
vectorises them: the face values (`_face_values`), the fluxes (`riemann.hll_flux_of_speeds`), and for Coulomb
friction the locks and the stage update (`_coulomb_locks`, `_coulomb_cells`, with the general per-cell code
for the walls and the cells whose friction projection iterates: `set_general_paths` takes it everywhere, with
the same bits). tests/test_core_paths.py checks both switches; see BENCHMARKS.md, 1D throughput.

Positivity: h >= 0 under CFL <= 1/2 at both orders; a stage that still produces h < 0 (beyond round-off)
is rejected and the step is retried with half the time step. Velocities in films thinner than the dry
threshold are desingularised (`reconstruction.film_velocity`).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from .boundary1d import BC_INFLOW, BC_PERIODIC, BC_WALL, NG, fill_ghosts
from .friction_projection import project_momentum
from .jit_options import KERNEL, NO_NRT
from .reconstruction import (LIMITER_MC, LIMITER_MINMOD, LIMITER_NONE, LIMITER_VAN_LEER, film_velocity, is_finite,
                             limited_slope)
from .viscosity import viscous_momentum
from .riemann import hll_flux_of_speeds, hll_wave_speeds, largest_speed
from ..friction.dispatch import COULOMB, ORDER_PARAMETER, basal_stress, static_stress
from ..friction import order_parameter as op_law

STATUS_OK = 0
STATUS_STEP_LIMIT = 1
STATUS_NONFINITE = 2
STATUS_NEGATIVE = 3

# rows of the work array
(_W_H1, _W_Q1, _W_H2, _W_Q2, _W_FH, _W_FQL, _W_FQR, _W_SRC, _W_HFL, _W_HFR, _W_UFL, _W_UFR, _W_BFL, _W_BFR,
 _W_LOCK) = range(15)
# depth-averaged viscosity (core/viscosity.py): nu per cell and the run-time flag (element 0 of _W_FLAG is 1.0
# when some nu > 0), both set by `set_viscosity`; the stage's predicted momentum and source thickness; scratch.
# Element 1 of _W_FLAG: compute every cell (`set_every_cell`); element 2: the general per-cell code for Coulomb
# friction too (`set_general_paths`).
_W_NU, _W_FLAG, _W_QT, _W_HT, _W_AF, _W_CP, _W_DP, _W_VU, _W_VZ = range(15, 24)
# the at-rest logic: driving acceleration across each interface, and which cells are still
_W_DRV, _W_STILL, _W_OK = range(24, 27)
# the order-parameter friction law (friction/order_parameter.py): A of the state, A of the stage's input state,
# and h A after the first and the second stage. Used only when law == ORDER_PARAMETER.
_W_TA, _W_TB, _W_TH1, _W_TH2 = range(27, 31)
# still cells held by friction as a whole (`lock_interfaces`); the one-sided fluxes at each interface: pressure
# (hydrostatic-reconstruction corrections included) and advective momentum flux chi h u^2 of the left and right face
_W_HOLD, _W_PQL, _W_PQR, _W_AQL, _W_AQR = range(31, 36)
# the largest wave speed of each interface (`interface_fluxes`); the cells a Coulomb stage leaves to the general
# per-cell code (`_coulomb_cells`)
_W_SPEED, _W_GENERAL = 36, 37
WORK_ROWS = 38


@njit(inline="always", cache=True, error_model="numpy")
def _earth_pressure(u_left, u_right, h_left, h_right, k_active, k_passive, passive_thickness):
    """K at an interface: passive where the flow converges (u_x < 0), active otherwise.

    Only cells thicker than `passive_thickness` can be passive: in the thin edges of a flow the sign of
    u_x is set by numerical noise, and a passive K there (with its larger wave speeds) makes the edge run
    away. The pressure of such thin layers is negligible either way.
    """
    # (one select, no branch: the loop of fluxes vectorises)
    return k_passive if (h_left > passive_thickness) & (h_right > passive_thickness) & (u_right < u_left) else k_active


@njit(**KERNEL)
def _face_values(h, q, bed, g_cos, k_active, dry, lo, hi, limiter, face_h_left, face_h_right, face_u_left,
                 face_u_right, face_b_left, face_b_right, source):
    """`_face_values_loop` with the limiter as a constant in each of its four copies, whose tests then fold. The
    output rows are arguments: taken from the work array inside the loop's function, they stopped it from
    vectorising."""
    if limiter == LIMITER_NONE:
        _face_values_loop(h, q, bed, g_cos, k_active, dry, lo, hi, LIMITER_NONE, face_h_left, face_h_right,
                          face_u_left, face_u_right, face_b_left, face_b_right, source)
    elif limiter == LIMITER_MINMOD:
        _face_values_loop(h, q, bed, g_cos, k_active, dry, lo, hi, LIMITER_MINMOD, face_h_left, face_h_right,
                          face_u_left, face_u_right, face_b_left, face_b_right, source)
    elif limiter == LIMITER_VAN_LEER:
        _face_values_loop(h, q, bed, g_cos, k_active, dry, lo, hi, LIMITER_VAN_LEER, face_h_left, face_h_right,
                          face_u_left, face_u_right, face_b_left, face_b_right, source)
    else:
        _face_values_loop(h, q, bed, g_cos, k_active, dry, lo, hi, LIMITER_MC, face_h_left, face_h_right,
                          face_u_left, face_u_right, face_b_left, face_b_right, source)


@njit(inline="always", cache=True, error_model="numpy")
def _face_values_loop(h, q, bed, g_cos, k_active, dry, lo, hi, limiter, face_h_left, face_h_right, face_u_left,
                      face_u_right, face_b_left, face_b_right, source):
    """The face values of the cells lo-1 .. hi (h, u and b at each cell's left and right face, rows _W_HFL .. _W_BFR
    of work) and Audusse's centred bed source (_W_SRC) for `interface_fluxes`: MUSCL on the Riemann invariants
    u -+ 2c (c = sqrt(K_active g cos(theta) h)) and on b, with `limiter`; first order (the cell's own values, no
    source) without a limiter and in a cell next to a dry one (h <= h_dry). Written without branches (both cases
    computed, one selected: the same arithmetic), so that the loop vectorises; limiter is a constant at each call
    site, which folds its tests (and, for LIMITER_NONE, the MUSCL arithmetic) away."""
    for k_cell in range(hi - lo + 2):
        # unsigned indices: numba tests a signed index for a negative (wrap-around) value at every access, which
        # stops a loop from vectorising
        i = np.uint64(lo - 1 + k_cell)
        im = np.uint64(lo - 2 + k_cell)
        ip = np.uint64(lo + k_cell)
        h_c = h[i]
        h_m = h[im]
        h_p = h[ip]
        b_c = bed[i]
        u_c = film_velocity(h_c, q[i], dry)
        first = (limiter == LIMITER_NONE) | (h_c <= dry) | (h_m <= dry) | (h_p <= dry)
        k_g = k_active * g_cos[i]
        c_m = math.sqrt(k_g * h_m)
        c_c = math.sqrt(k_g * h_c)
        c_p = math.sqrt(k_g * h_p)
        u_m = q[im] / h_m
        u_p = q[ip] / h_p
        s_plus = limited_slope(u_c + 2.0 * c_c - u_m - 2.0 * c_m, u_p + 2.0 * c_p - u_c - 2.0 * c_c, limiter)
        s_minus = limited_slope(u_c - 2.0 * c_c - u_m + 2.0 * c_m, u_p - 2.0 * c_p - u_c + 2.0 * c_c, limiter)
        s_b = limited_slope(b_c - bed[im], bed[ip] - b_c, limiter)
        # c at the faces is c_c -+ d. The face thicknesses then sum to 2 (c_c^2 + d^2)/k, so |d| <= 0.3 c_c
        # keeps that sum <= 2.18 h_i: with CFL <= 0.45 the update stays positive (Audusse et al. 2004).
        d = 0.125 * (s_plus - s_minus)
        d_max = 0.3 * c_c
        d = min(max(d, -d_max), d_max)
        h_right = (c_c + d) * (c_c + d) / k_g
        h_left = (c_c - d) * (c_c - d) / k_g
        face_h_right[i] = h_c if first else h_right
        face_h_left[i] = h_c if first else h_left
        face_u_right[i] = u_c if first else u_c + 0.25 * (s_plus + s_minus)
        face_u_left[i] = u_c if first else u_c - 0.25 * (s_plus + s_minus)
        face_b_right[i] = b_c if first else b_c + 0.5 * s_b
        face_b_left[i] = b_c if first else b_c - 0.5 * s_b
        source[i] = 0.0 if first else -g_cos[i] * 0.5 * (h_left + h_right) * s_b


@njit(**NO_NRT)
def interface_fluxes(h, q, bed, g_cos_face, g_cos, shape_factor, k_active, k_passive, passive_thickness,
                     limiter, dry, work, lo, hi):
    """Fluxes through the interfaces of the computed cells lo..hi-1 (`_window`; NG..n-NG-1 is every interior cell),
    from i = lo-1/2 to hi-1/2; returns the largest wave speed.

    work[_W_FH, i] is the mass flux at i+1/2, work[_W_FQL, i] and work[_W_FQR, i] the momentum fluxes seen
    by the cells left and right of it (they differ by the hydrostatic-reconstruction corrections), and
    work[_W_SRC, i] the centred bed source of cell i (second order only).
    """
    face_h_left = work[_W_HFL]
    face_h_right = work[_W_HFR]
    face_u_left = work[_W_UFL]
    face_u_right = work[_W_UFR]
    face_b_left = work[_W_BFL]
    face_b_right = work[_W_BFR]
    flux_h = work[_W_FH]
    flux_ql = work[_W_FQL]
    flux_qr = work[_W_FQR]
    source = work[_W_SRC]
    press_l = work[_W_PQL]
    press_r = work[_W_PQR]
    adv_l = work[_W_AQL]
    adv_r = work[_W_AQR]
    speeds = work[_W_SPEED]
    _face_values(h, q, bed, g_cos, k_active, dry, lo, hi, limiter, face_h_left, face_h_right, face_u_left,
                 face_u_right, face_b_left, face_b_right, source)
    # the faces lo-1/2 .. hi-1/2, with their speeds into a row and its largest taken after the loop (a reduction
    # inside it would stop it from vectorising); unsigned indices: numba tests a signed index for a negative
    # (wrap-around) value at every access, which also stops it
    for k_face in range(hi - lo + 1):
        i = np.uint64(lo - 1 + k_face)
        j = np.uint64(lo + k_face)
        h_l = face_h_right[i]
        b_l = face_b_right[i]
        u_l = face_u_right[i]
        h_r = face_h_left[j]
        b_r = face_b_left[j]
        u_r = face_u_left[j]
        b_star = max(b_l, b_r)
        hs_l = max(0.0, h_l + b_l - b_star)
        hs_r = max(0.0, h_r + b_r - b_star)
        k = _earth_pressure(film_velocity(h[i], q[i], dry), film_velocity(h[j], q[j], dry), h[i], h[j],
                            k_active, k_passive, passive_thickness)
        gc = g_cos_face[i]
        s_left, s_right = hll_wave_speeds(hs_l, u_l, hs_r, u_r, k * gc, shape_factor)
        fh, fq, speeds[i] = hll_flux_of_speeds(hs_l, u_l, hs_r, u_r, k * gc, shape_factor, s_left, s_right)
        flux_h[i] = fh
        flux_ql[i] = fq + 0.5 * gc * (h_l * h_l - hs_l * hs_l)
        flux_qr[i] = fq + 0.5 * gc * (h_r * h_r - hs_r * hs_r)
        press_l[i] = 0.5 * k * gc * hs_l * hs_l + 0.5 * gc * (h_l * h_l - hs_l * hs_l)
        press_r[i] = 0.5 * k * gc * hs_r * hs_r + 0.5 * gc * (h_r * h_r - hs_r * hs_r)
        adv_l[i] = shape_factor * hs_l * u_l * u_l
        adv_r[i] = shape_factor * hs_r * u_r * u_r
    return largest_speed(speeds, lo - 1, hi)


@njit(inline="always", cache=True, error_model="numpy")
def _span(part, branch_free, a, b, wall_a, wall_b):
    """The indices [start, stop) that part 0 or 1 of `lock_interfaces`' per-face (per-cell) code visits of the faces
    (cells) a..b-1: all of them in part 0, none in part 1; after the branch-free loops (branch_free) only the first
    (part 0) and the last (part 1), where they are a wall's (wall_a, wall_b)."""
    if not branch_free:
        return (a, b) if part == 0 else (a, a)
    if part == 0:
        return (a, a + 1) if wall_a else (a, a)
    return (b - 1, b) if wall_b else (b, b)


@njit(inline="always", cache=True, error_model="numpy")
def _lock_face(h, bed, g_sin, g_cos_face, dx, law, params, dry, tracer, drive, locked, i, wall_left, wall_right):
    """`lock_interfaces`' driving drive[i] and static criterion locked[i] of interface i+1/2; wall_left / wall_right:
    the interface is the wall at the left / right end (which reacts to any push into it)."""
    h_face = 0.5 * (h[i] + h[i + 1])
    drive[i] = 0.5 * (g_sin[i] + g_sin[i + 1]) - g_cos_face[i] * (h[i + 1] + bed[i + 1] - h[i] - bed[i]) / dx
    if (h[i] <= dry and h[i + 1] <= dry) or h_face <= 0.0:
        locked[i] = 1.0  # nothing to hold but films, which do not move
        return
    if law == ORDER_PARAMETER:
        params[0] = op_law.mu_b(params, 0.5 * (tracer[i] + tracer[i + 1]), h_face)
    limit = static_stress(law, params, h_face, max(g_cos_face[i], 0.0)) / h_face
    if wall_left:
        ok = drive[i] <= limit
    elif wall_right:
        ok = drive[i] >= -limit
    else:
        ok = abs(drive[i]) <= limit
    locked[i] = 1.0 if ok else 0.0


@njit(inline="always", cache=True, error_model="numpy")
def _cell_still(h, q, g_cos_face, dt, law, params, dry, tracer, drive, still, hold, fresh_stage, i, wall_left,
                wall_right):
    """`lock_interfaces`' still[i] and hold[i] of cell i; wall_left / wall_right: the cell is next to the wall at
    the left / right end, which cancels any push into it."""
    hold[i] = 0.0
    if h[i] <= dry:
        still[i] = 1.0
        return
    at_rest = q[i] == 0.0
    if not at_rest and not fresh_stage:
        still[i] = 0.0
        return
    d_cell = 0.5 * (drive[i - 1] + drive[i])
    if wall_left and d_cell < 0.0:
        d_cell = 0.0
    if wall_right and d_cell > 0.0:
        d_cell = 0.0
    g_n = max(0.5 * (g_cos_face[i - 1] + g_cos_face[i]), 0.0)
    if law == ORDER_PARAMETER:
        params[0] = op_law.mu_b(params, tracer[i], h[i])
    if at_rest:
        still[i] = 1.0
    else:
        stress = basal_stress(law, params, h[i], abs(q[i]) / h[i], g_n)
        still[i] = 1.0 if abs(q[i] + dt * h[i] * d_cell) <= dt * stress else 0.0
    if still[i] != 0.0:
        hold[i] = 1.0 if abs(d_cell) * h[i] <= static_stress(law, params, h[i], g_n) else 0.0


@njit(**KERNEL)
def _coulomb_locks(h, q, bed, g_sin, g_cos_face, dx, dt, mu, dry, fresh_stage, drive, locked, still, hold, lo, hi):
    """`_lock_face` of the interfaces lo-1/2 .. hi-1/2 and `_cell_still` of the cells lo..hi-1 for Coulomb friction
    (coefficient mu: static and basal stress mu g_n h, friction/coulomb.py) away from walls, without branches
    (every case computed, one selected, with the same arithmetic), so that the loops vectorise; `lock_interfaces`
    applies the walls' rules at the end faces and cells after them. Arrays as arguments and unsigned indices, as
    in `_coulomb_cells`."""
    for k in range(hi - lo + 1):
        i = np.uint64(lo - 1 + k)
        ip = np.uint64(lo + k)
        h_l = h[i]
        h_r = h[ip]
        h_face = 0.5 * (h_l + h_r)
        d = 0.5 * (g_sin[i] + g_sin[ip]) - g_cos_face[i] * (h_r + bed[ip] - h_l - bed[i]) / dx
        drive[i] = d
        idle = ((h_l <= dry) & (h_r <= dry)) | (h_face <= 0.0)
        limit = mu * max(g_cos_face[i], 0.0) * h_face / h_face
        locked[i] = 1.0 if idle | (abs(d) <= limit) else 0.0
    for k in range(hi - lo):
        i = np.uint64(lo + k)
        iw = np.uint64(lo + k - 1)
        h_c = h[i]
        q_c = q[i]
        is_dry = h_c <= dry
        d_cell = 0.5 * (drive[iw] + drive[i])
        g_n = max(0.5 * (g_cos_face[iw] + g_cos_face[i]), 0.0)
        stops = abs(q_c + dt * h_c * d_cell) <= dt * (mu * g_n * h_c)
        is_still = is_dry | (q_c == 0.0) | (fresh_stage & stops)
        still[i] = 1.0 if is_still else 0.0
        hold[i] = 1.0 if is_still & (not is_dry) & (abs(d_cell) * h_c <= mu * g_n * h_c) else 0.0


@njit(**NO_NRT)
def lock_interfaces(h, q, bed, g_sin, g_cos_face, dx, dt, law, params, dry, bc_left, bc_right, locked, drive,
                    still, criterion, fresh_stage, tracer, hold, lo, hi, branch_free):
    """Mark the interfaces across which friction holds the material (locked[i] is interface i+1/2), those of the
    computed cells lo..hi-1 (`_window`: the still flags of a boundary's ghosts are set where the window reaches it).

    The driving acceleration across an interface is D = g sin(theta) - g cos(theta) (eta_R - eta_L)/dx with
    eta = h + b. The static criterion holds there when |D| does not exceed the static stress per unit mass,
    tau_s(h_f)/h_f at the mean thickness h_f; for Coulomb this is |tan(theta) - (h + b)_x| <= tan(delta) on
    the discrete surface (physics.md section 1). A wall reacts to any push into it, so there only a pull away
    from the wall beyond the threshold breaks the criterion.

    A cell is *still* when it is at rest (q = 0 exactly, or a film thinner than the dry threshold), or when
    it would stop within this step: |q + dt h D_cell| <= dt tau_b(h, |u|), with D_cell the mean driving of
    its two interfaces (a wall cancels any push into it). The second case matters: without it, HLL's
    numerical momentum fluxes can keep a deposit at a small steady velocity with no net mass flux, and it
    never locks. It is tested only in a stage that starts afresh (`fresh_stage`: forward Euler, or the
    first Heun stage), where it is the projection's own stopping condition; the Heun corrector combines
    with the old momentum and so only counts cells that are at rest. An interface is locked when the static
    criterion holds and both its cells are still.

    `hold` marks the still cells that friction holds as a whole: |D_cell| h <= tau_s(h), D_cell the mean
    driving of the cell's two interfaces (a wall cancels any push into it).

    With the order-parameter law, `tracer` holds the cells' A, and params[0] is set to mu_b(A, h) before each
    call of the law: at an interface from the mean A of its two cells and the face thickness.

    branch_free (Coulomb friction only): the faces and cells away from walls through `_coulomb_locks`, the same
    bits as the per-face and per-cell code (`_lock_face`, `_cell_still`) that takes the others.
    """
    n = h.shape[0]
    if branch_free:
        # branch-free loops over the faces and cells (`_coulomb_locks`); the per-face and per-cell code below then
        # takes only the walls' end faces and cells, with the walls' own rules
        _coulomb_locks(h, q, bed, g_sin, g_cos_face, dx, dt, params[0], dry, fresh_stage, drive, locked, still,
                       hold, lo, hi)
    wall_left = lo == NG and bc_left == BC_WALL
    wall_right = hi == n - NG and bc_right == BC_WALL
    # (one call site of each per-face and per-cell function, for the compile time: both parts of `_span` run it)
    for part in range(2):
        a, b = _span(part, branch_free, lo - 1, hi, wall_left, wall_right)
        for i in range(a, b):
            _lock_face(h, bed, g_sin, g_cos_face, dx, law, params, dry, tracer, drive, locked, i,
                       i == NG - 1 and bc_left == BC_WALL, i == n - NG - 1 and bc_right == BC_WALL)
    for k in range(hi - lo + 1):
        face = np.uint64(lo - 1 + k)  # unsigned: no wrap-around test per access, the loop vectorises
        criterion[face] = locked[face]
    for part in range(2):
        a, b = _span(part, branch_free, lo, hi, wall_left, wall_right)
        for i in range(a, b):
            _cell_still(h, q, g_cos_face, dt, law, params, dry, tracer, drive, still, hold, fresh_stage, i,
                        i == NG and bc_left == BC_WALL, i == n - NG - 1 and bc_right == BC_WALL)
    # the dry cells just outside the window, as the whole chute would flag them (their rows hold older values)
    for i in (lo - 1, hi):
        if NG <= i < n - NG:
            still[i] = 1.0
            hold[i] = 0.0
    # (a window that reaches a boundary holds at least NG cells, and periodic edges compute every cell: `_window`)
    for k in range(NG):
        if lo == NG:
            if bc_left == BC_PERIODIC:
                still[NG - 1 - k] = still[n - NG - 1 - k]
            elif bc_left == BC_INFLOW:
                still[NG - 1 - k] = 1.0 if q[NG - 1 - k] == 0.0 else 0.0
            else:
                still[NG - 1 - k] = still[NG + k]
        if hi == n - NG:
            if bc_right == BC_PERIODIC:
                still[n - NG + k] = still[NG + k]
            elif bc_right == BC_INFLOW:
                still[n - NG + k] = 1.0 if q[n - NG + k] == 0.0 else 0.0
            else:
                still[n - NG + k] = still[n - NG - 1 - k]
    for k in range(hi - lo + 1):
        face = np.uint64(lo - 1 + k)
        right = np.uint64(lo + k)
        locked[face] = 0.0 if (still[face] == 0.0) | (still[right] == 0.0) else locked[face]


@njit(inline="always", cache=True, error_model="numpy")
def _coulomb_projection(q_tilde, tau, mu, g_n, h_source, at_rest):
    """(q, iterate): `friction_projection.project_momentum` for Coulomb friction (static and basal stress
    mu g_n h, friction/coulomb.py) without branches, with its arithmetic: q = 0 where the impulse stops the cell
    (tau tau_b >= |q~|, or |q~| <= tau tau_b for a cell at rest), else the first regula falsi step from [0, |q~|]
    with the sign of q~. iterate: project_momentum would take more steps (|f| > 1e-14 |q~| after the first, as
    with a non-finite q~), and q may not be its result. For Coulomb the first step is the root in exact
    arithmetic and |f| stays within a few ulps of |q~| in floating point, so this is a safety net: the tests
    (tests/test_core_paths.py) and the shipped 1D scenes never reach it with finite values. With a NaN thickness
    or stress q is NaN, as project_momentum's may be with other bits; such a stage is rejected anyway (bad)."""
    target = abs(q_tilde)
    stress = mu * g_n * h_source
    f_low = tau * stress - target
    f_high = tau * stress
    low = 0.0
    s = (low * f_high - target * f_low) / (f_high - f_low)
    f_mid = s + tau * stress - target
    s = target if f_high <= 0.0 else s
    stopped = (at_rest & (target <= tau * stress)) | (f_low >= 0.0)
    q_new = 0.0 if stopped else (-s if q_tilde < 0.0 else s)
    q_new = q_tilde if h_source <= 0.0 else q_new
    q_new = 0.0 if q_tilde == 0.0 else q_new
    iterate = (q_tilde != 0.0) & (h_source > 0.0) & (not stopped) & (f_high > 0.0) & (not (abs(f_mid) <= 1e-14
                                                                                           * target))
    return q_new, iterate


@njit(**KERNEL)
def _coulomb_cells(h_a, q_a, h_b, q_b, w_a, w_b, dt, dx, g_sin, g_cos, curvature, mu, dry, source_level, flux_h,
                   flux_ql, flux_qr, source, locked, h_out, q_out, general, lo, hi):
    """`stage_update`'s cells lo..hi-1 for Coulomb friction (coefficient mu) without viscosity, without branches
    (every case computed, one selected, with the same arithmetic), so that the loop vectorises: the stage's
    (h, q)_out, and general[i] = 1.0 where `project_momentum` would take more than one step of its root finder
    (|f| > 1e-14 |q~| after the first: `_coulomb_projection`), which `stage_update` then computes on its general
    path (0.0 elsewhere); returns their number (stage_update skips its general loop without them). For Coulomb
    the stress tau_b = mu g_n h does not depend on the speed, so the projection
    is q = 0 where the impulse stops the cell (tau tau_b >= |q~|, or |q~| <= tau tau_b for a cell at rest) and
    else the first regula falsi step from [0, |q~|], which is exact up to rounding. Output rows and all inputs
    are arguments (rows taken from the work array inside the loop's function stopped it from vectorising);
    unsigned indices: numba tests a signed index for a negative (wrap-around) value at every access, which also
    stops it."""
    ratio = dt / dx
    tau = w_b * dt
    left = 0
    for k in range(hi - lo):
        i = np.uint64(lo + k)
        iw = np.uint64(lo + k - 1)
        lock_w = locked[iw] != 0.0
        lock_e = locked[i] != 0.0
        f_left = 0.0 if lock_w else flux_h[iw]
        f_right = 0.0 if lock_e else flux_h[i]
        hb = h_b[i]
        qb = q_b[i]
        h_stage = hb - ratio * (f_right - f_left)
        scale = hb + ratio * (abs(f_right) + abs(f_left))
        h_stage = 0.0 if (h_stage < 0.0) & (h_stage > -1e-12 * scale) else h_stage
        h_new = w_a * h_a[i] + w_b * h_stage
        h_source = hb + source_level * (h_stage - hb)
        held = lock_w & lock_e
        at_rest = held | (qb == 0.0)
        flowing = qb - ratio * (flux_ql[i] - flux_qr[iw]) + dt * (g_sin[i] * h_source + source[i] / dx)
        momentum = 0.0 if held else flowing
        q_tilde = w_a * q_a[i] + w_b * momentum
        u_b = film_velocity(hb, qb, dry)
        g_n = g_cos[i] + curvature[i] * u_b * u_b
        g_n = 0.0 if g_n < 0.0 else g_n
        q_new, iterate = _coulomb_projection(q_tilde, tau, mu, g_n, h_source, at_rest)
        h_out[i] = h_new
        q_out[i] = 0.0 if h_new <= dry else q_new  # films thinner than the dry threshold carry no momentum
        general[i] = 1.0 if iterate else 0.0
        left += np.int64(iterate)
    return left


@njit(**KERNEL)
def _held_fluxes(flux_h, flux_ql, flux_qr, press_l, press_r, adv_l, adv_r, locked, still, criterion, hold, drive,
                 q_b, fresh_stage, lo, hi):
    """The fluxes of the unlocked interfaces lo-1/2 .. hi-1/2 next to still material (`stage_update`'s comment
    above its call): between two still cells in a fresh stage, no mass against the driving (each side its own
    pressure); into a still cell that friction holds (the criterion holds, or it is held as a whole), the upwind
    flux of the moving side. Without branches (each case computed, one selected, with the same arithmetic), so that
    the loop vectorises; arrays as arguments and unsigned indices, as in `_coulomb_cells`."""
    for k in range(hi - lo + 1):
        i = np.uint64(lo - 1 + k)
        ip = np.uint64(lo + k)
        open_ = locked[i] == 0.0
        still_l = still[i] != 0.0
        still_r = still[ip] != 0.0
        f_h = flux_h[i]
        both = open_ & still_l & still_r & fresh_stage
        cut = both & (drive[i] * f_h < 0.0)
        into_right = open_ & (not both) & still_r & (not still_l) & ((criterion[i] != 0.0) | (hold[ip] != 0.0))
        into_left = open_ & (not both) & still_l & (not still_r) & ((criterion[i] != 0.0) | (hold[i] != 0.0))
        f_right = max(q_b[i], 0.0)
        f_left = min(q_b[ip], 0.0)
        flux_h[i] = 0.0 if cut else (f_right if into_right else (f_left if into_left else f_h))
        flux_ql[i] = press_l[i] if cut else (press_l[i] + (adv_l[i] if f_right > 0.0 else 0.0) if into_right
                                            else flux_ql[i])
        flux_qr[i] = press_r[i] if cut else (press_r[i] + (adv_r[i] if f_left < 0.0 else 0.0) if into_left
                                            else flux_qr[i])


@njit(**NO_NRT)
def stage_update(h_a, q_a, h_b, q_b, w_a, w_b, dt, dx, bed, g_sin, g_cos, g_cos_face, curvature, law, params,
                 dry, source_level, bc_left, bc_right, work, h_out, q_out, lo, hi):
    """One stage  U_out = w_a U_a + w_b (U_b + dt L(U_b))  with the implicit friction step, on the computed cells
    lo..hi-1 (`_window`).

    Gravity and friction act on the same thickness h_s = h_b + source_level (h_stage - h_b): the stage's
    updated thickness (source_level = 1) or its starting one (0). Uses the fluxes of `interface_fluxes(U_b)`
    in `work`. No mass crosses a locked interface
    (`lock_interfaces`), and a cell at rest whose two interfaces are locked is held: it keeps q = 0.
    Returns the number of cells whose new thickness is negative beyond round-off, plus 10^9 for each
    non-finite value.
    """
    flux_h = work[_W_FH]
    flux_ql = work[_W_FQL]
    flux_qr = work[_W_FQR]
    source = work[_W_SRC]
    locked = work[_W_LOCK]
    ratio = dt / dx
    tracer = work[_W_TB]
    # Coulomb friction takes the branch-free loops of `_coulomb_locks` and `_coulomb_cells` (`set_general_paths`)
    branch_free = law == COULOMB and work[_W_FLAG, 2] == 0.0
    lock_interfaces(h_b, q_b, bed, g_sin, g_cos_face, dx, dt, law, params, dry, bc_left, bc_right, locked,
                    work[_W_DRV], work[_W_STILL], work[_W_OK], w_a == 0.0, tracer, work[_W_HOLD], lo, hi,
                    branch_free)
    # Flow into material that friction holds. Across an interface where one side is still and the other moves,
    # and friction holds the still side (the static criterion holds at the interface, or the still cell is
    # held as a whole: |D_cell| h <= tau_s, `hold`), the flux is the upwind flux of the moving side alone:
    # mass h u and momentum chi h u^2 + pressure where it moves towards the held side, pressure only (and no
    # mass) where it moves away. Mass enters the held material and none leaves it. HLL's numerical diffusion
    # would otherwise push mass back out of the thicker, held side as fast as the moving side brings it
    # (cell pairs of a first-order deposit settle at q = a (h_R - h_L)/2 with zero mass flux, the friction
    # exactly balancing the driving, and never stop), and the held side's pressure would push a film with
    # no mass exchange to an unbounded velocity.
    # Across an unlocked interface between two still cells, mass starts to move only the way the driving D
    # points (fresh stages): HLL's diffusion alone spreads the upslope face of a deposit uphill against
    # gravity, and the shed film slides back and hits it again, for ever. Where it is cut, no mass crosses,
    # and each side sees only its own pressure.
    still = work[_W_STILL]
    criterion = work[_W_OK]
    hold = work[_W_HOLD]
    drive = work[_W_DRV]
    _held_fluxes(flux_h, flux_ql, flux_qr, work[_W_PQL], work[_W_PQR], work[_W_AQL], work[_W_AQR], locked, still,
                 criterion, hold, drive, q_b, w_a == 0.0, lo, hi)
    bad = 0
    carry = law == ORDER_PARAMETER
    if carry:
        # h A is advected conservatively with the mass fluxes of this stage (locked interfaces carry none),
        # upwind: the donor cell's A on the side the mass comes from. Output: h A of the stage in h_a's row.
        tracer_a = work[_W_TA]
        ha_out = work[_W_TH1] if w_a == 0.0 else work[_W_TH2]
        for i in range(lo, hi):
            f_left = 0.0 if locked[i - 1] != 0.0 else flux_h[i - 1]
            f_right = 0.0 if locked[i] != 0.0 else flux_h[i]
            a_left = tracer[i - 1] if f_left > 0.0 else tracer[i]
            a_right = tracer[i] if f_right > 0.0 else tracer[i + 1]
            ha_stage = h_b[i] * tracer[i] - ratio * (f_right * a_right - f_left * a_left)
            ha_out[i] = w_a * h_a[i] * tracer_a[i] + w_b * ha_stage
    viscous = work[_W_FLAG, 0] != 0.0
    q_pred = work[_W_QT]
    h_pred = work[_W_HT]
    # Coulomb without viscosity: the branch-free loop of `_coulomb_cells` gives every cell but those whose friction
    # projection takes more than one step of the root finder (general[i] = 1), which the loop below computes
    common = branch_free and not viscous
    general = work[_W_GENERAL]
    end = hi
    if common and _coulomb_cells(h_a, q_a, h_b, q_b, w_a, w_b, dt, dx, g_sin, g_cos, curvature, params[0], dry,
                                 source_level, flux_h, flux_ql, flux_qr, source, locked, h_out, q_out, general, lo,
                                 hi) == 0:
        end = lo  # no cell left to the general code: its loop is skipped
    for i in range(lo, end):
        if common and general[i] == 0.0:
            continue
        f_left = 0.0 if locked[i - 1] != 0.0 else flux_h[i - 1]
        f_right = 0.0 if locked[i] != 0.0 else flux_h[i]
        h_stage = h_b[i] - ratio * (f_right - f_left)
        if h_stage < 0.0:
            scale = h_b[i] + ratio * (abs(f_right) + abs(f_left))
            if h_stage > -1e-12 * scale:
                h_stage = 0.0
        h_new = w_a * h_a[i] + w_b * h_stage
        h_source = h_b[i] + source_level * (h_stage - h_b[i])
        held = locked[i - 1] != 0.0 and locked[i] != 0.0
        at_rest = held or q_b[i] == 0.0
        if held:
            momentum = 0.0
        else:
            momentum = q_b[i] - ratio * (flux_ql[i] - flux_qr[i - 1]) + dt * (g_sin[i] * h_source + source[i] / dx)
        q_tilde = w_a * q_a[i] + w_b * momentum
        if viscous:
            # the viscous solve needs every cell's prediction first; friction follows in `_finish_viscous`
            q_pred[i] = q_tilde
            h_pred[i] = h_source
            h_out[i] = h_new
            continue
        u_b = film_velocity(h_b[i], q_b[i], dry)
        g_n = g_cos[i] + curvature[i] * u_b * u_b
        if g_n < 0.0:
            g_n = 0.0
        if carry:
            params[0] = op_law.mu_b(params, tracer[i], h_source)
        q_new = project_momentum(law, params, q_tilde, w_b * dt, h_source, h_new, g_n, at_rest)
        if h_new <= dry:
            q_new = 0.0  # films thinner than the dry threshold carry no momentum
        h_out[i] = h_new
        q_out[i] = q_new
    if not viscous:
        for k in range(hi - lo):
            i = np.uint64(lo + k)  # unsigned, and no branch: the loop vectorises
            finite = is_finite(h_out[i]) & is_finite(q_out[i])
            bad += 1000000000 if not finite else (1 if h_out[i] < 0.0 else 0)
    if viscous:
        viscous_momentum(h_out, q_pred, work[_W_NU], locked, w_b * dt, dx, dry, bc_left, bc_right,
                         work[_W_AF], work[_W_CP], work[_W_DP], work[_W_VU], work[_W_VZ])
        bad = _finish_viscous(h_b, q_b, w_b, dt, g_cos, curvature, law, params, dry, locked, q_pred, h_pred,
                              h_out, q_out, tracer)
    return bad


@njit(**NO_NRT)
def _finish_viscous(h_b, q_b, w_b, dt, g_cos, curvature, law, params, dry, locked, q_pred, h_pred, h_out,
                    q_out, tracer):
    """The friction projection of `stage_update` after the viscous solve (the same steps as its fused loop)."""
    bad = 0
    for i in range(NG, h_b.shape[0] - NG):
        h_new = h_out[i]
        at_rest = q_b[i] == 0.0 or (locked[i - 1] != 0.0 and locked[i] != 0.0)
        u_b = film_velocity(h_b[i], q_b[i], dry)
        g_n = g_cos[i] + curvature[i] * u_b * u_b
        if g_n < 0.0:
            g_n = 0.0
        if law == ORDER_PARAMETER:
            params[0] = op_law.mu_b(params, tracer[i], h_pred[i])
        q_new = project_momentum(law, params, q_pred[i], w_b * dt, h_pred[i], h_new, g_n, at_rest)
        if h_new <= dry:
            q_new = 0.0  # films thinner than the dry threshold carry no momentum
        q_out[i] = q_new
        if not (is_finite(h_new) and is_finite(q_new)):
            bad += 1000000000
        elif h_new < 0.0:
            bad += 1
    return bad


@njit(**KERNEL)
def _accept_cells(h, q, h_new, q_new, h_max, speed_max, dry, lo, hi):
    """The accepted step's state (h, q) = (h, q)_new on the cells lo..hi-1, and the peaks h_max and speed_max
    (|u| of `film_velocity`), without branches (vectorised; unsigned indices, as in `_coulomb_cells`)."""
    for k in range(hi - lo):
        i = np.uint64(lo + k)
        h_i = h_new[i]
        q_i = q_new[i]
        h[i] = h_i
        q[i] = q_i
        h_max[i] = h_i if h_i > h_max[i] else h_max[i]
        speed = abs(film_velocity(h_i, q_i, dry))
        speed_max[i] = speed if speed > speed_max[i] else speed_max[i]


# dry cells kept on each side of the wet cells in the computed window (`_window`): a face between two dry cells
# carries no flux whatever the step, so the wet cells spread by at most one cell per stage, two per step, and the
# outer cell stays dry with the face values of a dry cell (two cells pass tests/test_core_paths.py, one does not)
WINDOW_HALO = 3


@njit(**NO_NRT)
def _wet_extent(h, q, lo, hi):
    """(first, last): the first and last of the cells lo..hi-1 with h != 0 or q != 0, or (-1, -1)."""
    first = -1
    for i in range(lo, hi):
        if h[i] != 0.0 or q[i] != 0.0:
            first = i
            break
    if first < 0:
        return -1, -1
    last = first
    for i in range(hi - 1, first, -1):
        if h[i] != 0.0 or q[i] != 0.0:
            last = i
            break
    return first, last


@njit(**NO_NRT)
def _window(first, last, n, full, inflow_left, inflow_right):
    """(lo, hi): the cells a step computes, lo..hi-1 of the interior NG..n-NG-1, for a state whose cells other
    than first..last are dry (h = 0, q = 0 exactly; first = -1 when every cell is): the wet cells and WINDOW_HALO
    dry cells on each side. Every other cell would keep h = 0 and q = 0 bit for bit, with no flux across its
    faces and no wave speed, so the step costs nothing there (issue 8: dry cells cost nothing). The window reaches
    a boundary when it comes within 2 NG cells of it and at an inflow boundary (whose ghosts may become wet
    within the step); it holds at least 2 NG cells, so that the ghosts' still flags copy computed cells; `full`
    (periodic edges, the order-parameter law's A, which relaxes in dry cells too, viscosity's implicit solve)
    computes every interior cell."""
    if full or (first < 0 and inflow_left and inflow_right):
        return NG, n - NG
    if first < 0:  # nothing wet: 2 NG cells at an inflow edge, or at the left
        if inflow_right:
            return max(n - 3 * NG, NG), n - NG
        return NG, min(3 * NG, n - NG)
    lo = max(first - WINDOW_HALO, NG)
    hi = min(last + 1 + WINDOW_HALO, n - NG)
    if inflow_left or lo < 3 * NG:
        lo = NG
    if inflow_right or hi > n - 3 * NG:
        hi = n - NG
    return lo, hi


@njit(cache=True, error_model="numpy")
def advance(h, q, bed, g_sin, g_cos, g_cos_face, curvature, dx, time, t_stop, max_steps,
            order, limiter, cfl, dry, source_level, shape_factor, k_active, k_passive, passive_thickness, law,
            params, bc_left, bc_right, series_left, mode_left, series_right, mode_right,
            h_max, speed_max, budget, work, dt_inflow):
    """Advance (h, q) in place from `time` towards `t_stop`, at most `max_steps` steps.

    The step never exceeds `dt_inflow`, the shortest interval of an inflow time series (inf without one),
    so that a ramped inflow into a dry chute is followed and not stepped over.

    The CFL-adaptive step dt = cfl dx / max wave speed is cut so that the run lands exactly on t_stop.
    h_max and speed_max are updated after every accepted step; budget[0] accumulates the mass that
    entered through the left boundary and budget[1] the mass that left through the right one.
    Each step computes the window of `_window` around the wet cells (every cell with periodic edges, the
    order-parameter law or viscosity).
    Returns (time, steps taken, status, last dt).
    """
    n = h.shape[0]
    h1 = work[_W_H1]
    q1 = work[_W_Q1]
    h2 = work[_W_H2]
    q2 = work[_W_Q2]
    flux_h = work[_W_FH]
    locked = work[_W_LOCK]
    steps = 0
    dt = 0.0
    pressure_ghost = k_active
    carry = law == ORDER_PARAMETER
    tracer = work[_W_TA]
    tracer_b = work[_W_TB]
    if carry:
        fill_tracer_ghosts(tracer, bc_left, bc_right, params[op_law.P_INFLOW])
    full = (carry or work[_W_FLAG, 0] != 0.0 or work[_W_FLAG, 1] != 0.0 or bc_left == BC_PERIODIC
            or bc_right == BC_PERIODIC)
    wet_first, wet_last = _wet_extent(h, q, NG, n - NG)
    while time < t_stop:
        if steps >= max_steps:
            return time, steps, STATUS_STEP_LIMIT, dt
        fill_ghosts(h, q, bc_left, bc_right, series_left, mode_left, series_right, mode_right,
                    time, g_cos, pressure_ghost, dry)
        lo, hi = _window(wet_first, wet_last, n, full, bc_left == BC_INFLOW, bc_right == BC_INFLOW)
        speed = interface_fluxes(h, q, bed, g_cos_face, g_cos, shape_factor, k_active, k_passive,
                                 passive_thickness, limiter if order == 2 else LIMITER_NONE, dry, work, lo, hi)
        if speed > 0.0:
            dt = cfl * dx / speed
        else:
            dt = t_stop - time  # nothing moves (all dry): one step, unless an inflow series says otherwise
        if dt > dt_inflow:
            dt = dt_inflow
        last = False
        if time + dt >= t_stop:
            dt = t_stop - time
            last = True
        elif time + 2.0 * dt > t_stop:
            dt = 0.5 * (t_stop - time)  # two equal steps to t_stop rather than a full one and a sliver
        status = STATUS_OK
        for attempt in range(12):
            if attempt > 0:
                fill_ghosts(h, q, bc_left, bc_right, series_left, mode_left, series_right, mode_right,
                            time, g_cos, pressure_ghost, dry)
                interface_fluxes(h, q, bed, g_cos_face, g_cos, shape_factor, k_active, k_passive,
                                 passive_thickness, limiter if order == 2 else LIMITER_NONE, dry, work, lo, hi)
            weight = 1.0 if order == 1 else 0.5
            if carry:
                for i in range(n):
                    tracer_b[i] = tracer[i]
            bad = stage_update(h, q, h, q, 0.0, 1.0, dt, dx, bed, g_sin, g_cos, g_cos_face, curvature, law,
                               params, dry, source_level, bc_left, bc_right, work, h1, q1, lo, hi)
            # (outside the window no mass crosses a boundary face: its cells are dry)
            open_in = lo == NG
            open_out = hi == n - NG
            flow_in = weight * (0.0 if not open_in or locked[NG - 1] != 0.0 else flux_h[NG - 1])
            flow_out = weight * (0.0 if not open_out or locked[n - NG - 1] != 0.0 else flux_h[n - NG - 1])
            if bad == 0 and order == 2:
                # the second stage reads the first stage's state two cells beyond the window: dry, as the whole
                # step would have computed it (the stage rows hold older values there)
                for i in range(max(lo - 2, NG), lo):
                    h1[i] = 0.0
                    q1[i] = 0.0
                for i in range(hi, min(hi + 2, n - NG)):
                    h1[i] = 0.0
                    q1[i] = 0.0
                fill_ghosts(h1, q1, bc_left, bc_right, series_left, mode_left, series_right, mode_right,
                            time + dt, g_cos, pressure_ghost, dry)
                if carry:
                    tracer_from_mass(h1, work[_W_TH1], tracer, h, tracer_b, dry)
                    fill_tracer_ghosts(tracer_b, bc_left, bc_right, params[op_law.P_INFLOW])
                interface_fluxes(h1, q1, bed, g_cos_face, g_cos, shape_factor, k_active, k_passive,
                                 passive_thickness, limiter, dry, work, lo, hi)
                bad = stage_update(h, q, h1, q1, 0.5, 0.5, dt, dx, bed, g_sin, g_cos, g_cos_face, curvature,
                                   law, params, dry, source_level, bc_left, bc_right, work, h2, q2, lo, hi)
                flow_in += 0.5 * (0.0 if not open_in or locked[NG - 1] != 0.0 else flux_h[NG - 1])
                flow_out += 0.5 * (0.0 if not open_out or locked[n - NG - 1] != 0.0 else flux_h[n - NG - 1])
            if bad == 0:
                status = STATUS_OK
                break
            if bad >= 1000000000:
                status = STATUS_NONFINITE
            else:
                status = STATUS_NEGATIVE
            dt *= 0.5
            last = False
        if status != STATUS_OK:
            return time, steps, status, dt
        h_new = h1 if order == 1 else h2
        q_new = q1 if order == 1 else q2
        if carry:
            # A = (h A)/h of the new state (unchanged where no mass moved), then the Ginzburg-Landau relaxation
            # over dt with delta from the new state's driving stress ratio
            tracer_from_mass(h_new, work[_W_TH1] if order == 1 else work[_W_TH2], tracer, h, tracer, dry)
            fill_ghosts(h_new, q_new, bc_left, bc_right, series_left, mode_left, series_right, mode_right,
                        time + dt, g_cos, pressure_ghost, dry)
            relax_tracer(h_new, bed, g_sin, g_cos, g_cos_face, dx, dt, params, dry, tracer)
            fill_tracer_ghosts(tracer, bc_left, bc_right, params[op_law.P_INFLOW])
        _accept_cells(h, q, h_new, q_new, h_max, speed_max, dry, lo, hi)
        if steps == 0:
            # the whole chute's first step writes q = +0.0 into every dry cell (a momentum of -0.0 from a caller
            # becomes +0.0): so does the window's, outside it (the cells it computes are its outputs anyway)
            for i in range(NG, n - NG):
                if (i < lo or i >= hi) and q[i] == 0.0:
                    q[i] = 0.0
        wet_first, wet_last = _wet_extent(h, q, lo, hi)
        budget[0] += dt * flow_in
        budget[1] += dt * flow_out
        steps += 1
        if last:
            time = t_stop
        else:
            time += dt
    return time, steps, STATUS_OK, dt


@njit(cache=True, error_model="numpy")
def fill_tracer_ghosts(tracer, bc_left, bc_right, inflow_value):
    """Ghost values of a cell tracer (A): periodic wraps, an inflow carries `inflow_value`, a wall or an
    outflow mirrors the interior (zero gradient)."""
    n = tracer.shape[0]
    first = NG
    last = n - NG - 1
    for k in range(NG):
        g = NG - 1 - k
        if bc_left == BC_PERIODIC:
            tracer[g] = tracer[last - k]
        elif bc_left == BC_INFLOW:
            tracer[g] = inflow_value
        else:
            tracer[g] = tracer[first + k]
        g = last + 1 + k
        if bc_right == BC_PERIODIC:
            tracer[g] = tracer[first + k]
        elif bc_right == BC_INFLOW:
            tracer[g] = inflow_value
        else:
            tracer[g] = tracer[last - k]


@njit(cache=True, error_model="numpy")
def tracer_from_mass(h_new, ha_new, tracer_old, h_old, out, dry):
    """out = (h A)/h on the interior (0 in films), clipped at 0; a cell whose h and h A did not change keeps
    its A bit for bit (no round-off drift of a layer at rest). `out` may be `tracer_old`."""
    for i in range(NG, h_new.shape[0] - NG):
        if h_new[i] <= dry:
            out[i] = 0.0
        elif h_new[i] == h_old[i] and ha_new[i] == h_old[i] * tracer_old[i]:
            out[i] = tracer_old[i]
        else:
            a = ha_new[i] / h_new[i]
            out[i] = a if a > 0.0 else 0.0


@njit(cache=True, error_model="numpy")
def relax_tracer(h, bed, g_sin, g_cos, g_cos_face, dx, dt, params, dry, tracer):
    """One linearly implicit step of the order parameter's Ginzburg-Landau relaxation (friction/order_parameter
    .relax) in every interior cell, with mu_drive = |D| / (g cos(theta)) and D the mean of the driving
    accelerations g sin(theta) - g cos(theta) (eta_R - eta_L)/dx of the cell's two interfaces (ghosts filled)."""
    n = h.shape[0]
    for i in range(NG, n - NG):
        if h[i] <= dry:
            tracer[i] = 0.0
            continue
        d_left = 0.5 * (g_sin[i - 1] + g_sin[i]) - g_cos_face[i - 1] * (h[i] + bed[i] - h[i - 1] - bed[i - 1]) / dx
        d_right = 0.5 * (g_sin[i] + g_sin[i + 1]) - g_cos_face[i] * (h[i + 1] + bed[i + 1] - h[i] - bed[i]) / dx
        g_n = g_cos[i]
        mu_drive = abs(0.5 * (d_left + d_right)) / g_n if g_n > 0.0 else 1e300
        tracer[i] = op_law.relax(params, tracer[i], h[i], mu_drive, dt)


def new_work(n_total: int) -> np.ndarray:
    """Workspace for `advance` (allocated once per run); viscosity is off until `set_viscosity`."""
    return np.zeros((WORK_ROWS, n_total))


def set_viscosity(work: np.ndarray, nu: np.ndarray) -> None:
    """Store the depth-averaged viscosity nu (m^1.5/s per cell, ghosts included) in the workspace and set the
    run-time flag: the viscous term is on iff some nu > 0."""
    nu = np.asarray(nu, dtype=float)
    if nu.shape != work[_W_NU].shape:
        raise ValueError(f"nu has shape {nu.shape}; expected {work[_W_NU].shape}")
    if not np.all(np.isfinite(nu)) or np.any(nu < 0):
        raise ValueError("nu must be finite and >= 0")
    work[_W_NU] = nu
    work[_W_FLAG, 0] = 1.0 if np.any(nu > 0) else 0.0


def set_every_cell(work: np.ndarray, on: bool) -> None:
    """Make `advance` compute every interior cell in each step (on) instead of the window around the wet cells
    (`_window`, the default), which gives the same bits: a check of the window (tests/test_core_paths.py)."""
    work[_W_FLAG, 1] = 1.0 if on else 0.0


def set_general_paths(work: np.ndarray, on: bool) -> None:
    """Make `advance` take the general per-cell code of `lock_interfaces` and `stage_update` for Coulomb friction
    too (on) instead of their branch-free loops (`_coulomb_locks`, `_coulomb_cells`; the default), which give the
    same bits: a check of those loops (tests/test_core_paths.py, which also checks `_held_fluxes` against the
    per-face rule)."""
    work[_W_FLAG, 2] = 1.0 if on else 0.0
