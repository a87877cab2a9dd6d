"""Fused numba kernels of the 2D terrain-following Savage-Hutter solver on a raster (issue 5).

Formulation
-----------
The bed is a surface z = b(x, y) over a horizontal raster (x, y), with slope s = grad b, cos(theta)
c = (1 + |s|^2)^(-1/2), metric tensor G = I + s s^T (the first fundamental form of the surface in the
horizontal parameterisation) and inverse G^-1 = I - c^2 s s^T. The flow has the bed-normal thickness h
and the bed-tangent velocity V; U is the map-view (horizontal) projection of V, so V = (U, s.U) and the
speed along the bed is |V| = sqrt(U^T G U). The unknowns per horizontal cell are

    m = h / c          (volume per unit horizontal area: a bed-normal column of thickness h has
                        vertical extent h / c)
    P = m U            (horizontal projection of the tangent momentum, per unit horizontal area).

Mass is exactly   m_t + div(m U) = 0   (volume moves with its map-view velocity).

Momentum: a material point that stays on the bed z = b has z_dot = s.U and z_ddot = s.U_dot + U^T H U
(H = Hessian of b). With gravity -g e_z, a normal reaction N n (n = c (-s, 1)) and a tangent basal
traction, the vertical balance gives the normal acceleration

    N = c (g + U^T H U)                     (physics.md section 2: g cos(theta) + cos(theta) U^T H U)

and the horizontal acceleration -c N s. The depth-averaged pressure is the slope-aligned
p = 1/2 K g cos(theta) h^2 per unit bed length (physics.md section 1); its surface gradient, projected
to the map and divided by the area factor 1/c, is the divergence of the symmetric flux tensor
G^-1 Pi with Pi = p / c = 1/2 K g h^2 (exact on any plane, where s, c are constant). So

    P_t + div(chi P (x) U + G^-1 Pi) = -m c N s - (c/|V|) tau_b/rho (U / 1) ,
    tau_b / rho = basal stress per unit bed area (friction law, with g_n = N clipped at 0),

the friction acting along -V in the tangent plane. On a plane at any azimuth this system is the
slope-aligned 2D Savage-Hutter system written in map coordinates (x_fall = c xi, U_fall = c u): for a
flow along the fall line it is the 1D chute model of core/chute1d.py with dx_1D = dx_2D / c, exactly
(every flux, speed and source scales by c), which is the check of physics.md section 2 against the
GeoClaw-type horizontal form (whose gravity is 1/c^2 too large). The horizontal-projection momentum with
the constraint force -c N s is the form of Bouchut & Westdickenberg (2004, Commun. Math. Sci. 2:359,
"small curvature" model: bed-normal thickness, tangent velocity written in an arbitrary coordinate
system, normal stress with the curvature term) and of Mangeney-Castelnau et al. (2003, JGR 108(B11):2527,
SHALTOP: h normal to the bed, friction on g cos(theta) + curvature); the metric factors above are
derived here from the constraint and checked by the inclined-plane tests (tests/test_raster2d_plane.py).
Neglected, as in those models: O(h |H|) corrections to the pressure and the variation of G^-1 inside a
cell (the flux tensor uses the face-mean slope, so on curved beds grad.(G^-1) Pi appears at O(h^2 |H|)).
Earth pressure: a constant K (the active/passive switch of 1D is not defined here).

Discretisation
--------------
- Finite volumes on the raster, one cell per grid node, two ghost cells per side. Per face direction a
  1D Riemann problem in (m, P_n, P_t): its (m, P_n) block is the 1D system with pressure coefficient
  k_f = a_nn K g c_f^2 (a = G^-1 at the face, from the face-mean slope), solved with the arithmetic of
  core.riemann.hll_flux (`_flux_select`: the same HLL with Davis and dry-front speeds as 1D); the transverse
  momentum is upwinded with the mass flux (its wave is the contact, u_n) and carries the off-diagonal pressure
  a_nt Pi (central).
- The topography enters only through the cell metric (s, c, H): there is no bed offset left to
  reconstruct, so the hydrostatic reconstruction of 1D reduces to the identity. The equilibria that
  matter (a uniform sliding layer on a plane, material held by friction) are preserved exactly:
  the first because every term is uniform, the second by the locked faces below.
- Second order: MUSCL per direction on the Riemann invariants u_n -+ 2 sqrt(k m) (with |dc| <= 0.3 c,
  as in 1D) and on u_t; first order next to dry or closed cells; Heun's SSP-RK2. The limiter is a
  run-time integer (core.reconstruction).
- Sources: gravity/constraint -dt m_s c N s on the stage's updated (or starting) thickness m_s, the same
  choice as 1D (with curvature mode 1, the default, U^T H U enters only the normal stress N of the
  friction, as physics.md section 2 prescribes, and the constraint force is -c^2 g s; mode 2 also puts
  it into the constraint force -c N s, which keeps |V| through slope changes in the continuum but
  injects energy on rough DEMs, where the cell Hessian does not match the slope change a cell transit
  sees: avaKot then blows up), the slope break (par[P_TURN], the default: the momentum a mass flux carries
  into a cell of another slope keeps its bed-tangent speed, `_turn_inflow`), then the implicit friction
  projection on the tangent speed (core.friction_projection):
  |V| <- root of s + dt tau_b(h, s/h) = |V~| with h |V| the tangent momentum per bed area, U scaled by
  the same factor. A flow stops exactly, never reverses, and a stopped cell stays stopped.
- Locked faces and held material (as core/chute1d.lock_interfaces; `hold_and_update`, after the step is known):
  each cell is MOVING, STILL (at rest, P = 0 exactly, or dry, or closed) or HELD (the stage's friction
  projection stops it, or keeps it at rest, with the stage's own fluxes: `_cell_still`; a wall takes any
  push into it). A face is locked when neither cell moves and the tangent driving acceleration across it,
  D = -c^2 g s - K g c G^-1 grad h (grad h: face difference normal, mean of the two centred differences
  transverse), measured in the bed metric |D| = sqrt(D^T G D), does not exceed the static stress per unit
  mass (a wall at or beside the face takes the push into it). No mass crosses a locked face, and a cell
  that does not move and whose four faces are locked ends the stage at rest: a Coulomb cone with slopes
  below delta stays bit-for-bit at rest. Where HLL's diffusion would send mass against the motion and the
  driving, the mass flux is the donor's upwind flux, and between cells that do not move no mass moves
  against the driving (`_hold_face`): without these a deposit keeps thin cells at a steady velocity with
  no net mass flux and never comes to rest.
- Resting material as a step in the bed (`_step_face`, in `hold_and_update` before the held test): a face between
  a cell and a neighbour at rest (P = 0 at the stage's start) that is at least as thick (thicker, if the cell
  is at rest too) is a reflecting wall for the cell, unless the cell's speed towards it could carry it up
  the difference (u_n^2 > 2 k_f (m_R - m_A)) or the face's criterion fails with the driving pointing out of
  the resting side. This is the hydrostatic reconstruction with the resting material as part of the bed:
  the cell feels its own pressure there, not HLL's 1/4 k (m_A^2 + m_R^2), no mass crosses (the resting side
  sends none), and the step, like a wall, takes any push into it (in the held test, and in `_update_cells_row`,
  which also lets a wall take the push of a HELD cell whose faces are not all locked). Without it films
  beside a deposit's toe, pushed (m_R / m_A)^2 / 2 times too hard and fed by the deposit's dam-break
  diffusion, creep along it and never stop (issue 9).
- Symmetry: sums over the two directions are formed so that a mirrored or transposed stencil rounds the
  same way (the flux differences are added before they are subtracted, the MUSCL slopes are differences
  of the invariants, the metric adds the squared slopes first), so a symmetric state stays symmetric to
  the last bits and the thresholds of the locks see the same values in every direction.
- Positivity: dt = cfl / (S_x/dx + S_y/dy) with the largest face speeds per direction, cfl <= 1/2, makes
  the first-order update a convex combination of 1D updates; a stage with h < 0 beyond round-off is
  retried with half the step.
- Boundaries per edge (west, east, south, north; codes of core.boundary1d): wall (ghosts closed),
  outflow (zero gradient), periodic, inflow (a bed-normal thickness and an along-bed speed into the
  domain, or a flux, with the characteristic treatment of core.boundary1d.inflow_state). Closed cells
  inside the domain are walls.
- Cost: only the wet bounding box (plus a halo of HALO cells) is computed, and within it per row only the
  columns within HALO of the wet cells (`set_spans`; the other cells of the box are dry at rest with dry
  neighbours, where everything is exactly zero); rows run in parallel (prange) in every pass; the face
  fluxes live in preallocated work planes; the largest speed is reduced from a row buffer. Small per-cell
  functions are inlined; larger ones that run only near material at rest, and the per-row loops
  (`_flux_row`, `_reconstruct_row`, `_turn_row`), are compiled once and called (numba's inlining copies and
  retypes a function at every call site, which made the cold compile slow).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .boundary1d import BC_INFLOW, BC_OUTFLOW, BC_PERIODIC, inflow_state
from .friction_projection import project_momentum
from .jit_options import KERNEL, NO_NRT
from .reconstruction import (LIMITER_MC, LIMITER_MINMOD, LIMITER_NONE, LIMITER_VAN_LEER, film_velocity, is_finite,
                             limited_slope)
from .riemann import hll_flux_of_speeds, hll_wave_speeds, largest_speed
from ..friction import coulomb
from ..friction.dispatch import COULOMB, basal_stress, static_stress

NG = 2
HALO = 3
ROW_BLOCK = 32  # rows per block of compute_fluxes (at least)
PIPE_ROWS = 16  # rows per chunk of hold_and_update (at least; ipar[I_PIPE_ROWS], 4 or more)
GHOST_READ = NG + 1  # fill_ghosts fills the edge ghosts within this many cells of the box
G = 9.81

STATUS_OK = 0
STATUS_STEP_LIMIT = 1
STATUS_NONFINITE = 2
STATUS_NEGATIVE = 3
STATUS_AT_REST = 4

# edges
WEST, EAST, SOUTH, NORTH = 0, 1, 2, 3

# geometry planes: slope, cos(theta), Hessian, open flag (1 open, 0 closed / wall ghost), and the static per-face
# and per-cell coefficients of the Riemann problems (core/geometry2d.py, from the slopes, open flags, K and g):
# GEO_FXK / GEO_FYK: pressure coefficient a_nn K g c_f^2 of x-face (j, i) (cells (j, i), (j, i+1)) / y-face (j, i)
# (cells (j, i), (j+1, i)); GEO_FXP / GEO_FYP: a_nt K g c_f^2 / 4 (the off-diagonal pressure of the transverse
# momentum flux); GEO_KX / GEO_KY: the cell's own (1 - c^2 s_n^2) K g c^2 per direction (MUSCL invariants).
(GEO_SX, GEO_SY, GEO_C, GEO_HXX, GEO_HXY, GEO_HYY, GEO_OPEN, GEO_FXK, GEO_FXP, GEO_FYK, GEO_FYP, GEO_KX,
 GEO_KY) = range(13)
GEO_ROWS = 13

# work planes (W_UX, W_UY: the film velocities of the state whose fluxes were computed last)
# W_STILL: MOVING, STILL or HELD per cell (`_cell_still`), for the locks of `hold_and_update` and `_update_cells_row`)
# W_TX, W_TY: the momentum the slope break adds to a cell in a stage, over w_b (`hold_and_update`, par[P_TURN] = 1)
# W_PLANAR: 1 where the four neighbours of a cell share its slope to 1e-12 (no slope break), 2 where they do not,
# 0 not known yet (`hold_and_update` fills it the first time it meets the cell; the bed does not change)
# W_STEP: 1 on the cells at rest that friction holds as a step in the bed for their neighbours in this stage
# (`_step_holds`, which reads the flags of the stage before), else 0; W_STEP_ALT: its scratch plane
# W_CRIT_X, W_DRIVE_X / W_CRIT_Y, W_DRIVE_Y: the static criterion of the x- / y-faces of the stage's state and the
# normal component of its driving, at the faces with a resting cell on a side (`_rest_criteria_row`; filled by
# `hold_and_update` in a state with resting material, valid in the stage only)
(W_M1, W_PX1, W_PY1, W_M2, W_PX2, W_PY2, W_FXM, W_FXN, W_FXT, W_FYM, W_FYN, W_FYT, W_LX, W_LY, W_UX,
 W_UY, W_STILL, W_TX, W_TY, W_PLANAR, W_STEP, W_STEP_ALT, W_CRIT_X, W_DRIVE_X, W_CRIT_Y, W_DRIVE_Y) = range(26)
WORK_ROWS = 26
MOVING, STILL, HELD = 0.0, 1.0, 2.0  # the cell flags of W_STILL
# values of the lock planes W_LX / W_LY besides 0 (open) and 1 (locked): a step face (`_step_face`) whose
# pressed cell is on the left (-) / right (+) side, as `hold_and_update` marks it (STEP_NEW_*) and as it leaves it for
# `_update_cells_row` (STEP_*); all count as locked (no mass crosses)
STEP_NEW_LEFT, STEP_NEW_RIGHT, STEP_LEFT, STEP_RIGHT = 2.0, 3.0, 4.0, 5.0

# peak planes
PK_HMAX, PK_VMAX, PK_ARRIVAL = range(3)
PEAK_ROWS = 3

# float parameters
# P_TURN: 1 keeps the bed-tangent speed of the momentum that mass carries into a cell of another slope
# (`_turn_inflow`), 0 keeps its map-view velocity
(P_DX, P_DY, P_CFL, P_DRY, P_LEVEL, P_CHI, P_K, P_G, P_CURV, P_ARRIVE, P_REST, P_TURN) = range(12)
PAR_ROWS = 12
SLOPE_BREAKS = ("map_velocity", "keep_speed")  # the names of par[P_TURN] = 0, 1 (`[model] slope_break`)

# integer parameters
# (I_FULL_BOX: 1 computes the whole interior every step instead of the wet bounding box, for tests;
# I_PIPE_ROWS: the rows per chunk of `hold_and_update`, at least 4, PIPE_ROWS but in tests;
# I_COMMON_PATHS: 1 (0 in tests) sends the common cells of S and U to the branch-free row functions `_still_row` and
# `_update_row`, which give the same bits as the general per-cell code;
# I_THREADS: the numba threads the parallel loops deal their rows out to (`_spread`), set by the driver before each
# call: numba.get_num_threads() inside a kernel would stop numba from caching it; any value >= 1 gives the same results)
(I_ORDER, I_LIMITER, I_LAW, I_BCW, I_BCE, I_BCS, I_BCN, I_FULL_BOX, I_PIPE_ROWS, I_COMMON_PATHS, I_THREADS) = range(11)
INT_ROWS = 11

# the per-row column spans of `set_spans` (rows 2k, 2k + 1 of the spans array: [lo, hi) per row)
SPAN_CELLS, SPAN_RING, SPAN_READ = range(3)
SPAN_ROWS = 6


# ---------------------------------------------------------------------------------------------
@njit(inline="always", cache=True, error_model="numpy")
def _face_metric(sn_l, st_l, sn_r, st_r):
    """c, a_nn, a_nt of G^-1 at a face from the mean of the two cells' slopes (n normal, t transverse)."""
    sn = 0.5 * (sn_l + sn_r)
    st = 0.5 * (st_l + st_r)
    c2 = 1.0 / (1.0 + (sn * sn + st * st))
    return math.sqrt(c2), 1.0 - c2 * sn * sn, -c2 * sn * st, sn, st


@njit(inline="always", cache=True, error_model="numpy")
def _reconstruct_both(m_m, m_c, m_p, u_m, u_c, u_p, t_m, t_c, t_p, first, k_cell, limiter, dry):
    """Face values (m, u_n, u_t) of the centre cell on its +n face, then on its -n face.

    u_*, t_* are the cells' film velocities (normal, transverse; `cell_velocities`). MUSCL on the invariants
    u_n -+ 2 sqrt(k m) and on u_t, as core/chute1d.interface_fluxes, with |dc| <= 0.3 c; first order where
    `first` (a neighbour closed) or next to dry cells (where a neighbour is wetter than dry, its film velocity
    is p / m). The limited slopes serve both faces."""
    if limiter == LIMITER_NONE or first or m_c <= dry or m_m <= dry or m_p <= dry:
        return m_c, u_c, t_c, m_c, u_c, t_c
    return _muscl(m_m, m_c, m_p, u_m, u_c, u_p, t_m, t_c, t_p, k_cell, limiter)


@njit(inline="always", cache=True, error_model="numpy")
def _muscl(m_m, m_c, m_p, u_m, u_c, u_p, t_m, t_c, t_p, k_cell, limiter):
    """The MUSCL face values of `_reconstruct_both` (+n face, then -n face), where it does not fall back to
    first order."""
    c_m = math.sqrt(k_cell * m_m)
    c_c = math.sqrt(k_cell * m_c)
    c_p = math.sqrt(k_cell * m_p)
    # differences of the invariants w+- = u -+ 2c, formed so that a mirrored stencil (u -> -u, m <-> p) gives
    # exactly the mirrored slopes (w+ -> -w-), which keeps the scheme's symmetries to the last bit
    wp_m = u_m + 2.0 * c_m
    wp_c = u_c + 2.0 * c_c
    wp_p = u_p + 2.0 * c_p
    wm_m = u_m - 2.0 * c_m
    wm_c = u_c - 2.0 * c_c
    wm_p = u_p - 2.0 * c_p
    s_plus = limited_slope(wp_c - wp_m, wp_p - wp_c, limiter)
    s_minus = limited_slope(wm_c - wm_m, wm_p - wm_c, limiter)
    d = 0.125 * (s_plus - s_minus)
    d_max = 0.3 * c_c
    d = min(max(d, -d_max), d_max)
    cf_p = c_c + 1.0 * d
    cf_m = c_c + -1.0 * d
    s_t = limited_slope(t_c - t_m, t_p - t_c, limiter)
    s_u = 0.25 * (s_plus + s_minus)
    s_tt = 0.5 * s_t
    return (cf_p * cf_p / k_cell, u_c + 1.0 * s_u, t_c + 1.0 * s_tt,
            cf_m * cf_m / k_cell, u_c + -1.0 * s_u, t_c + -1.0 * s_tt)


@njit(inline="always", cache=True, error_model="numpy")
def _face_coefficients(o1, o2, sn1, st1, sn2, st2, kg):
    """(a_nn K g c_f^2, a_nt K g c_f^2 / 4) of a face (zero between two closed cells)."""
    if o1 == 0.0 and o2 == 0.0:
        return 0.0, 0.0
    if o1 == 0.0:
        sn1 = sn2
        st1 = st2
    if o2 == 0.0:
        sn2 = sn1
        st2 = st1
    cf, a_nn, a_nt, sn, st = _face_metric(sn1, st1, sn2, st2)
    return a_nn * kg * cf * cf, a_nt * 0.25 * kg * cf * cf


@njit(inline="always", cache=True, error_model="numpy")
def _lock(h1, h2, gradn, gradt, o1, o2, wall_tp, wall_tm, sn1, st1, sn2, st2, k, g, law, params, dry):
    """(1.0 if friction holds the resting material on both sides of a face (see module docstring), else 0.0;
    the normal component of the driving acceleration D).

    gradn = (h2 - h1)/dn and gradt the transverse gradient of h at the face. A wall side (o = 0)
    reacts to any push into it; so does a wall beside the face (wall_tp / wall_tm: a closed cell next to
    either cell on the +t / -t side) to the transverse push."""
    if o1 == 0.0 and o2 == 0.0:
        return 1.0, 0.0
    if h1 <= dry and h2 <= dry:
        return 1.0, 0.0
    if o1 == 0.0:
        sn1 = sn2
        st1 = st2
        h_face = h2
    elif o2 == 0.0:
        sn2 = sn1
        st2 = st1
        h_face = h1
    else:
        h_face = 0.5 * (h1 + h2)
    if h_face <= 0.0:
        return 1.0, 0.0
    cf, a_nn, a_nt, sn, st = _face_metric(sn1, st1, sn2, st2)
    a_tt = 1.0 - cf * cf * st * st
    dn = -cf * cf * g * sn - k * g * cf * (a_nn * gradn + a_nt * gradt)
    dtr = -cf * cf * g * st - k * g * cf * (a_nt * gradn + a_tt * gradt)
    if o2 == 0.0 and dn > 0.0:
        dn = 0.0  # pushed into the wall at +n: the wall holds it
    if o1 == 0.0 and dn < 0.0:
        dn = 0.0
    if (wall_tp and dtr > 0.0) or (wall_tm and dtr < 0.0):
        dtr = 0.0
    proj = sn * dn + st * dtr
    drive2 = dn * dn + dtr * dtr + proj * proj
    limit = static_stress(law, params, h_face, g * cf) / h_face
    if drive2 <= limit * limit:
        return 1.0, dn
    return 0.0, dn


@njit(inline="always", cache=True, error_model="numpy")
def _char_speed(m, ux_, uy_, geo, j, i, kg):
    """|V| + 2 sqrt(K g c h) of cell (j, i) (ux_, uy_: film velocities): the fastest material speed a
    Riemann fan from it reaches."""
    mm = m[j, i]
    if mm <= 0.0 or geo[GEO_OPEN, j, i] == 0.0:
        return 0.0
    ux = ux_[j, i]
    uy = uy_[j, i]
    proj = geo[GEO_SX, j, i] * ux + geo[GEO_SY, j, i] * uy
    c = geo[GEO_C, j, i]
    return math.sqrt(ux * ux + uy * uy + proj * proj) + 2.0 * math.sqrt(kg * c * c * mm)


@njit(inline="always", cache=True, error_model="numpy")
def _thick(m, geo, j, i, jc, ic):
    """Bed-normal thickness of cell (j, i), or of (jc, ic) where (j, i) is closed (mirror)."""
    if geo[GEO_OPEN, j, i] != 0.0:
        return geo[GEO_C, j, i] * m[j, i]
    return geo[GEO_C, jc, ic] * m[jc, ic]


@njit(inline="always", cache=True, error_model="numpy")
def _criterion_x(m, geo, j, i, dx, dy, kk, g, law, params, dry):
    """(1.0 if the static criterion of `_lock` holds at x-face (j, i), else 0.0; the normal driving)."""
    open_ = geo[GEO_OPEN]
    h1 = _thick(m, geo, j, i, j, i + 1)
    h2 = _thick(m, geo, j, i + 1, j, i)
    if open_[j, i] == 0.0 or open_[j, i + 1] == 0.0:
        gradn = 0.0
    else:
        gradn = (h2 - h1) / dx
    gt = 0.0
    wsum = 0.0
    for ii in (i, i + 1):
        if open_[j, ii] != 0.0:
            gt += (_thick(m, geo, j + 1, ii, j, ii) - _thick(m, geo, j - 1, ii, j, ii)) / (2.0 * dy)
            wsum += 1.0
    gradt = gt / wsum if wsum > 0.0 else 0.0
    wall_tp = open_[j + 1, i] == 0.0 or open_[j + 1, i + 1] == 0.0
    wall_tm = open_[j - 1, i] == 0.0 or open_[j - 1, i + 1] == 0.0
    return _lock(h1, h2, gradn, gradt, open_[j, i], open_[j, i + 1], wall_tp, wall_tm, geo[GEO_SX, j, i],
                 geo[GEO_SY, j, i],
                 geo[GEO_SX, j, i + 1], geo[GEO_SY, j, i + 1], kk, g, law, params, dry)


@njit(inline="always", cache=True, error_model="numpy")
def _criterion_y(m, geo, j, i, dx, dy, kk, g, law, params, dry):
    """(1.0 if the static criterion of `_lock` holds at y-face (j, i), else 0.0; the normal driving)."""
    open_ = geo[GEO_OPEN]
    h1 = _thick(m, geo, j, i, j + 1, i)
    h2 = _thick(m, geo, j + 1, i, j, i)
    if open_[j, i] == 0.0 or open_[j + 1, i] == 0.0:
        gradn = 0.0
    else:
        gradn = (h2 - h1) / dy
    gt = 0.0
    wsum = 0.0
    for jj in (j, j + 1):
        if open_[jj, i] != 0.0:
            gt += (_thick(m, geo, jj, i + 1, jj, i) - _thick(m, geo, jj, i - 1, jj, i)) / (2.0 * dx)
            wsum += 1.0
    gradt = gt / wsum if wsum > 0.0 else 0.0
    wall_tp = open_[j, i + 1] == 0.0 or open_[j + 1, i + 1] == 0.0
    wall_tm = open_[j, i - 1] == 0.0 or open_[j + 1, i - 1] == 0.0
    return _lock(h1, h2, gradn, gradt, open_[j, i], open_[j + 1, i], wall_tp, wall_tm, geo[GEO_SY, j, i],
                 geo[GEO_SX, j, i],
                 geo[GEO_SY, j + 1, i], geo[GEO_SX, j + 1, i], kk, g, law, params, dry)


@njit(inline="always", cache=True, error_model="numpy")
def _resting(m, px, py, geo, j, i, dry):
    """True where cell (j, i) is open, thicker than h_dry and at rest (P = 0): the cells `_step_holds` tests."""
    return px[j, i] == 0.0 and py[j, i] == 0.0 and geo[GEO_OPEN, j, i] != 0.0 and geo[GEO_C, j, i] * m[j, i] > dry


@njit(inline="always", cache=True, error_model="numpy")
def _beside_rest(m, px, py, geo, j1, i1, j2, i2, dry):
    """True where a resting cell (`_resting`) is on either side of the face between cells 1 and 2: the faces
    whose criterion `_rest_criteria_row` computes, and where the held test reads it."""
    return _resting(m, px, py, geo, j1, i1, dry) or _resting(m, px, py, geo, j2, i2, dry)


@njit(**KERNEL)
def _resting_span(m, px, py, geo, j, a, b, dry):
    """[lo, hi): the columns of row j from its first to its last resting cell (`_resting`) in a..b-1 (lo >= hi if
    there is none), without branches, so that the loop vectorises: the per-face and per-cell passes for resting
    material (`_rest_criteria_row`, `_step_holds_row`) visit only those columns. Their tests of every cell with
    short-circuit tests cost avaKot's box (at t = 65 s, 34578 computed cells, 2140 at rest) some 0.1 ms a pass."""
    open_ = geo[GEO_OPEN]
    cc = geo[GEO_C]
    jc = np.uint64(j)
    n = b - a
    first = n
    last = -1
    for k in range(n):
        i = np.uint64(a + k)  # unsigned: no wrap-around test per access (see `_flux_row`)
        # (& not and: every value loaded before it is tested, see `_still_flag`)
        rest = (px[jc, i] == 0.0) & (py[jc, i] == 0.0) & (open_[jc, i] != 0.0) & (cc[jc, i] * m[jc, i] > dry)
        first = min(first, k if rest else n)
        last = max(last, k if rest else -1)
    return a + first, a + last + 1


@njit(**NO_NRT)
def _face_criterion(m, geo, j, i, y_face, dx, dy, kk, g, law, params, dry):
    """`_criterion_y` at y-face (j, i) if y_face, else `_criterion_x` at x-face (j, i): the static criterion of a
    face where `hold_and_update` needs one and `_rest_criteria_row` did not compute it (faces with no resting cell on
    either side: the front of a flow, held cells). Compiled once; the two and `_lock` are inlined into it."""
    if y_face:
        return _criterion_y(m, geo, j, i, dx, dy, kk, g, law, params, dry)
    return _criterion_x(m, geo, j, i, dx, dy, kk, g, law, params, dry)


@njit(**NO_NRT)
def _rest_criteria_row(m, px, py, geo, work, j, a, b, y_face, dx, dy, kk, g, law, params, dry):
    """`_criterion_y` of the y-faces (j, a..b-1) if y_face, else `_criterion_x` of the x-faces (j, a..b-1), at
    the faces with a resting cell on a side (`_beside_rest`), into work[W_CRIT_Y], work[W_DRIVE_Y] /
    work[W_CRIT_X], work[W_DRIVE_X]: for `_step_holds`, the step faces and the held test of `hold_and_update`, which
    in a state with resting material reads them there. One call per row: as a call per face, with its arrays,
    the criterion cost about 85 ns a face, a third of the first step of a release."""
    j = max(j, 1)  # (>= 1 anyway: the max lets LLVM drop numba's wrap-around tests, see `_flux_row`)
    if y_face:
        crit_plane = work[W_CRIT_Y]
        drive_plane = work[W_DRIVE_Y]
        # only the columns from the first to the last resting cell of either row (`_resting_span`)
        lo_1, hi_1 = _resting_span(m, px, py, geo, j, a, b, dry)
        lo_2, hi_2 = _resting_span(m, px, py, geo, j + 1, a, b, dry)
        for col in range(min(lo_1, lo_2), max(hi_1, hi_2)):
            i = max(col, 1)
            if _beside_rest(m, px, py, geo, j, i, j + 1, i, dry):
                crit_plane[j, i], drive_plane[j, i] = _criterion_y(m, geo, j, i, dx, dy, kk, g, law, params, dry)
    else:
        crit_plane = work[W_CRIT_X]
        drive_plane = work[W_DRIVE_X]
        # only the faces from the one west of the first resting cell of cells a..b to the one east of the last
        lo, hi = _resting_span(m, px, py, geo, j, a, b + 1, dry)
        for col in range(max(a, lo - 1), min(b, hi)):
            i = max(col, 1)
            if _beside_rest(m, px, py, geo, j, i, j, i + 1, dry):
                crit_plane[j, i], drive_plane[j, i] = _criterion_x(m, geo, j, i, dx, dy, kk, g, law, params, dry)


@njit(**NO_NRT)
def _reconstruct_cell(m, ux, uy, geo, j, i, y_dir, limiter, dry):
    """`_reconstruct_both` of cell (j, i) along y if y_dir, else along x, from its own neighbours, as in
    `compute_fluxes` (for the step faces of `hold_and_update`; one compiled function for every call site)."""
    if y_dir:
        return _reconstruct_both(m[j - 1, i], m[j, i], m[j + 1, i], uy[j - 1, i], uy[j, i], uy[j + 1, i],
                                 ux[j - 1, i], ux[j, i], ux[j + 1, i],
                                 geo[GEO_OPEN, j - 1, i] == 0.0 or geo[GEO_OPEN, j + 1, i] == 0.0, geo[GEO_KY, j, i],
                                 limiter, dry)
    return _reconstruct_both(m[j, i - 1], m[j, i], m[j, i + 1], ux[j, i - 1], ux[j, i], ux[j, i + 1],
                             uy[j, i - 1], uy[j, i], uy[j, i + 1],
                             geo[GEO_OPEN, j, i - 1] == 0.0 or geo[GEO_OPEN, j, i + 1] == 0.0, geo[GEO_KX, j, i],
                             limiter, dry)


# ---------------------------------------------------------------------------------------------
@njit(inline="always", cache=True, error_model="numpy")
def _flux_select(ml, ul, tl, mr, ur, tr, m1, m2, o1, o2, k_face, p_coef, chi):
    """Flux (mass, normal momentum, transverse momentum) and largest speed through the face between cells 1
    and 2 from their reconstructed face states (ml, ul, tl) and (mr, ur, tr) (m, normal and transverse film
    velocity; zeros where a cell is closed). m1, m2: the cells' own m; o1, o2: open flags; k_face, p_coef: the
    face's pressure coefficients (core/geometry2d.py). A closed side is a reflecting wall (the open side's state
    mirrored); the transverse momentum is upwinded with the mass flux and carries the off-diagonal pressure.

    The normal block is core.riemann.hll_flux written without branches (`hll_flux_of_speeds`, as in 1D): every
    case is evaluated and the one hll_flux's branches take is selected, with the same arithmetic, so the result
    is bit-for-bit hll_flux's. A loop over faces of this vectorises (SIMD). `_flux_row` computes the same in two loops
    (`_face_speeds`, then `_flux_of_speeds`)."""
    s_left, s_right = _face_speeds(ml, ul, mr, ur, o1, o2, k_face, chi)
    return _flux_of_speeds(ml, ul, tl, mr, ur, tr, m1, m2, o1, o2, k_face, p_coef, chi, s_left, s_right)


@njit(inline="always", cache=True, error_model="numpy")
def _mirrored(ml, ul, tl, mr, ur, tr, o1, o2):
    """The face states of `_flux_select` with a closed side replaced by the open side's state mirrored."""
    closed1 = o1 == 0.0
    closed2 = o2 == 0.0
    mirror2 = closed2 and not closed1
    return ((mr if closed1 else ml), (-ur if closed1 else ul), (tr if closed1 else tl), (ml if mirror2 else mr),
            (-ul if mirror2 else ur), (tl if mirror2 else tr))


@njit(inline="always", cache=True, error_model="numpy")
def _face_speeds(ml, ul, mr, ur, o1, o2, k_face, chi):
    """HLL's (s_left, s_right) of `_flux_select`: core.riemann.hll_wave_speeds of the mirrored face states."""
    ml_, ul_, _, mr_, ur_, _ = _mirrored(ml, ul, 0.0, mr, ur, 0.0, o1, o2)
    return hll_wave_speeds(ml_, ul_, mr_, ur_, k_face, chi)


@njit(inline="always", cache=True, error_model="numpy")
def _flux_of_speeds(ml, ul, tl, mr, ur, tr, m1, m2, o1, o2, k_face, p_coef, chi, s_left, s_right):
    """`_flux_select` given its wave speeds (`_face_speeds`)."""
    closed1 = o1 == 0.0
    closed2 = o2 == 0.0
    ml_, ul_, tl_, mr_, ur_, tr_ = _mirrored(ml, ul, tl, mr, ur, tr, o1, o2)
    zero = (closed1 and closed2) or (m1 <= 0.0 and m2 <= 0.0)
    fm, fn, speed = hll_flux_of_speeds(ml_, ul_, mr_, ur_, k_face, chi, s_left, s_right)
    pressure_t = p_coef * (ml_ * ml_ + mr_ * mr_)
    ft = chi * fm * (tl_ if fm >= 0.0 else tr_) + pressure_t
    if closed1 or closed2:
        fm = 0.0
        ft = pressure_t
    if zero:
        fm = 0.0
        fn = 0.0
        ft = 0.0
        speed = 0.0
    return fm, fn, ft, speed


@njit(**KERNEL)
def _flux_row(ml, ul, tl, mr, ur, tr, m1, m2, o1, o2, kf, pf, fm_out, fn_out, ft_out, speed, a, b, shift, chi):
    """Fluxes of the faces a..b-1 of one row: face i between the left state (ml, ul, tl)[i] (cell m1[i], open
    o1[i]) and the right state (mr, ur, tr)[i + shift] (cell m2[i + shift], open o2[i + shift]), face
    coefficients kf[i], pf[i]; (fm, fn, ft)_out[i] and speed[i] (the largest speed, reduced by the caller).
    A separate (not inlined) function of 1D rows, so that the loop vectorises. Two loops: the wave speeds
    (into fm_out, fn_out), then the fluxes from them, which splits each face's chain of dependent square roots
    and division (one loop: 7.5 ns a face on a row in cache, two: 7.15)."""
    for k in range(b - a):
        # unsigned indices: numba tests a signed index for a negative (wrap-around) value at every access, which
        # stops the loop from vectorising when a is not a constant (1.66x on this loop at first order)
        i = np.uint64(a + k)
        c = np.uint64(a + k + shift)
        fm_out[i], fn_out[i] = _face_speeds(ml[i], ul[i], mr[c], ur[c], o1[i], o2[c], kf[i], chi)
    for k in range(b - a):
        i = np.uint64(a + k)
        c = np.uint64(a + k + shift)
        s_left = fm_out[i]
        s_right = fn_out[i]
        fm, fn, ft, sp = _flux_of_speeds(ml[i], ul[i], tl[i], mr[c], ur[c], tr[c], m1[i], m2[c], o1[i], o2[c], kf[i],
                                         pf[i], chi, s_left, s_right)
        fm_out[i] = fm
        fn_out[i] = fn
        ft_out[i] = ft
        speed[i] = sp


@njit(**KERNEL)
def _film_row(m, p, q, up, uq, a, b, dry):
    """up[i], uq[i] = film velocities of (m, p)[i], (m, q)[i] for i in a..b-1 (`film_velocity` with selects:
    the same arithmetic, vectorisable)."""
    dry2 = dry * dry
    for k in range(b - a):
        i = np.uint64(a + k)  # unsigned: no wrap-around test per access (see `_flux_row`)
        mm = m[i]
        pp = p[i]  # (loaded once: a load in both branches of a select is two masked loads in SIMD)
        qq = q[i]
        vp = pp / mm if mm >= dry else pp * mm / dry2
        vq = qq / mm if mm >= dry else qq * mm / dry2
        up[i] = vp if mm > 0.0 else 0.0
        uq[i] = vq if mm > 0.0 else 0.0


@njit(inline="always", cache=True, error_model="numpy")
def _spread(q, n, threads):
    """The index (0..n-1) that iteration q of `for q in prange(n)` works on, so that the threads take the indices
    round-robin: numba's static schedule gives each of the threads a contiguous block of q (n / threads of them),
    and block t maps to t, t + threads, t + 2 threads, ... (a bijection of 0..n-1). The rows of a flow on real
    terrain are far from equal work: on avaKot's runout the resting cells sit in one half of the box, which a
    split into two halves gave to one thread (two threads took longer than one). Results do not depend on
    which thread does an index."""
    base = n // threads
    extra = n - base * threads  # the first `extra` residue classes hold base + 1 indices
    big = extra * (base + 1)
    if q < big:
        r = q // (base + 1)
        o = q - r * (base + 1)
    else:
        r = extra + (q - big) // base
        o = q - big - (r - extra) * base
    return r + o * threads


@njit(inline="always", cache=True, error_model="numpy")
def _span(spans, k, j, lo, hi):
    """Columns [a, b) of row j in span k (SPAN_CELLS, SPAN_RING or SPAN_READ) of `set_spans`, within [lo, hi)
    (empty: a = b)."""
    a = max(spans[2 * k, j], lo)
    b = min(spans[2 * k + 1, j], hi)
    return a, max(a, b)


@njit(inline="always", cache=True, error_model="numpy")
def _cell_span(spans, box, j):
    """The computed cells [a, b) of row j: SPAN_CELLS within the box (empty outside the box's rows)."""
    if j < box[0] or j >= box[1]:
        return box[2], box[2]
    return _span(spans, SPAN_CELLS, j, box[2], box[3])


@njit(inline="always", cache=True, error_model="numpy")
def _hull(a1, b1, a2, b2, a3, b3):
    """The smallest column range [a, b) that holds the ranges [a1, b1), [a2, b2), [a3, b3) (empty ones ignored;
    all empty: an empty range)."""
    a = 1 << 62
    b = -(1 << 62)
    if b1 > a1:
        a = min(a, a1)
        b = max(b, b1)
    if b2 > a2:
        a = min(a, a2)
        b = max(b, b2)
    if b3 > a3:
        a = min(a, a3)
        b = max(b, b3)
    if b < a:
        return a1, a1
    return a, b


@njit(**NO_NRT)
def set_spans(spans, first, last, rows_lo, rows_hi, box, ipar, ny, nx):
    """The columns each pass computes per row, from the wet extent of the rows rows_lo..rows_hi-1 (first[j],
    last[j]: first and last column with m > 0, or -1): span k (0, 1, 2: SPAN_CELLS, SPAN_RING, SPAN_READ) of
    row j is [min first - r, max last + r + 1) over the rows within r = HALO + k of j, the wet cells (row by
    row, their column hull) dilated by r in the max norm; the passes intersect it with their box ranges.

    SPAN_CELLS holds the cells that are updated (`_update_cells_row`, the held test "inside", _accept), SPAN_RING the
    cells whose still flags are read, SPAN_READ the cells whose film velocities are read. The cells of the box
    outside them are dry at rest, and so are all their neighbours within two cells: everything the box would
    compute there is zero (fluxes between dry cells vanish), so skipping them changes no bit, and dry cells
    in a bounding box that a curved path fills only in part cost nothing. With periodic or inflow edges, or
    I_FULL_BOX, the spans are the whole rows (the box alone decides)."""
    exact = ipar[I_FULL_BOX] == 0
    for e in range(4):
        if ipar[I_BCW + e] == BC_INFLOW or ipar[I_BCW + e] == BC_PERIODIC:
            exact = False
    for j in range(max(box[0] - 2, 0), min(box[1] + 2, ny)):
        for k in range(3):
            if not exact:
                spans[2 * k, j] = 0
                spans[2 * k + 1, j] = nx
                continue
            r = HALO + k
            a = nx
            b = -1
            for jj in range(max(j - r, rows_lo), min(j + r + 1, rows_hi)):
                if first[jj] >= 0:
                    a = min(a, int(first[jj]))
                    b = max(b, int(last[jj]))
            if b < 0:
                spans[2 * k, j] = 0
                spans[2 * k + 1, j] = 0
            else:
                spans[2 * k, j] = max(0, a - r)
                spans[2 * k + 1, j] = min(nx, b + r + 1)


@njit(**NO_NRT)
def row_extent(m, box, first, last):
    """first[j], last[j]: the first and last column of row j of the box with m > 0 (or -1)."""
    for j in range(box[0], box[1]):
        first[j] = -1
        last[j] = -1
        for i in range(box[2], box[3]):
            if m[j, i] > 0.0:
                if first[j] < 0:
                    first[j] = i
                last[j] = i


@njit(inline="always", cache=True, error_model="numpy")
def _muscl_row(m_m, m_c, m_p, u_m, u_c, u_p, t_m, t_c, t_p, o_m, o_c, o_p, k_c, a, b, dry, plus_m, plus_u, plus_t,
               minus_m, minus_u, minus_t, limiter):
    """`_reconstruct_row` for a limiter other than none, without branches: `_muscl` of every cell, then the
    first-order values (a closed neighbour, or a cell of the stencil no wetter than h_dry) and the zeros of
    closed cells selected, as `_reconstruct_both` returns them."""
    for kk in range(a, b):
        k = np.uint64(kk)  # unsigned: no wrap-around test per access (see `_flux_row`)
        mm = m_m[k]
        mc = m_c[k]
        mp = m_p[k]
        uc = u_c[k]
        tc = t_c[k]
        pm, pu, pt, qm, qu, qt = _muscl(mm, mc, mp, u_m[k], uc, u_p[k], t_m[k], tc, t_p[k], k_c[k], limiter)
        low = o_m[k] == 0.0 or o_p[k] == 0.0 or mc <= dry or mm <= dry or mp <= dry
        closed = o_c[k] == 0.0
        plus_m[k] = 0.0 if closed else (mc if low else pm)
        plus_u[k] = 0.0 if closed else (uc if low else pu)
        plus_t[k] = 0.0 if closed else (tc if low else pt)
        minus_m[k] = 0.0 if closed else (mc if low else qm)
        minus_u[k] = 0.0 if closed else (uc if low else qu)
        minus_t[k] = 0.0 if closed else (tc if low else qt)


@njit(**KERNEL)
def _reconstruct_row(m_m, m_c, m_p, u_m, u_c, u_p, t_m, t_c, t_p, o_m, o_c, o_p, k_c, a, b, limiter, dry,
                     plus_m, plus_u, plus_t, minus_m, minus_u, minus_t):
    """`_reconstruct_both` of the cells a..b-1 of a row: cell k has the state (m, u_n, u_t)_c[k], its -n and +n
    neighbours (.)_m[k] and (.)_p[k], open flags o_*[k] and invariant coefficient k_c[k]; its +n face value
    goes to plus_*[k] and its -n face value to minus_*[k] (zeros where the cell is closed). Along x the views
    are one row shifted by a column, along y three rows. A function of its own, called by `compute_fluxes`
    for both directions: one compiled copy of the reconstruction instead of one per call site."""
    # the limiter as a constant in each loop (its branches fold), and every cell's MUSCL values computed, the
    # first-order and closed ones selected after: branch-free loops that vectorise (`compute_fluxes` at order 2
    # 2.1x at 600 x 600)
    if limiter == LIMITER_MINMOD:
        _muscl_row(m_m, m_c, m_p, u_m, u_c, u_p, t_m, t_c, t_p, o_m, o_c, o_p, k_c, a, b, dry, plus_m, plus_u,
                   plus_t, minus_m, minus_u, minus_t, LIMITER_MINMOD)
        return
    if limiter == LIMITER_VAN_LEER:
        _muscl_row(m_m, m_c, m_p, u_m, u_c, u_p, t_m, t_c, t_p, o_m, o_c, o_p, k_c, a, b, dry, plus_m, plus_u,
                   plus_t, minus_m, minus_u, minus_t, LIMITER_VAN_LEER)
        return
    if limiter == LIMITER_MC:
        _muscl_row(m_m, m_c, m_p, u_m, u_c, u_p, t_m, t_c, t_p, o_m, o_c, o_p, k_c, a, b, dry, plus_m, plus_u,
                   plus_t, minus_m, minus_u, minus_t, LIMITER_MC)
        return
    for kk in range(a, b):
        k = np.uint64(kk)  # unsigned: no wrap-around test per access (see `_flux_row`)
        if o_c[k] != 0.0:
            plus_m[k], plus_u[k], plus_t[k], minus_m[k], minus_u[k], minus_t[k] = _reconstruct_both(
                m_m[k], m_c[k], m_p[k], u_m[k], u_c[k], u_p[k], t_m[k], t_c[k], t_p[k],
                o_m[k] == 0.0 or o_p[k] == 0.0, k_c[k], limiter, dry)
        else:
            plus_m[k] = plus_u[k] = plus_t[k] = minus_m[k] = minus_u[k] = minus_t[k] = 0.0


@njit(parallel=True, cache=True, error_model="numpy")
def compute_fluxes(m, px, py, geo, work, box, par, ipar, law, params, speed_rows, spans):
    """Face fluxes of the state (m, px, py) on the box; returns (S_x max, S_y max).

    x-face (j, i) lies between cells (j, i) and (j, i+1); y-face (j, i) between (j, i) and (j+1, i).
    Fluxes are stored in work[W_FX*] / work[W_FY*] and the film velocities of (m, px, py) in work[W_UX] /
    work[W_UY] (on the box plus two cells), for `hold_and_update` and `_update_cells_row`. One parallel sweep over the
    rows computes the x-faces of row j and the y-faces between rows j and j + 1. The face states of a row are
    put into row buffers (at first order, limiter none, they are the cells' own values and are read in
    place), and the fluxes of the row are computed from them by `_flux_row`, whose loop vectorises; the
    largest speed is reduced from its row buffer.
    """
    ny, nx = m.shape
    j0, j1, i0, i1 = box[0], box[1], box[2], box[3]
    dry = par[P_DRY]
    chi = par[P_CHI]
    limiter = ipar[I_LIMITER]
    first_order = limiter == LIMITER_NONE
    open_ = geo[GEO_OPEN]
    fxk = geo[GEO_FXK]
    fxp = geo[GEO_FXP]
    fyk = geo[GEO_FYK]
    fyp = geo[GEO_FYP]
    kx = geo[GEO_KX]
    ky = geo[GEO_KY]
    fxm = work[W_FXM]
    fxn = work[W_FXN]
    fxt = work[W_FXT]
    fym = work[W_FYM]
    fyn = work[W_FYN]
    fyt = work[W_FYT]
    ux = work[W_UX]
    uy = work[W_UY]
    # film velocities once per cell: rows j0-2..j1+1, columns i0-2..i1+1
    jv0 = max(j0 - 2, 0)
    jv1 = min(j1 + 2, ny)
    iv0 = max(i0 - 2, 0)
    iv1 = min(i1 + 2, nx)
    for j in prange(jv0, jv1):
        a, b = _span(spans, SPAN_READ, j, iv0, iv1)
        _film_row(m[j], px[j], py[j], ux[j], uy[j], a, b, dry)
    # rows of faces j0-1..j1-1 in blocks of at least ROW_BLOCK rows, the blocks in parallel; within a block the
    # rows go in order, so that each cell is reconstructed once for both of its y-faces: (bm, bu, bt) hold the
    # +y face values of row j (from the previous row, or the block's prologue). The blocks do not depend on the
    # thread count, and neither do the results. Per row only the faces of the computed cells (`set_spans`): the
    # x-faces of row j's cells, the y-faces of the cells of rows j and j + 1; a row is reconstructed on the hull
    # of the cells of its own and its two neighbouring rows, which covers both of its rows of y-faces.
    rows = j1 - (j0 - 1)
    nb = max(1, rows // ROW_BLOCK)
    # the row buffers span the columns the faces of the box read, o..i1 (buffer index = column - o), so that a
    # small box on a wide grid does not allocate and clear full-width rows; the face rows are passed as views
    # of the same columns
    o = i0 - 1
    width = i1 + 1 - o
    nbuf = 1 if first_order else width
    threads = max(ipar[I_THREADS], 1)
    for q in prange(nb):
        b = _spread(q, nb, threads)
        ja = j0 - 1 + (rows * b) // nb
        jb = j0 - 1 + (rows * (b + 1)) // nb
        speed = np.zeros(width)
        # second order: +y face values of the current row (b*), -y and +y face values of the next row (q*, n*),
        # and the +x / -x face values of a row (e*, w*)
        bm = np.zeros(nbuf)
        bu = np.zeros(nbuf)
        bt = np.zeros(nbuf)
        qm = np.zeros(nbuf)
        qu = np.zeros(nbuf)
        qt = np.zeros(nbuf)
        nm = np.zeros(nbuf)
        nu = np.zeros(nbuf)
        nt = np.zeros(nbuf)
        em = np.zeros(nbuf)
        eu = np.zeros(nbuf)
        et = np.zeros(nbuf)
        wm = np.zeros(nbuf)
        wu = np.zeros(nbuf)
        wt = np.zeros(nbuf)
        cols = slice(o, o + width)
        west = slice(o - 1, o - 1 + width)  # the same columns shifted by one (the -x / +x neighbours)
        east = slice(o + 1, o + 1 + width)
        # cell spans of rows ja - 1, ja and ja + 1 (ca*, cb*: previous, current, next)
        ca0, cb0 = _cell_span(spans, box, ja - 1)
        ca1, cb1 = _cell_span(spans, box, ja)
        ca2, cb2 = _cell_span(spans, box, ja + 1)
        if not first_order:
            r = ja
            ra, rb = _hull(ca0, cb0, ca1, cb1, ca2, cb2)
            _reconstruct_row(m[r - 1, cols], m[r, cols], m[r + 1, cols], uy[r - 1, cols], uy[r, cols],
                             uy[r + 1, cols], ux[r - 1, cols], ux[r, cols], ux[r + 1, cols], open_[r - 1, cols],
                             open_[r, cols], open_[r + 1, cols], ky[r, cols], ra - o, rb - o, limiter, dry,
                             bm, bu, bt, nm, nu, nt)
        for j in range(ja, jb):
            r = j + 1
            mj = m[j, cols]
            oj = open_[j, cols]
            uxj = ux[j, cols]
            uyj = uy[j, cols]
            if j > ja:
                ca1, cb1 = ca2, cb2
                ca2, cb2 = _cell_span(spans, box, r)
            if j >= j0:
                # x-faces of row j: faces ca1-1..cb1-1, between cells i and i + 1
                fa = ca1 - 1 - o
                fb = cb1 - o if cb1 > ca1 else fa
                if first_order:
                    _flux_row(mj, uxj, uyj, mj, uxj, uyj, mj, mj, oj, oj, fxk[j, cols], fxp[j, cols], fxm[j, cols],
                              fxn[j, cols], fxt[j, cols], speed, fa, fb, 1, chi)
                else:
                    # each cell is reconstructed once, for both of its x-faces: e* its +x face value (the left
                    # state of its east face), w* its -x face value (the right state of its west face)
                    _reconstruct_row(m[j, west], mj, m[j, east], ux[j, west], uxj, ux[j, east], uy[j, west], uyj,
                                     uy[j, east], open_[j, west], oj, open_[j, east], kx[j, cols], fa,
                                     fb + 1 if fb > fa else fa, limiter, dry, em, eu, et, wm, wu, wt)
                    _flux_row(em, eu, et, wm, wu, wt, mj, mj, oj, oj, fxk[j, cols], fxp[j, cols], fxm[j, cols],
                              fxn[j, cols], fxt[j, cols], speed, fa, fb, 1, chi)
                speed_rows[0, j] = largest_speed(speed, fa, fb)

            # y-faces between rows j and j+1: the columns of the cells of both rows
            ya, yb = _hull(ca1, cb1, ca2, cb2, ca2, cb2)
            mr = m[r, cols]
            orr = open_[r, cols]
            if first_order:
                _flux_row(mj, uyj, uxj, mr, uy[r, cols], ux[r, cols], mj, mr, oj, orr, fyk[j, cols], fyp[j, cols],
                          fym[j, cols], fyn[j, cols], fyt[j, cols], speed, ya - o, yb - o, 0, chi)
            else:
                ca3, cb3 = _cell_span(spans, box, r + 1)
                ra, rb = _hull(ca1, cb1, ca2, cb2, ca3, cb3)
                _reconstruct_row(mj, mr, m[r + 1, cols], uyj, uy[r, cols], uy[r + 1, cols], uxj, ux[r, cols],
                                 ux[r + 1, cols], oj, orr, open_[r + 1, cols], ky[r, cols], ra - o, rb - o, limiter,
                                 dry, nm, nu, nt, qm, qu, qt)
                _flux_row(bm, bu, bt, qm, qu, qt, mj, mr, oj, orr, fyk[j, cols], fyp[j, cols], fym[j, cols],
                          fyn[j, cols], fyt[j, cols], speed, ya - o, yb - o, 0, chi)
                for k in range(ra - o, rb - o):
                    bm[k] = nm[k]
                    bu[k] = nu[k]
                    bt[k] = nt[k]
            speed_rows[1, j + 1] = largest_speed(speed, ya - o, yb - o)
    sx_max = 0.0
    sy_max = 0.0
    for j in range(j0 - 1, j1 + 1):
        if j >= j0 and j < j1:
            sx_max = max(sx_max, speed_rows[0, j])
        if j >= j0 and j <= j1:
            sy_max = max(sy_max, speed_rows[1, j])
    return sx_max, sy_max


# ---------------------------------------------------------------------------------------------
@njit(inline="always", cache=True, error_model="numpy")
def _stage_momentum(px_a, py_a, w_a, w_b, px_b, py_b, work, geo, j, i, js, iw, ux, uy, m_drive, rx, ry, dt, g,
                    curv, curv_force):
    """(Q_x, Q_y, g_n) of cell (j, i), whose south row is js = j - 1 and west column iw = i - 1 (given, so that
    the row functions can pass unsigned indices): the stage's momentum before the friction projection,

        Q = w_a P_a + w_b (P_b - dt div F_P - dt m_drive c g_d s),   g_d = c (g + curv_force U^T H U),

    with the face fluxes of work (rx = dt/dx, ry = dt/dy; see `_momentum_of_faces`) and the normal gravity
    g_n = c (g + curv U^T H U) (both clipped at 0). Shared by `_update_cells_row` (and its `_update_row`) and the
    held test of `_cell_still` (and its `_still_row`)."""
    return _momentum_of_faces(px_a, py_a, w_a, w_b, px_b, py_b, geo, j, i, ux, uy, m_drive, rx, ry, dt, g, curv,
                              curv_force, work[W_FXN, j, iw], work[W_FXN, j, i], work[W_FXT, j, iw],
                              work[W_FXT, j, i], work[W_FYN, js, i], work[W_FYN, j, i], work[W_FYT, js, i],
                              work[W_FYT, j, i])


@njit(inline="always", cache=True, error_model="numpy")
def _momentum_of_faces(px_a, py_a, w_a, w_b, px_b, py_b, geo, j, i, ux, uy, m_drive, rx, ry, dt, g, curv,
                       curv_force, xn_w, xn_e, xt_w, xt_e, yn_s, yn_n, yt_s, yt_n):
    """`_stage_momentum` with the momentum fluxes of the cell's faces given: x-faces west / east (normal xn_*,
    transverse xt_*), y-faces south / north (yn_*, yt_*). The two flux differences are summed before they are
    subtracted, so a cell and its image under a 90 degree rotation round alike."""
    c = geo[GEO_C, j, i]
    s_x = geo[GEO_SX, j, i]
    s_y = geo[GEO_SY, j, i]
    uhu = (geo[GEO_HXX, j, i] * ux * ux + geo[GEO_HYY, j, i] * uy * uy) + 2.0 * geo[GEO_HXY, j, i] * ux * uy
    g_n = c * (g + curv * uhu)
    if g_n < 0.0:
        g_n = 0.0
    g_drive = c * (g + curv_force * uhu)
    if g_drive < 0.0:
        g_drive = 0.0
    drive = dt * m_drive * c * g_drive
    mom_x = (px_b[j, i] - (rx * (xn_e - xn_w) + ry * (yt_n - yt_s)) - drive * s_x)
    mom_y = (py_b[j, i] - (rx * (xt_e - xt_w) + ry * (yn_n - yn_s)) - drive * s_y)
    return w_a * px_a[j, i] + w_b * mom_x, w_a * py_a[j, i] + w_b * mom_y, g_n


@njit(inline="always", cache=True, error_model="numpy")
def _same_slope(sx_d, sy_d, sx, sy):
    """True where two cells' slopes agree to 1e-12 (a plane's cell slopes differ by the rounding of z)."""
    return abs(sx_d - sx) + abs(sy_d - sy) <= 1e-12 * (1.0 + abs(sx) + abs(sy))


@njit(inline="always", cache=True, error_model="numpy")
def _cell_mass_fluxes(lx, ly, fxm, fym, j, i, js, iw):
    """The mass fluxes (west, east, south, north) through the four faces of cell (j, i), whose south row is
    js = j - 1 and west column iw = i - 1 (given, so that the row functions can pass unsigned indices), in this
    stage: the face fluxes of `hold_and_update`, zero across a locked face. Every flux is loaded before it is
    selected (a load behind a test is a masked load in a vectorised loop)."""
    f_w = fxm[j, iw]
    f_e = fxm[j, i]
    f_s = fym[js, i]
    f_n = fym[j, i]
    return (0.0 if lx[j, iw] != 0.0 else f_w, 0.0 if lx[j, i] != 0.0 else f_e, 0.0 if ly[js, i] != 0.0 else f_s,
            0.0 if ly[j, i] != 0.0 else f_n)


@njit(inline="always", cache=True, error_model="numpy")
def _turn_inflow(f, ux, uy, sx_d, sy_d, sx, sy):
    """Extra map-view momentum flux (x, y) that keeps the bed-tangent speed of the momentum f U carried by a
    mass flux f (into the cell; zero for f <= 0) from a donor of slope s_d into a cell of slope s: the carried U, of
    tangent speed |U|_{G_d} (|U|_G^2 = |U|^2 + (s.U)^2) in the donor, arrives with the same tangent speed,
    U gamma with gamma = |U|_{G_d} / |U|_G, so the extra flux is f (gamma - 1) U. The map-view direction
    is kept. Carried unchanged (`slope_break = "map_velocity"`), U loses the fraction 1 - cos^2(theta) of
    its kinetic energy when it leaves a plane at theta for the flat, and gains the inverse going onto a
    steeper slope; physically the bed turns the velocity (the constraint force does no work) and only
    friction, raised by the centripetal U^T H U, takes energy at a bend. This is the discrete counterpart of
    the curvature term in the constraint force (curvature mode 2), applied where the slope change is seen,
    at the face a mass crosses, instead of through the cell Hessian, which on rough DEMs does not match the
    slope change of a transit (mode 2 injects energy there). Zero between cells whose slopes agree to 1e-12
    (a plane, whose cell slopes differ by rounding: gamma - 1 would be below the round-off of the update).
    Written without branches, for the vectorised loop of `_turn_row`: the zero cases are selected after the
    arithmetic (values computed there, divisions by zero included, are discarded)."""
    pd = sx_d * ux + sy_d * uy
    pc = sx * ux + sy * uy
    base = ux * ux + uy * uy
    gamma = math.sqrt((base + pd * pd) / (base + pc * pc))
    zero = (f <= 0.0) | _same_slope(sx_d, sy_d, sx, sy) | (pd == pc) | (base == 0.0)
    return (0.0 if zero else f * (gamma - 1.0) * ux), (0.0 if zero else f * (gamma - 1.0) * uy)


@njit(inline="always", cache=True, error_model="numpy")
def _step_face(m, px, py, ux, uy, geo, work, jr, ir, ja, ia, dry, limiter, chi):
    """(applies, f_m, f_n, f_t): is the face between cell A = (ja, ia) and its neighbour R = (jr, ir) a step
    face, and its flux.

    It is where R is open, wetter than h_dry and at rest (P = 0 at the stage's start), A is open, wetter than
    h_dry and no thicker, m_A <= m_R (m_A < m_R if A is at rest too, so that of two resting cells only the
    thinner one presses), A's speed towards R could not carry it up the difference, u_n^2 <= 2 k_f (m_R - m_A)
    (a fast flow runs up onto resting material through HLL), and the face's static criterion holds or its
    driving points from A into R (where it fails with the driving from R into A, R's material at the face
    yields: the centre of a collapsing pile, whose mean momentum is zero by symmetry, drains through HLL).
    R's own test, whether friction holds it as a step, is `_step_holds`.

    At a step face R's resting material is part of the bed, and A stands below the step's top: this is the
    hydrostatic reconstruction (Audusse et al. 2004, SIAM J. Sci. Comput. 25:2050) with no mass crossing, and
    the flux is `_flux_select`'s reflecting-wall flux of A's face state (its reconstruction at the face, as
    in `compute_fluxes`): A feels its own pressure and the reflected shock of its momentum into the face,
    and R feels the same push (one flux per face). HLL instead gives A the pressure 1/4 k (m_A^2 + m_R^2), so a
    film beside a deposit is pushed (m_R / m_A)^2 / 2 times harder than by its own pressure, while R's
    dam-break diffusion feeds it: the film creeps along the deposit and never stops (issue 9,
    docs/solver2d.md). `hold_and_update` marks step faces in the lock planes; a step takes any push of A into it,
    as a wall does (`_cell_still`, `_update_cells_row`)."""
    if geo[GEO_OPEN, jr, ir] == 0.0 or px[jr, ir] != 0.0 or py[jr, ir] != 0.0:
        return False, 0.0, 0.0, 0.0
    m_a = m[ja, ia]
    m_r = m[jr, ir]
    if (m_a > m_r or geo[GEO_C, jr, ir] * m_r <= dry or geo[GEO_OPEN, ja, ia] == 0.0
            or geo[GEO_C, ja, ia] * m_a <= dry):
        return False, 0.0, 0.0, 0.0
    a_at_rest = px[ja, ia] == 0.0 and py[ja, ia] == 0.0
    if a_at_rest and m_a == m_r:
        return False, 0.0, 0.0, 0.0
    x_face = ja == jr
    a_left = ia < ir if x_face else ja < jr
    jf = jr if x_face else (ja if a_left else jr)
    if_ = (ia if a_left else ir) if x_face else ir
    k_face = geo[GEO_FXK, jf, if_] if x_face else geo[GEO_FYK, jf, if_]
    u_in = (ux[ja, ia] if x_face else uy[ja, ia]) * (1.0 if a_left else -1.0)
    if u_in > 0.0 and u_in * u_in > 2.0 * k_face * (m_r - m_a):
        return False, 0.0, 0.0, 0.0
    crit = work[W_CRIT_X, jf, if_] if x_face else work[W_CRIT_Y, jf, if_]
    dn = work[W_DRIVE_X, jf, if_] if x_face else work[W_DRIVE_Y, jf, if_]
    if crit == 0.0 and (dn < 0.0 if a_left else dn > 0.0):
        return False, 0.0, 0.0, 0.0
    p_coef = geo[GEO_FXP, jf, if_] if x_face else geo[GEO_FYP, jf, if_]
    em, eu, et, wm, wu, wt = _reconstruct_cell(m, ux, uy, geo, ja, ia, not x_face, limiter, dry)
    # A's +n face value if A is on the left, its -n face value if on the right; the other side is the wall
    if a_left:
        ml, ul, tl, mr, ur, tr, o_l, o_r = em, eu, et, 0.0, 0.0, 0.0, 1.0, 0.0
    else:
        ml, ul, tl, mr, ur, tr, o_l, o_r = 0.0, 0.0, 0.0, wm, wu, wt, 0.0, 1.0
    fm, fn, ft, _ = _flux_select(ml, ul, tl, mr, ur, tr, ml, mr, o_l, o_r, k_face, p_coef, chi)
    return True, fm, fn, ft


@njit(**NO_NRT)
def _step_holds_row(m, px, py, px_a, py_a, w_a, w_b, ux, uy, geo, work, before, j, a, b, dt, dx, dy, g, curv,
                    curv_force, law, params, dry, limiter, chi, fresh):
    """fresh[j, i] = `_step_holds` of the resting cells i = a..b-1 of row j (P = 0, open, h > h_dry). One call
    per row: as a call per cell, with its twelve arrays, `_step_holds` cost about 300 ns more per cell (numba
    counts the references of each array argument at each call), a third of the first step of a release, and
    inlined into `hold_and_update` it would add 20 s to the cold compile."""
    j = max(j, 1)  # (>= 1 anyway: the max lets LLVM drop numba's wrap-around tests, see `_flux_row`)
    lo, hi = _resting_span(m, px, py, geo, j, a, b, dry)
    for col in range(lo, hi):
        i = max(col, 1)
        if _resting(m, px, py, geo, j, i, dry):
            fresh[j, i] = _step_holds(m, px, py, px_a, py_a, w_a, w_b, ux, uy, geo, work, before, j, i, dt, dx, dy,
                                      g, curv, curv_force, law, params, dry, limiter, chi)


@njit(inline="always", cache=True, error_model="numpy")
def _step_holds(m, px, py, px_a, py_a, w_a, w_b, ux, uy, geo, work, before, j, i, dt, dx, dy, g, curv, curv_force,
                law, params, dry, limiter, chi):
    """1.0 where the resting cell (j, i) (P = 0, h > h_dry) can be a step in the bed for its neighbours in this
    stage (`_step_face`): friction holds it when its faces to the neighbours that would press against it, and
    the faces to the thicker resting neighbours it would press against, carry the step fluxes, and the walls
    and those steps take its push. Its thicker neighbours are taken to hold (their own test decides whether
    they were steps in the stage before, `before`; where that changes, the cell is one stage late). Else 0.0.
    Without this test material at rest that friction cannot hold (the first stage of a release, a
    frictionless layer) would stop its neighbours."""
    xn_w = work[W_FXN, j, i - 1]
    xn_e = work[W_FXN, j, i]
    xt_w = work[W_FXT, j, i - 1]
    xt_e = work[W_FXT, j, i]
    yn_s = work[W_FYN, j - 1, i]
    yn_n = work[W_FYN, j, i]
    yt_s = work[W_FYT, j - 1, i]
    yt_n = work[W_FYT, j, i]
    pressed = 0
    wall_w = geo[GEO_OPEN, j, i - 1] == 0.0
    wall_e = geo[GEO_OPEN, j, i + 1] == 0.0
    wall_s = geo[GEO_OPEN, j - 1, i] == 0.0
    wall_n = geo[GEO_OPEN, j + 1, i] == 0.0
    # per side, first (turn 0): does the neighbour press against the cell (the cell is the step)? Without such a
    # side the cell is no step, and the second test is not made. Then (turn 1), at the other sides: does the cell
    # press against a thicker resting neighbour that was a step in the stage before? (One call site of
    # _step_face; `done` marks the sides decided.)
    done = 0
    for turn in range(2):
        for side in range(4):
            if done & (1 << side):
                continue
            jn = j + (1 if side == 3 else (-1 if side == 2 else 0))
            in_ = i + (1 if side == 1 else (-1 if side == 0 else 0))
            if turn == 0:
                jr, ir, ja, ia = j, i, jn, in_
            elif before[jn, in_] != 0.0 and px[jn, in_] == 0.0 and py[jn, in_] == 0.0:
                jr, ir, ja, ia = jn, in_, j, i
            else:
                continue
            ok, _, fn, ft = _step_face(m, px, py, ux, uy, geo, work, jr, ir, ja, ia, dry, limiter, chi)
            if not ok:
                continue
            done |= 1 << side
            if turn == 0:
                pressed += 1
            pushed = turn == 1  # the step the cell presses against takes its push, as a wall
            if side == 0:
                xn_w, xt_w, wall_w = fn, ft, wall_w or pushed
            elif side == 1:
                xn_e, xt_e, wall_e = fn, ft, wall_e or pushed
            elif side == 2:
                yn_s, yt_s, wall_s = fn, ft, wall_s or pushed
            else:
                yn_n, yt_n, wall_n = fn, ft, wall_n or pushed
        if pressed == 0:
            return 0.0
    qx, qy, g_n = _momentum_of_faces(px_a, py_a, w_a, w_b, px, py, geo, j, i, 0.0, 0.0, m[j, i], dt / dx, dt / dy,
                                     dt, g, curv, curv_force, xn_w, xn_e, xt_w, xt_e, yn_s, yn_n, yt_s, yt_n)
    if (qx > 0.0 and wall_e) or (qx < 0.0 and wall_w):
        qx = 0.0
    if (qy > 0.0 and wall_n) or (qy < 0.0 and wall_s):
        qy = 0.0
    c = geo[GEO_C, j, i]
    proj = geo[GEO_SX, j, i] * qx + geo[GEO_SY, j, i] * qy
    stress = basal_stress(law, params, c * m[j, i], 0.0, g_n)
    if c * math.sqrt(qx * qx + qy * qy + proj * proj) <= w_b * dt * stress:
        return 1.0
    return 0.0


@njit(inline="always", cache=True, error_model="numpy")
def _cell_still(m, px, py, px_a, py_a, w_a, w_b, ux_, uy_, geo, work, j, i, inside, dt, dx, dy, g, curv,
                curv_force, law, params, dry, step_w, step_e, step_s, step_n):
    """How cell (j, i) stands in a stage U_out = w_a U_a + w_b (U + dt L(U)) of `_update_cells_row`: STILL (1) if
    it is closed, a film (h <= h_dry) or at rest (P = 0 exactly); HELD (2) if it moves but the stage's friction
    projection stops it; MOVING (0) otherwise.

    Held: the stage's momentum before the friction projection,

        Q = w_a P_a + w_b (P - dt div F_P - dt m c g_d s),

    with the stage's face fluxes F_P (`compute_fluxes`), g_d = c (g + curv_force U^T H U) and the normal
    gravity g_n of `_update_cells_row`, less any component into a closed neighbour (a wall reacts to any push into
    it, and so does resting material at a step face, step_w / step_e / step_s / step_n: `_step_face`),
    satisfies c |Q|_G <= w_b dt tau_b(h, |V|). Outside the computed box (`inside` false: ghosts and the
    ring around the box, whose fluxes are not computed) only rest counts. This is the rule of the 1D solver
    (core/chute1d.lock_interfaces), with the stage's own momentum update: without it, HLL's momentum fluxes
    keep cells next to a deposit, and cells pushed against a wall, at a steady velocity with no net mass flux
    (the wall cell sees only half the surface gradient), and they never lock."""
    if geo[GEO_OPEN, j, i] == 0.0:
        return STILL
    pxc = px[j, i]
    pyc = py[j, i]
    c = geo[GEO_C, j, i]
    mm = m[j, i]
    h = c * mm
    if h <= dry or (pxc == 0.0 and pyc == 0.0):
        return STILL
    if not inside:
        return MOVING
    s_x = geo[GEO_SX, j, i]
    s_y = geo[GEO_SY, j, i]
    ux = ux_[j, i]
    uy = uy_[j, i]
    qx, qy, g_n = _stage_momentum(px_a, py_a, w_a, w_b, px, py, work, geo, j, i, j - 1, i - 1, ux, uy, mm, dt / dx,
                                  dt / dy, dt, g, curv, curv_force)
    if (qx > 0.0 and (step_e or geo[GEO_OPEN, j, i + 1] == 0.0)) or (qx < 0.0 and (step_w or geo[GEO_OPEN, j, i - 1]
                                                                                       == 0.0)):
        qx = 0.0
    if (qy > 0.0 and (step_n or geo[GEO_OPEN, j + 1, i] == 0.0)) or (qy < 0.0 and (step_s or geo[GEO_OPEN, j - 1, i]
                                                                                       == 0.0)):
        qy = 0.0
    proj = s_x * qx + s_y * qy
    pu = s_x * ux + s_y * uy
    stress = basal_stress(law, params, h, math.sqrt(ux * ux + uy * uy + pu * pu), g_n)
    if c * math.sqrt(qx * qx + qy * qy + proj * proj) <= w_b * dt * stress:
        return HELD
    return MOVING


@njit(inline="always", cache=True, error_model="numpy")
def _still_flag(m, px, py, px_a, py_a, w_a, w_b, geo, work, jc, i, js, iw, rx, ry, dt, g, curv, curv_force, params,
                dry, wall_w, wall_e, wall_s, wall_n):
    """`_cell_still` of the computed cell (jc, i) for Coulomb friction, without branches (`_still_row`), given
    which of its faces hold it as a wall (a closed neighbour, or a step face marked in this stage)."""
    open_ = geo[GEO_OPEN]
    c = geo[GEO_C, jc, i]
    mm = m[jc, i]
    h = c * mm
    s_x = geo[GEO_SX, jc, i]
    s_y = geo[GEO_SY, jc, i]
    ux = work[W_UX, jc, i]
    uy = work[W_UY, jc, i]
    qx, qy, g_n = _stage_momentum(px_a, py_a, w_a, w_b, px, py, work, geo, jc, i, js, iw, ux, uy, mm, rx, ry, dt, g,
                                  curv, curv_force)
    # every value loaded before it is tested, and the tests combined with & and |: a load behind a short-circuit
    # `and` is conditional, which LLVM vectorises as a masked load
    pxc = px[jc, i]
    pyc = py[jc, i]
    qx = 0.0 if ((qx > 0.0) & wall_e) | ((qx < 0.0) & wall_w) else qx
    qy = 0.0 if ((qy > 0.0) & wall_n) | ((qy < 0.0) & wall_s) else qy
    proj = s_x * qx + s_y * qy
    stress = coulomb.basal_stress(params, h, 0.0, g_n)  # Coulomb's stress does not depend on the speed
    held = c * math.sqrt(qx * qx + qy * qy + proj * proj) <= w_b * dt * stress
    at_rest = (open_[jc, i] == 0.0) | (h <= dry) | ((pxc == 0.0) & (pyc == 0.0))
    return STILL if at_rest else (HELD if held else MOVING)


@njit(**KERNEL)
def _still_row(m, px, py, px_a, py_a, w_a, w_b, geo, work, j, a, b, dt, dx, dy, g, curv, curv_force, params, dry,
               steps):
    """`_cell_still` of the computed cells a..b-1 of row j into work[W_STILL], for Coulomb friction, with the same
    arithmetic but without branches, so that the loop vectorises (the still flags 1.4x faster at 600 x 600, order
    1). steps (a state with resting material): the step faces marked in this stage (STEP_NEW_* in W_LX / W_LY)
    hold a cell as walls do; a second loop, so that the flow without resting material reads no lock planes. With
    resting material on real terrain (avaKot at t = 65 s) the pass took 0.36 ms on the per-cell path, 0.25 ms so."""
    still = work[W_STILL]
    open_ = geo[GEO_OPEN]
    rx = dt / dx
    ry = dt / dy
    jc = np.uint64(j)
    js = np.uint64(j - 1)
    jn = np.uint64(j + 1)
    if steps:
        lx = work[W_LX]
        ly = work[W_LY]
        for k in range(b - a):
            i = np.uint64(a + k)
            iw = np.uint64(a + k - 1)
            ie = np.uint64(a + k + 1)
            wall_w = (open_[jc, iw] == 0.0) | (lx[jc, iw] == STEP_NEW_RIGHT)
            wall_e = (open_[jc, ie] == 0.0) | (lx[jc, i] == STEP_NEW_LEFT)
            wall_s = (open_[js, i] == 0.0) | (ly[js, i] == STEP_NEW_RIGHT)
            wall_n = (open_[jn, i] == 0.0) | (ly[jc, i] == STEP_NEW_LEFT)
            still[jc, i] = _still_flag(m, px, py, px_a, py_a, w_a, w_b, geo, work, jc, i, js, iw, rx, ry, dt, g, curv,
                                       curv_force, params, dry, wall_w, wall_e, wall_s, wall_n)
    else:
        for k in range(b - a):
            # unsigned indices: no wrap-around test per access (see `_flux_row`)
            i = np.uint64(a + k)
            iw = np.uint64(a + k - 1)
            ie = np.uint64(a + k + 1)
            still[jc, i] = _still_flag(m, px, py, px_a, py_a, w_a, w_b, geo, work, jc, i, js, iw, rx, ry, dt, g, curv,
                                       curv_force, params, dry, open_[jc, iw] == 0.0, open_[jc, ie] == 0.0,
                                       open_[js, i] == 0.0, open_[jn, i] == 0.0)


@njit(**NO_NRT)
def _hold_face(crit, dn, still_1, still_2, o1, o2, p1, p2, u1, u2, t1, t2, f, fn, ft, chi):
    """Lock flag and fluxes of a face where friction decides them: (lock, f_m, f_n, f_t).

    crit, dn: the static criterion of the face and the normal component of its driving acceleration
    (`_criterion_x` / `_criterion_y`); still_*, o*: the cells' flags of `_cell_still` and open flags; p*, u*,
    t*: their momentum normal to the face and film velocities (normal, transverse); f, fn, ft: the face's HLL
    fluxes. A face is locked when the criterion holds and neither cell moves. Otherwise the mass flux is
    decided by the driving in two cases:

    - between two cells that do not move, across a face where the criterion fails: no mass moves against
      the driving (HLL's dam-break diffusion would shed mass from the toe of a deposit up the slope, from
      where it slides back down, again and again);
    - where HLL sends mass against the velocities of both cells and against the driving (u1 > 0, u2 >= 0,
      dn > 0 and f < 0, or the mirror image): the flux is the donor's upwind flux; material that gravity and
      the surface gradient push one way, and that moves that way, does not shed mass the other way. The
      momentum fluxes change by the momentum that mass carries (chi (f_new - f) u_n, and the transverse
      momentum upwinded again).

    Without these, HLL's diffusion pushes mass back out of a thick, slow or resting cell as fast as its
    moving neighbour brings it: a discrete steady state with a velocity but no net mass flux, which never
    stops (the deposit creep of issue 9). Each change replaces the one flux of a face, so mass stays
    conservative to round-off, and a flux is only cut to zero or replaced by the donor's upwind flux, which
    keeps h >= 0 under the CFL step. (The 1D solver also gives the flux into material held as a whole the
    moving side's upwind flux; here that rule stops the first-order deposits too, but it flattens the 2D
    coupled-erosion heap by 2 degrees, so it is not used: docs/solver2d.md.)"""
    if o1 == 0.0 or o2 == 0.0:
        # a wall: its flux already reflects
        return (crit if still_1 != MOVING and still_2 != MOVING else 0.0), f, fn, ft
    if still_1 != MOVING and still_2 != MOVING:
        if crit == 0.0 and f * dn < 0.0:
            return 0.0, 0.0, fn, ft  # neither moves: mass starts to move only the way the driving points
        return crit, f, fn, ft
    if f < 0.0 and u1 > 0.0 and u2 >= 0.0 and dn > 0.0:
        f_new = p1
        u_mov = u1
        t_mov = t1
    elif f > 0.0 and u2 < 0.0 and u1 <= 0.0 and dn < 0.0:
        f_new = p2
        u_mov = u2
        t_mov = t2
    else:
        return 0.0, f, fn, ft
    t_up = t1 if f >= 0.0 else t2
    return 0.0, f_new, fn + chi * (f_new - f) * u_mov, ft + chi * (f_new * t_mov - f * t_up)


@njit(inline="always", cache=True, error_model="numpy")
def _against(f, u1, u2):
    """True where the mass flux f runs against the normal velocities of both cells (see `_hold_face`)."""
    return (f < 0.0 and u1 > 0.0 and u2 >= 0.0) or (f > 0.0 and u2 < 0.0 and u1 <= 0.0)


@njit(inline="always", cache=True, error_model="numpy")
def _dry_face(m, geo, j1, i1, j2, i2, dry):
    """True where no material on either side of the face between cells 1 and 2 is thicker than h_dry (a closed
    side mirrors the open one, as in `_thick`): the face's criterion holds trivially (`_lock`) and `_hold_face`
    locks it and keeps its fluxes, so `hold_and_update` skips both (dry cells in the box cost no criterion)."""
    if geo[GEO_OPEN, j1, i1] == 0.0 and geo[GEO_OPEN, j2, i2] == 0.0:
        return True
    return _thick(m, geo, j1, i1, j2, i2) <= dry and _thick(m, geo, j2, i2, j1, i1) <= dry


@njit(**NO_NRT)
def _planar_flag(sx, sy, j, i):
    """W_PLANAR of cell (j, i): 1.0 if its four neighbours share its slope (`_same_slope`), else 2.0 (all four are
    inside the geometry's halo)."""
    s_x = sx[j, i]
    s_y = sy[j, i]
    same = (_same_slope(sx[j, i - 1], sy[j, i - 1], s_x, s_y)
            and _same_slope(sx[j, i + 1], sy[j, i + 1], s_x, s_y)
            and _same_slope(sx[j - 1, i], sy[j - 1, i], s_x, s_y)
            and _same_slope(sx[j + 1, i], sy[j + 1, i], s_x, s_y))
    return 1.0 if same else 2.0


@njit(inline="always", cache=True, error_model="numpy")
def _planar_counts(planar, open_, jc, a, b):
    """(bent, unknown): the open cells a..b-1 of row jc with W_PLANAR 2 (a slope break) and 0 (not visited yet),
    without branches."""
    bent = 0
    unknown = 0
    for k in range(b - a):
        i = np.uint64(a + k)  # unsigned: no wrap-around test per access (see `_flux_row`)
        flag = planar[jc, i]
        is_open = open_[jc, i] != 0.0
        unknown += 1 if (flag == 0.0) & is_open else 0
        bent += 1 if (flag == 2.0) & is_open else 0
    return bent, unknown


@njit(**KERNEL)
def _turn_row(lx, ly, fxm, fym, ux, uy, sx, sy, open_, planar, turn_x, turn_y, j, a, b, rx, ry, chi):
    """The slope-break momentum (x, y) over w_b of the cells a..b-1 of row j in a stage, into turn_x / turn_y:
    `_turn_inflow` of the mass fluxes of each cell's four faces (`_cell_mass_fluxes`; rx = dt/dx, ry = dt/dy),
    the pairs of faces summed first, so that a mirrored or transposed stencil rounds alike. Only the open cells
    whose neighbours have other slopes (W_PLANAR 2) take it on the general path of `_update_cells_row`; the flags
    are set at the first visit (`_planar_flag`). Returns the number of those cells. A row without them is skipped
    (its W_TX / W_TY keep older values, which nothing reads); in the others every cell is computed, without
    branches (`_turn_inflow`), so that the loop vectorises, and the cells whose neighbours share their slope get
    +0.0 (every face's inflow is zero: `_same_slope`), which the common path of `_update_row` adds. A row
    function, called by `hold_and_update`: one compiled copy, one call per row."""
    j = max(j, 1)  # (>= 1 anyway: the max lets LLVM drop numba's wrap-around tests, see `_flux_row`)
    jc = np.uint64(j)
    # the flags counted as they are (`_planar_counts`, vectorised); where the row has open cells not visited yet,
    # their flags are set first (`_planar_flag`; that loop, with its calls and stores, does not vectorise: run on
    # every row it cost real terrain some 2.5 ns a cell, most rows having no cell left to flag) and counted again
    bent, unknown = _planar_counts(planar, open_, jc, a, b)
    if unknown > 0:
        for col in range(a, b):
            i = max(col, 1)
            if planar[j, i] == 0.0 and open_[j, i] != 0.0:
                planar[j, i] = _planar_flag(sx, sy, j, i)
        bent, _ = _planar_counts(planar, open_, jc, a, b)
    if bent == 0:
        return 0
    js = np.uint64(j - 1)
    jn = np.uint64(j + 1)
    for k in range(b - a):
        # unsigned indices: no wrap-around test per access (see `_flux_row`)
        i = np.uint64(a + k)
        iw = np.uint64(a + k - 1)
        ie = np.uint64(a + k + 1)
        s_x = sx[jc, i]
        s_y = sy[jc, i]
        f_w, f_e, f_s, f_n = _cell_mass_fluxes(lx, ly, fxm, fym, jc, i, js, iw)
        wx, wy = _turn_inflow(f_w, ux[jc, iw], uy[jc, iw], sx[jc, iw], sy[jc, iw], s_x, s_y)
        ex, ey = _turn_inflow(-f_e, ux[jc, ie], uy[jc, ie], sx[jc, ie], sy[jc, ie], s_x, s_y)
        tsx, tsy = _turn_inflow(f_s, ux[js, i], uy[js, i], sx[js, i], sy[js, i], s_x, s_y)
        tnx, tny = _turn_inflow(-f_n, ux[jn, i], uy[jn, i], sx[jn, i], sy[jn, i], s_x, s_y)
        turn_x[jc, i] = chi * (rx * (wx + ex) + ry * (tsx + tnx))
        turn_y[jc, i] = chi * (rx * (wy + ey) + ry * (tsy + tny))
    return bent


@njit(**NO_NRT)
def _still_cells_row(m, px, py, px_a, py_a, w_a, w_b, geo, work, j, a, b, ca, cb, skip_inside, any_rest, dt, dx, dy, g,
                     curv, curv_force, law, params, dry):
    """`_cell_still` of the cells a..b-1 of row j into work[W_STILL] (the computed cells ca..cb-1 and the ring
    around them; with skip_inside, only the ring, `_still_row` having done the others), with the step faces
    marked in this stage (STEP_NEW_*) as walls where any_rest. One call per row."""
    j = max(j, 1)  # (>= 1 anyway: the max lets LLVM drop numba's wrap-around tests, see `_flux_row`)
    still = work[W_STILL]
    lx = work[W_LX]
    ly = work[W_LY]
    skip = skip_inside and cb > ca
    for part in range(2):
        # with skip_inside, only the cells before and after the computed ones (a loop over the whole row that
        # skipped the inside cells cost 1.3 ns a cell of the row, most of what `_still_row` costs)
        if skip:
            lo, hi = (a, min(ca, b)) if part == 0 else (max(cb, a), b)
        else:
            lo, hi = (a, b) if part == 0 else (b, b)
        for col in range(lo, hi):
            i = max(col, 1)
            inside = i >= ca and i < cb  # (never with skip_inside: the loops above miss the computed cells)
            step_w = step_e = step_s = step_n = False
            if any_rest and inside:
                step_w = lx[j, i - 1] == STEP_NEW_RIGHT
                step_e = lx[j, i] == STEP_NEW_LEFT
                step_s = ly[j - 1, i] == STEP_NEW_RIGHT
                step_n = ly[j, i] == STEP_NEW_LEFT
            still[j, i] = _cell_still(m, px, py, px_a, py_a, w_a, w_b, work[W_UX], work[W_UY], geo, work, j, i,
                                      inside, dt, dx, dy, g, curv, curv_force, law, params, dry, step_w, step_e, step_s,
                                      step_n)


@njit(**KERNEL)
def _step_flags_row(m, px, py, geo, work, j, a, b, dry):
    """The first part of `_step_faces_row` on the cells a..b-1 of row j (j >= 1, a >= 1), without branches, so that
    the loop vectorises: work[W_STEP] = work[W_STEP_ALT] on the wet cells at rest, 0 on the others (kept where it
    is 0 already). Returns the offsets from a of the first and the last wet cell with a neighbour at rest whose
    W_STEP_ALT flag is set, the cells whose faces `_step_faces_row` tests (n and -1 if none)."""
    open_ = geo[GEO_OPEN]
    cc = geo[GEO_C]
    step = work[W_STEP]
    fresh = work[W_STEP_ALT]
    jc = np.uint64(j)
    js = np.uint64(j - 1)
    jn = np.uint64(j + 1)
    n = b - a
    first = n
    last = -1
    for k in range(n):
        # unsigned indices: no wrap-around test per access (see `_flux_row`); every value loaded before it is
        # tested, and the tests combined with & and | (a load behind a short-circuit test is a masked load)
        i = np.uint64(a + k)
        iw = np.uint64(a + k - 1)
        ie = np.uint64(a + k + 1)
        wet = (open_[jc, i] != 0.0) & (cc[jc, i] * m[jc, i] > dry)
        at_rest = wet & (px[jc, i] == 0.0) & (py[jc, i] == 0.0)
        s = step[jc, i]
        step[jc, i] = fresh[jc, i] if at_rest else (0.0 if s != 0.0 else s)
        press = wet & (((px[jc, iw] == 0.0) & (py[jc, iw] == 0.0) & (fresh[jc, iw] != 0.0))
                       | ((px[jc, ie] == 0.0) & (py[jc, ie] == 0.0) & (fresh[jc, ie] != 0.0))
                       | ((px[js, i] == 0.0) & (py[js, i] == 0.0) & (fresh[js, i] != 0.0))
                       | ((px[jn, i] == 0.0) & (py[jn, i] == 0.0) & (fresh[jn, i] != 0.0)))
        first = min(first, k if press else n)
        last = max(last, k if press else -1)
    return first, last


@njit(**NO_NRT)
def _step_faces_row(m, px, py, geo, work, j, a, b, dry, limiter, chi):
    """For the cells a..b-1 of row j in a state with resting material (`hold_and_update`): the step flag of each
    resting cell (`_resting`) copied from work[W_STEP_ALT] (`_step_holds`) into work[W_STEP] (zero on the other
    cells), and at each face of a wet cell to a resting neighbour whose flag is set and that is a step for it
    (`_step_face`), the wall flux and the mark STEP_NEW_LEFT / STEP_NEW_RIGHT (the side of the pressed cell) in
    the lock plane. One call per row."""
    j = max(j, 1)  # (>= 1 anyway: the max lets LLVM drop numba's wrap-around tests, see `_flux_row`)
    open_ = geo[GEO_OPEN]
    fresh = work[W_STEP_ALT]
    ux = work[W_UX]
    uy = work[W_UY]
    # the flags of every cell, and the span of the cells that press on a resting neighbour with its flag set, on
    # a branch-free path; the loop below visits only those (on avaKot's runout this pass cost 11.5 ns a cell of
    # the box, most of them moving cells whose four neighbours it tested one by one)
    first, last = _step_flags_row(m, px, py, geo, work, j, a, b, dry)
    for col in range(a + first, a + last + 1):
        i = max(col, 1)
        wet = open_[j, i] != 0.0 and geo[GEO_C, j, i] * m[j, i] > dry
        if not wet:
            continue
        for side in range(4):  # west, east, south, north
            jn = j + (1 if side == 3 else (-1 if side == 2 else 0))
            in_ = i + (1 if side == 1 else (-1 if side == 0 else 0))
            if px[jn, in_] != 0.0 or py[jn, in_] != 0.0 or fresh[jn, in_] == 0.0:
                continue
            ok, fm, fn, ft = _step_face(m, px, py, ux, uy, geo, work, jn, in_, j, i, dry, limiter, chi)
            if not ok:
                continue
            # the face, and the side of it the pressed cell is on
            jf = min(j, jn)
            if_ = min(i, in_)
            mark = STEP_NEW_LEFT if side % 2 == 1 else STEP_NEW_RIGHT
            w_m, w_n, w_t, w_l = (W_FXM, W_FXN, W_FXT, W_LX) if side < 2 else (W_FYM, W_FYN, W_FYT, W_LY)
            work[w_m, jf, if_], work[w_n, jf, if_], work[w_t, jf, if_], work[w_l, jf, if_] = fm, fn, ft, mark


@njit(**KERNEL)
def _open_faces_row(still_1, still_2, f, u_1, u_2, lock, a, b, shift, marks):
    """The first case of `_held_row` on the faces a..b-1 of a row, without branches, so that the loop vectorises:
    face i, between cell i of the rows still_1, u_1 and cell i + shift of still_2, u_2 (still flags, film velocity
    normal to the face), with mass flux f[i], is open (lock[i] = 0) when both cells move (MOVING) and f does not
    run against them both (`_against`), unless (marks: a state with resting material) it carries a step mark of
    this stage (STEP_NEW_*), which `_held_row` turns into STEP_*; lock[i] of the other faces is kept.
    Returns (left, first, last): the number of other faces, which `_held_row` then decides, and the offsets from
    a of the first and the last open face (b - a and -1 if none). In a flow the other faces are mostly the
    dry and resting cells at the ends of the row, outside first..last."""
    n = b - a
    left = 0
    first = n
    last = -1
    for k in range(n):
        # unsigned indices: no wrap-around test per access (see `_flux_row`)
        i = np.uint64(a + k)
        c = np.uint64(a + k + shift)
        fi = f[i]
        u1 = u_1[i]
        u2 = u_2[c]
        lk = lock[i]
        # (& and |, not and / or: a load behind a short-circuit test is conditional, a masked load in SIMD)
        against = ((fi < 0.0) & (u1 > 0.0) & (u2 >= 0.0)) | ((fi > 0.0) & (u2 < 0.0) & (u1 <= 0.0))
        marked = marks & (lk >= STEP_NEW_LEFT) & (lk < STEP_LEFT)
        is_open = (still_1[i] == MOVING) & (still_2[c] == MOVING) & (not against) & (not marked)
        lock[i] = 0.0 if is_open else lk
        left += 0 if is_open else 1
        first = min(first, k if is_open else n)
        last = max(last, k if is_open else -1)
    return left, first, last


@njit(**NO_NRT)
def _held_row(m, px, py, geo, work, j, a, b, y_face, any_rest, dx, dy, kk, g, law, params, dry, chi):
    """The held test of `hold_and_update` at the y-faces (j, a..b-1) if y_face, else at the x-faces (j, a..b-1): the
    lock flag of each face in work[W_LY] / work[W_LX] and, where friction decides them, its fluxes
    (`_hold_face`). A step face marked in this stage (STEP_NEW_*) becomes STEP_*; a face between two moving cells
    whose mass flux does not run against them both is open, and so is a face with one moving cell where the flux
    does not run against them both or a side is closed (`_hold_face` reads no criterion there); a dry face is
    locked; else the static criterion decides, read from the planes of `_rest_criteria_row` at faces with a
    resting cell on a side (any_rest), computed (`_face_criterion`) at the others. One call per row and
    direction. On avaKot at t = 65 s (one thread) the held test took 0.64-0.65 ms with the criterion at those
    faces, 0.32-0.42 ms without."""
    j = max(j, 1)  # (>= 1 anyway: the max lets LLVM drop numba's wrap-around tests, see `_flux_row`)
    jn = j + 1 if y_face else j
    di = 0 if y_face else 1
    still = work[W_STILL]
    open_ = geo[GEO_OPEN]
    lock = work[W_LY] if y_face else work[W_LX]
    f_m = work[W_FYM] if y_face else work[W_FXM]
    f_n = work[W_FYN] if y_face else work[W_FXN]
    f_t = work[W_FYT] if y_face else work[W_FXT]
    crit_plane = work[W_CRIT_Y] if y_face else work[W_CRIT_X]
    drive_plane = work[W_DRIVE_Y] if y_face else work[W_DRIVE_X]
    p_n = py if y_face else px  # the momentum and film velocity normal to the face, and the transverse velocity
    u_n = work[W_UY] if y_face else work[W_UX]
    u_t = work[W_UX] if y_face else work[W_UY]
    if b <= a:
        return
    # the open faces between moving cells first, on the branch-free path of `_open_faces_row`; the loop below
    # then visits the faces before the first and after the last open one, and those between only if some of
    # them are not open (it would give the open faces the same lock, 0)
    left, first, last = _open_faces_row(still[j], still[jn], f_m[j], u_n[j], u_n[jn], lock[j], a, b, di, any_rest)
    inner = left - first - (b - a - 1 - last)  # the faces between the first and last open face that are not open
    whole = first == b - a or inner > 0  # (no open face, or other faces between them: the loop visits them all)
    for part in range(2):
        if whole:
            lo, hi = (a, b) if part == 0 else (b, b)
        else:
            lo, hi = (a, a + first) if part == 0 else (a + last + 1, b)
        for col in range(lo, hi):
            i = max(col, 1)
            i_n = i + di
            if any_rest and lock[j, i] >= STEP_NEW_LEFT:
                if lock[j, i] < STEP_LEFT:
                    lock[j, i] += STEP_LEFT - STEP_NEW_LEFT
                    continue
            s1 = still[j, i]
            s2 = still[jn, i_n]
            f = f_m[j, i]
            if (s1 == MOVING or s2 == MOVING) and (not _against(f, u_n[j, i], u_n[jn, i_n]) or open_[j, i] == 0.0
                                                   or open_[jn, i_n] == 0.0):
                # a cell moves, and f does not run against them both or (one cell moving: a moving cell is open)
                # a side is closed: `_hold_face` opens the face and keeps its fluxes whatever its criterion and
                # driving, which are not computed (with one moving cell, on real terrain most of the faces this
                # loop visits: a flow's margins, beside cells no thicker than h_dry)
                lock[j, i] = 0.0
                continue
            if _dry_face(m, geo, j, i, jn, i_n, dry):
                lock[j, i] = 1.0
                continue
            if any_rest and _beside_rest(m, px, py, geo, j, i, jn, i_n, dry):
                crit = crit_plane[j, i]
                dn = drive_plane[j, i]
            else:
                crit, dn = _face_criterion(m, geo, j, i, y_face, dx, dy, kk, g, law, params, dry)
            lock[j, i], f_m[j, i], f_n[j, i], f_t[j, i] = _hold_face(
                crit, dn, s1, s2, open_[j, i], open_[jn, i_n], p_n[j, i], p_n[jn, i_n], u_n[j, i], u_n[jn, i_n],
                u_t[j, i], u_t[jn, i_n], f, f_n[j, i], f_t[j, i], chi)


@njit(inline="always", cache=True, error_model="numpy")
def _curvature_flags(par):
    """(curv, curv_force) of par[P_CURV]: 1.0 where U^T H U enters the normal stress of the friction (P_CURV >= 1)
    / the constraint force too (P_CURV >= 2), else 0.0."""
    return 1.0 if par[P_CURV] >= 1.0 else 0.0, 1.0 if par[P_CURV] >= 2.0 else 0.0


@njit(inline="always", cache=True, error_model="numpy")
def _still_flags_row(m, px, py, px_a, py_a, w_a, w_b, geo, work, box, spans, j, law, params, any_rest, dt, dx, dy, g,
                     curv, curv_force, dry, common_paths):
    """The still flags (`_cell_still`, into work[W_STILL]) of row j of the box plus one: under Coulomb friction,
    the computed cells on the branch-free path of `_still_row` (with the stage's step faces where the state holds
    resting material; unless common_paths is false, for tests), the ring cells around them by `_still_cells_row`;
    under the other laws every cell by `_still_cells_row`. One call per row (the pass S of `hold_and_update`)."""
    nx = m.shape[1]
    ca, cb = _cell_span(spans, box, j)
    ra, rb = _span(spans, SPAN_RING, j, max(box[2] - 1, 1), min(box[3] + 1, nx - 1))
    common = common_paths and law == COULOMB and cb > ca
    if common:
        _still_row(m, px, py, px_a, py_a, w_a, w_b, geo, work, j, ca, cb, dt, dx, dy, g, curv, curv_force, params, dry,
                   any_rest)
    _still_cells_row(m, px, py, px_a, py_a, w_a, w_b, geo, work, j, ra, rb, ca, cb, common, any_rest, dt, dx, dy, g,
                     curv, curv_force, law, params, dry)


@njit(inline="always", cache=True, error_model="numpy")
def _held_faces_row(m, px, py, geo, work, box, spans, j, x_faces, y_faces, any_rest, dx, dy, kk, g, law, params, dry,
                    chi):
    """The held test (`_held_row`) of the x-faces of row j of the box (x_faces; the faces of its computed cells
    and the one west of them) and of the y-faces between rows j and j + 1 (y_faces; over the computed cells of
    both rows). One call per row (the pass H of `hold_and_update`)."""
    ca, cb = _cell_span(spans, box, j)
    if x_faces and j >= box[0] and cb > ca:
        _held_row(m, px, py, geo, work, j, ca - 1, cb, False, any_rest, dx, dy, kk, g, law, params, dry, chi)
    if y_faces:
        na, nb = _cell_span(spans, box, j + 1)
        ya, yb = _hull(ca, cb, na, nb, na, nb)
        _held_row(m, px, py, geo, work, j, ya, yb, True, any_rest, dx, dy, kk, g, law, params, dry, chi)


@njit(inline="always", cache=True, error_model="numpy")
def _common_cell(m_a, px_a, py_a, m_b, px_b, py_b, w_a, w_b, geo, work, jc, i, js, iw, rx, ry, dt, g, curv, curv_force,
                 level, tau, mu, bent_row, dry):
    """(m, px, py) after the stage of cell (jc, i) on the common path of `_update_row`, whether the cell is common
    (it moves, see `_update_row`, and is at least 10^4 h_dry thick after the stage), and whether it is a film (it
    moves but is thinner: `_update_cells_row` bounds its speed, and tests the bound on these values first).

    bent_row (a literal, from `_update_row`'s calls of `_common_cells`): the row has cells with a slope break, and
    `_turn_row` wrote W_TX / W_TY for every cell of it, +0.0 for the cells without one; the slope-break momentum
    w_b W_TX is then added to every cell, as `_update_cells_row` adds it to those with one (adding +0.0 changes no
    value, only a momentum component of -0.0 would become +0.0). The add is unconditional: a select between the
    two sums stopped LLVM from vectorising the loop (2.3x slower)."""
    f_w = work[W_FXM, jc, iw]
    f_e = work[W_FXM, jc, i]
    f_s = work[W_FYM, js, i]
    f_n = work[W_FYM, jc, i]
    mb = m_b[jc, i]
    m_stage = mb - (rx * (f_e - f_w) + ry * (f_n - f_s))
    m_new = w_a * m_a[jc, i] + w_b * m_stage
    m_src = mb + level * (m_stage - mb)
    c = geo[GEO_C, jc, i]
    s_x = geo[GEO_SX, jc, i]
    s_y = geo[GEO_SY, jc, i]
    qx, qy, g_n = _stage_momentum(px_a, py_a, w_a, w_b, px_b, py_b, work, geo, jc, i, js, iw, work[W_UX, jc, i],
                                  work[W_UY, jc, i], m_src, rx, ry, dt, g, curv, curv_force)
    if bent_row:
        qx += w_b * work[W_TX, jc, i]
        qy += w_b * work[W_TY, jc, i]
    proj = s_x * qx + s_y * qy
    q_mag = math.sqrt(qx * qx + qy * qy + proj * proj)
    target = c * q_mag
    s_new = target - tau * mu * g_n * c * m_src
    ratio = s_new / target
    qx_new = qx * ratio
    qy_new = qy * ratio
    # (& and |, not and / or: a load behind a short-circuit test is conditional, a masked load in SIMD; a MOVING
    # cell is open: `_cell_still`)
    open_faces = ((work[W_LX, jc, iw] == 0.0) & (work[W_LX, jc, i] == 0.0) & (work[W_LY, js, i] == 0.0)
                  & (work[W_LY, jc, i] == 0.0))
    moving = ((m_stage >= 0.0) & (work[W_STILL, jc, i] == MOVING) & open_faces & (q_mag > 0.0) & (s_new >= 0.0)
              & (m_src > 0.0) & (m_new * c > dry) & (m_new >= 0.0) & ((qx_new != 0.0) | (qy_new != 0.0))
              & is_finite(m_new) & is_finite(qx_new) & is_finite(qy_new))
    thick = m_new * c >= 1e4 * dry
    return m_new, qx_new, qy_new, moving & thick, moving & (not thick)


@njit(**KERNEL)
def _update_row(m_a, px_a, py_a, m_b, px_b, py_b, w_a, w_b, geo, work, j, a, b, rx, ry, dt, g, curv, curv_force,
                level, tau, mu, bent_row, dry, m_out, px_out, py_out, general):
    """The common case of `_update_cells_row` for the cells a..b-1 of row j, with the same arithmetic but without
    branches, so that the loop vectorises (the update 2.1x faster at 600 x 600, order 1): in a Coulomb run
    (friction coefficient mu), an open cell that moves (W_STILL MOVING) with its four faces unlocked, which
    friction does not stop in the stage, with h >= 0 and a finite state that still moves (`_common_cell`), thicker
    than 10^4 h_dry after the stage, the slope-break momentum included where the row has a slope break
    (bent_row, from `_turn_row`). It writes (m, px, py)_out as `_update_cells_row` does and general[i] = 0 for
    these cells, 2 for the films (moving but thinner than 10^4 h_dry), else 1: `_update_cells_row` computes those
    on its general path, which overwrites the outputs (and counts the resting and the bad cells; a common cell is
    neither), and first tests a film's speed bound on the values written here. Returns the number of cells
    a..b-1 left to the general path. Two compiled copies of the loop (`_common_cells`), with and without the
    slope-break momentum: rows without a slope break (a plane), and every row under `slope_break =
    "map_velocity"`, run the one that reads no W_TX / W_TY."""
    # (the literal True / False of each call folds the slope-break add in or out of the inlined loop)
    if bent_row:
        return _common_cells(m_a, px_a, py_a, m_b, px_b, py_b, w_a, w_b, geo, work, j, a, b, rx, ry, dt, g, curv,
                             curv_force, level, tau, mu, True, dry, m_out, px_out, py_out, general)
    return _common_cells(m_a, px_a, py_a, m_b, px_b, py_b, w_a, w_b, geo, work, j, a, b, rx, ry, dt, g, curv,
                         curv_force, level, tau, mu, False, dry, m_out, px_out, py_out, general)


@njit(inline="always", cache=True, error_model="numpy")
def _common_cells(m_a, px_a, py_a, m_b, px_b, py_b, w_a, w_b, geo, work, j, a, b, rx, ry, dt, g, curv, curv_force,
                  level, tau, mu, bent_row, dry, m_out, px_out, py_out, general):
    """The loop of `_update_row` over the cells a..b-1 of row j (bent_row a literal: see `_common_cell`): general[i]
    = 0 for the common cells, 2 for the films, else 1. Returns the number of cells not common."""
    jc = np.uint64(j)
    js = np.uint64(j - 1)
    left = 0
    for k in range(b - a):
        # unsigned indices: no wrap-around test per access (see `_flux_row`)
        i = np.uint64(a + k)
        m_new, qx_new, qy_new, common, film = _common_cell(m_a, px_a, py_a, m_b, px_b, py_b, w_a, w_b, geo, work, jc,
                                                           i, js, np.uint64(a + k - 1), rx, ry, dt, g, curv,
                                                           curv_force, level, tau, mu, bent_row, dry)
        m_out[jc, i] = m_new
        px_out[jc, i] = qx_new
        py_out[jc, i] = qy_new
        # (the code by arithmetic on the exclusive flags: a chain of selects stopped the loop from vectorising)
        general[i] = 1 - np.int64(common) + np.int64(film)
        left += 1 - np.int64(common)
    return left


@njit(inline="always", cache=True, error_model="numpy")
def _clear_cells(m_out, px_out, py_out, j, a, b):
    """Zero state in the cells a..b-1 of row j (the cells of the box outside the computed ones, which the next stage
    reads as dry at rest)."""
    for i in range(a, b):
        m_out[j, i] = 0.0
        px_out[j, i] = 0.0
        py_out[j, i] = 0.0


@njit(inline="always", cache=True, error_model="numpy")
def _speed_and_bound(m_b, ux, uy, geo, j, i, qx, qy, m_new, dt, g, kg):
    """(|V|, bound) of cell (j, i) after the stage, for the speed bound of thin layers in `_update_cells_row`: the
    bed-tangent speed of the momentum (qx, qy) over m_new, and the cell's own bound |V| + 2 sqrt(K g c h) + g dt
    (`_char_speed` of the stage's state m_b, film velocities ux, uy)."""
    proj = geo[GEO_SX, j, i] * qx + geo[GEO_SY, j, i] * qy
    v_new = math.sqrt(qx * qx + qy * qy + proj * proj) / m_new
    return v_new, _char_speed(m_b, ux, uy, geo, j, i, kg) + g * dt


@njit(inline="always", cache=True, error_model="numpy")
def _update_cells_row(m_a, px_a, py_a, m_b, px_b, py_b, w_a, w_b, dt, geo, work, box, par, law, params, m_out,
                      px_out, py_out, spans, j, bent_row, common_paths):
    """The stage U_out = w_a U_a + w_b (U_b + dt L(U_b)) with the implicit friction projection on row j of the box
    (the pass U of `hold_and_update`), from the fluxes, locks and film velocities of `compute_fluxes(U_b)` and
    the held test. The common cells of the row (moving, unlocked, Coulomb, thick) go through the branch-free row
    function `_update_row`, the others through the general loop below; both give the same bits. Updates the
    computed cells of `set_spans` (SPAN_CELLS); the other cells of the row within SPAN_READ, which the next stage
    reads, are dry at rest and get zeros. bent_row: `_turn_row` found cells with a slope break in the row (and
    wrote W_TX / W_TY for all its cells). common_paths false (tests) sends every cell to the general loop.
    Returns (bad, resting): the number of cells with h < 0 beyond round-off plus 10^9 per non-finite value, and
    the number of wet cells at rest (P = 0) after the stage."""
    i0, i1 = box[2], box[3]
    dx = par[P_DX]
    dy = par[P_DY]
    dry = par[P_DRY]
    level = par[P_LEVEL]
    g = par[P_G]
    curv, curv_force = _curvature_flags(par)
    kg = par[P_K] * g
    turn = par[P_TURN] != 0.0
    rx = dt / dx
    ry = dt / dy
    tau = w_b * dt
    open_ = geo[GEO_OPEN]
    sx = geo[GEO_SX]
    sy = geo[GEO_SY]
    cc = geo[GEO_C]
    fxm = work[W_FXM]
    fym = work[W_FYM]
    lx = work[W_LX]
    ly = work[W_LY]
    uxb = work[W_UX]
    uyb = work[W_UY]
    still = work[W_STILL]
    j = max(j, 1)  # (>= 1 anyway: the max lets LLVM drop numba's wrap-around tests, see `_flux_row`)
    bad = 0
    resting = 0
    ca, cb = _cell_span(spans, box, j)
    ra, rb = _span(spans, SPAN_READ, j, i0, i1)
    # the common cells of the row on a branch-free path (`_update_row`), the others below
    general = np.ones(rb, dtype=np.int8)
    left = cb - ca
    if cb > ca and law == COULOMB and common_paths:
        left = _update_row(m_a, px_a, py_a, m_b, px_b, py_b, w_a, w_b, geo, work, j, ca, cb, rx, ry, dt, g, curv,
                           curv_force, level, tau, params[0], bent_row, dry, m_out, px_out, py_out, general)
    if left == 0:
        # every computed cell of the row took the common path: the loop below has only the cells outside
        # them to clear (as it would), and no counts
        _clear_cells(m_out, px_out, py_out, j, ra, min(ca, rb))
        _clear_cells(m_out, px_out, py_out, j, max(cb, ra), rb)
        ra = rb
    for col in range(ra, rb):
        i = max(col, 1)
        if general[i] == 0:
            continue
        if general[i] == 2:
            v_new, bound = _speed_and_bound(m_b, uxb, uyb, geo, j, i, px_out[j, i], py_out[j, i], m_out[j, i], dt, g,
                                            kg)
            if v_new <= bound:
                # a film of `_update_row` whose speed stays within its bound: the path below gives it the same state
                continue
        if open_[j, i] == 0.0 or i < ca or i >= cb:
            m_out[j, i] = 0.0
            px_out[j, i] = 0.0
            py_out[j, i] = 0.0
            continue
        f_w, f_e, f_s, f_n = _cell_mass_fluxes(lx, ly, fxm, fym, j, i, j - 1, i - 1)
        mb = m_b[j, i]
        if mb == 0.0 and m_a[j, i] == 0.0 and f_w == 0.0 and f_e == 0.0 and f_s == 0.0 and f_n == 0.0:
            # an empty cell that stays empty (the general path below gives the same: m = 0, and the
            # momentum of a cell with h <= dry is zeroed)
            m_out[j, i] = 0.0
            px_out[j, i] = 0.0
            py_out[j, i] = 0.0
            continue
        m_stage = mb - (rx * (f_e - f_w) + ry * (f_n - f_s))
        if m_stage < 0.0:
            scale = mb + rx * (abs(f_e) + abs(f_w)) + ry * (abs(f_n) + abs(f_s))
            if m_stage > -1e-12 * scale:
                m_stage = 0.0
        m_new = w_a * m_a[j, i] + w_b * m_stage
        c = cc[j, i]
        if m_new * c <= dry and m_new >= 0.0 and is_finite(m_new):
            # dry after the stage: the path below gives it zero momentum whatever its momentum was, and counts it
            # neither bad nor resting (on real terrain most of a flow's margins: avaKot at t = 65 s has 11787
            # such cells among its 34578 computed ones)
            m_out[j, i] = m_new
            px_out[j, i] = 0.0
            py_out[j, i] = 0.0
            continue
        m_src = mb + level * (m_stage - mb)
        s_x = sx[j, i]
        s_y = sy[j, i]
        pxb = px_b[j, i]
        pyb = py_b[j, i]
        at_rest = pxb == 0.0 and pyb == 0.0
        if (still[j, i] != MOVING and lx[j, i - 1] != 0.0 and lx[j, i] != 0.0 and ly[j - 1, i] != 0.0
                and ly[j, i] != 0.0):
            # held: at rest or stopped by this stage, and friction holds it across all four faces
            qx = 0.0
            qy = 0.0
            g_n = 0.0
        else:
            qx, qy, g_n = _stage_momentum(px_a, py_a, w_a, w_b, px_b, py_b, work, geo, j, i, j - 1, i - 1,
                                          uxb[j, i], uyb[j, i], m_src, rx, ry, dt, g, curv, curv_force)
            if turn and work[W_PLANAR, j, i] != 1.0:
                qx += w_b * work[W_TX, j, i]
                qy += w_b * work[W_TY, j, i]
            # a step face (`_step_face`) takes any push of the pressed cell into it, and so does a wall for a
            # cell that the held test holds (`_cell_still`) but whose faces are not all locked: the momentum
            # is the held test's
            held = still[j, i] == HELD
            if ((qx > 0.0 and (lx[j, i] == STEP_LEFT or (held and open_[j, i + 1] == 0.0)))
                    or (qx < 0.0 and (lx[j, i - 1] == STEP_RIGHT or (held and open_[j, i - 1] == 0.0)))):
                qx = 0.0
            if ((qy > 0.0 and (ly[j, i] == STEP_LEFT or (held and open_[j + 1, i] == 0.0)))
                    or (qy < 0.0 and (ly[j - 1, i] == STEP_RIGHT or (held and open_[j - 1, i] == 0.0)))):
                qy = 0.0
        # tangent momentum per unit bed area: c m |V| with |V|^2 = |U|^2 + (s.U)^2
        proj = s_x * qx + s_y * qy
        q_mag = math.sqrt(qx * qx + qy * qy + proj * proj)
        if q_mag > 0.0:
            target = c * q_mag
            if law == COULOMB:
                # the projection in closed form (Coulomb's stress does not depend on the speed, so the
                # root is explicit; the static and dynamic thresholds coincide)
                s_new = target - tau * params[0] * g_n * c * m_src
                if s_new < 0.0 or m_src <= 0.0:
                    s_new = 0.0 if m_src > 0.0 else target
            else:
                s_new = project_momentum(law, params, target, tau, c * m_src, c * m_new, g_n, at_rest)
            ratio = s_new / target
            qx *= ratio
            qy *= ratio
        if m_new * c <= dry:
            qx = 0.0
            qy = 0.0
        elif (qx != 0.0 or qy != 0.0) and m_new * c < 1e4 * dry:
            # speed bound in thin layers (h < 10^4 h_dry): no material outruns the fastest characteristic
            # of its neighbourhood plus what gravity adds in the step. HLL does not bound the velocity, and
            # in films next to a deposit its momentum diffusion (without matching mass) otherwise makes
            # |V| arbitrary.
            v_new, bound = _speed_and_bound(m_b, uxb, uyb, geo, j, i, qx, qy, m_new, dt, g, kg)
            if v_new > bound:
                for jj, ii in ((j, i - 1), (j, i + 1), (j - 1, i), (j + 1, i)):
                    bound = max(bound, _char_speed(m_b, uxb, uyb, geo, jj, ii, kg) + g * dt)
                if v_new > bound:
                    ratio = bound / v_new
                    qx *= ratio
                    qy *= ratio
        m_out[j, i] = m_new
        px_out[j, i] = qx
        py_out[j, i] = qy
        if not (is_finite(m_new) and is_finite(qx) and is_finite(qy)):
            bad += 1000000000
        elif m_new < 0.0:
            bad += 1
        if qx == 0.0 and qy == 0.0 and m_new * c > dry:
            resting += 1
    return bad, resting


@njit(**KERNEL)
def _pipeline_rows(m_a, px_a, py_a, m, px, py, w_a, w_b, dt, geo, work, box, par, law, params, any_rest, m_out,
                   px_out, py_out, bad_rows, rest_rows, spans, a, b, last, common_paths):
    """The passes S, H, T and U of `hold_and_update` on the rows a..b-1 of the box (a chunk), row by row: at row
    j the still flags of row j + 1 (S), the held test of the x-faces of row j and the y-faces between rows j and
    j + 1 (H), the slope-break momentum of row j (T, with par[P_TURN] = 1) and its update (U), so that U reads
    the planes S and H wrote a row before, from the cache. The order keeps every pass's inputs as the pass
    sweeps gave them: S reads the fluxes before H changes them (H of the faces of row j comes after S of rows j
    and j + 1), and H, T and U read the flags and fluxes of the faces of row j once they are final. At the bottom
    of every chunk, and at the top of every chunk but the last, `hold_and_update` did the boundary rows before (S
    of rows a - 1, a and H of the y-faces between them), as a chunk above or below may not have run yet."""
    ny = m.shape[0]
    j1 = box[1]
    dx = par[P_DX]
    dy = par[P_DY]
    dry = par[P_DRY]
    chi = par[P_CHI]
    kk = par[P_K]
    g = par[P_G]
    curv, curv_force = _curvature_flags(par)
    turn = par[P_TURN] != 0.0
    rx = dt / dx
    ry = dt / dy
    ux = work[W_UX]
    uy = work[W_UY]
    top = min(j1 + 1, ny - 1)  # the still flags cover the rows of the box plus one
    for j in range(a, b):
        if (j + 1 < b - 1 or last) and j + 1 < top:
            _still_flags_row(m, px, py, px_a, py_a, w_a, w_b, geo, work, box, spans, j + 1, law, params, any_rest, dt,
                             dx, dy, g, curv, curv_force, dry, common_paths)
        _held_faces_row(m, px, py, geo, work, box, spans, j, True, j < b - 1 or last, any_rest, dx, dy, kk, g, law,
                        params, dry, chi)
        bent = 0
        if turn:
            ca, cb = _cell_span(spans, box, j)
            bent = _turn_row(work[W_LX], work[W_LY], work[W_FXM], work[W_FYM], ux, uy, geo[GEO_SX], geo[GEO_SY],
                             geo[GEO_OPEN], work[W_PLANAR], work[W_TX], work[W_TY], j, ca, cb, rx, ry, chi)
        bad_rows[j], rest_rows[j] = _update_cells_row(m_a, px_a, py_a, m, px, py, w_a, w_b, dt, geo, work, box, par,
                                                      law, params, m_out, px_out, py_out, spans, j, bent > 0,
                                                      common_paths)


@njit(parallel=True, cache=True, error_model="numpy")
def hold_and_update(m_a, px_a, py_a, m, px, py, w_a, w_b, dt, geo, work, box, par, law, params, limiter, any_rest,
                    m_out, px_out, py_out, bad_rows, rest_rows, spans, ipar):
    """One stage U_out = w_a U_a + w_b (U + dt L(U)) of length dt, with the locks of the faces, the flux into held
    material and the implicit friction projection, after `compute_fluxes` of the state U = (m, px, py) (it uses
    its film velocities and edits its fluxes). Returns the number of cells with h < 0 beyond round-off, plus 10^9
    per non-finite value (bad_rows, rest_rows: per row, the bad and the resting cells after the stage).

    With resting material in the state (any_rest), first the step tests: the static criterion of the faces with a
    resting cell on a side, the step flags of the resting cells and the step faces (below). Then, per row:

    - S: the still flags of the cells of the box plus one (`_cell_still`, in work[W_STILL]);
    - H: per face the lock flag in work[W_LX] / work[W_LY] and the fluxes of `_hold_face`; the criterion is
      evaluated only at faces with a still cell where `_hold_face` reads it, so a flow that moves everywhere pays
      one test per cell;
    - T (par[P_TURN] = 1): the slope-break momentum of each cell from the final mass fluxes (`_turn_inflow`, in
      work[W_TX] / work[W_TY], over w_b), which U adds before the friction projection;
    - U: the update of the cell (`_update_cells_row`).

    The four passes run row by row in chunks of ipar[I_PIPE_ROWS] (>= 4) rows or more (`_pipeline_rows`), in
    parallel over the chunks, so that U reads what S and H wrote from the cache: at 1000 x 1000 the planes no
    longer fit in it, and on two cores memory bandwidth limited the separate sweeps. The rows at the bottom of
    each chunk (S of the rows on both sides, H of the y-faces between them) are done first, in a parallel loop
    of their own, as the chunk below may run first. The results are those of four separate sweeps, bit for
    bit."""
    ny, nx = m.shape
    j0, j1, i0, i1 = box[0], box[1], box[2], box[3]
    dx = par[P_DX]
    dy = par[P_DY]
    dry = par[P_DRY]
    chi = par[P_CHI]
    kk = par[P_K]
    g = par[P_G]
    curv, curv_force = _curvature_flags(par)
    pipe_rows = ipar[I_PIPE_ROWS]
    common_paths = ipar[I_COMMON_PATHS] != 0
    ux = work[W_UX]
    uy = work[W_UY]
    # with any_rest (the state may hold wet cells at rest): the step flags of the resting cells of the box
    # (`_step_holds`, from the flags of the stage before in W_STEP) into W_STEP_ALT (valid on resting cells only)
    step = work[W_STEP]
    fresh = work[W_STEP_ALT]
    # with any_rest: the static criterion of the faces with a resting cell on a side, over the faces of the box that
    # the held test below visits (the same ranges), for it, `_step_holds` and the step faces (`_rest_criteria_row`;
    # the held test computes the others where it needs them)
    # (the passes for resting material sit under `if any_rest:`: numba runs a prange whose bounds are a conditional
    # expression serially, which it did with these two until session 10)
    threads = max(ipar[I_THREADS], 1)
    if any_rest:
        for q in prange(j1 - j0 + 1):
            # (j >= 1 anyway: the max lets LLVM drop numba's wrap-around tests, see `_flux_row`)
            j = max(j0 - 1 + _spread(q, j1 - j0 + 1, threads), 1)
            ca, cb = _cell_span(spans, box, j)
            if j >= j0 and cb > ca:
                _rest_criteria_row(m, px, py, geo, work, j, ca - 1, cb, False, dx, dy, kk, g, law, params, dry)
            na, nb = _cell_span(spans, box, j + 1)
            ya, yb = _hull(ca, cb, na, nb, na, nb)
            _rest_criteria_row(m, px, py, geo, work, j, ya, yb, True, dx, dy, kk, g, law, params, dry)
        for q in prange(j1 - j0):
            j = max(j0 + _spread(q, j1 - j0, threads), 1)  # (>= 1 anyway: see above)
            ca, cb = _cell_span(spans, box, j)
            _step_holds_row(m, px, py, px_a, py_a, w_a, w_b, ux, uy, geo, work, step, j, ca, cb, dt, dx, dy, g,
                            curv, curv_force, law, params, dry, limiter, chi, fresh)
        # copy the flags into W_STEP for the next stage (zero on the other cells of the box), and give the faces to
        # resting neighbours that friction holds as steps (`_step_holds`) and that are steps for the cell
        # (`_step_face`) the wall flux and a mark (STEP_NEW_*, which the held test below reads); only the pressing
        # cell writes a step face (the resting side's `_cell_still` reads no fluxes, and a resting cell presses
        # only against thicker ones). A loop of its own (`_step_faces_row`).
        for q in prange(j1 - j0):
            _step_faces_row(m, px, py, geo, work, j0 + _spread(q, j1 - j0, threads), i0, i1, dry, limiter, chi)
    if j1 <= j0:
        return 0
    n_rows = j1 - j0
    chunks = max(n_rows // pipe_rows, 1)  # (chunks of pipe_rows >= 4 rows: the boundary rows of two never meet)
    for q in prange(chunks):
        # the rows at the bottom of chunk k: S of rows a - 1 and a, H of the y-faces between them
        k = _spread(q, chunks, threads)
        a = j0 + (k * n_rows) // chunks
        for j in range(max(a - 1, 1), a + 1):
            _still_flags_row(m, px, py, px_a, py_a, w_a, w_b, geo, work, box, spans, j, law, params, any_rest, dt, dx,
                             dy, g, curv, curv_force, dry, common_paths)
        _held_faces_row(m, px, py, geo, work, box, spans, a - 1, False, True, any_rest, dx, dy, kk, g, law, params,
                        dry, chi)
    for q in prange(chunks):
        k = _spread(q, chunks, threads)
        a = j0 + (k * n_rows) // chunks
        b = j0 + ((k + 1) * n_rows) // chunks
        _pipeline_rows(m_a, px_a, py_a, m, px, py, w_a, w_b, dt, geo, work, box, par, law, params, any_rest, m_out,
                       px_out, py_out, bad_rows, rest_rows, spans, a, b, k == chunks - 1, common_paths)
    total = 0
    for j in range(j0, j1):
        total += bad_rows[j]
    return total


# ---------------------------------------------------------------------------------------------
@njit(cache=True, error_model="numpy")
def _inflow_ghost(series, mode, time, m_in, pn_in, pt_in, c, sn, kg, dry):
    """Ghost state (m, p_n into the domain, p_t) of an inflow edge next to the interior cell state.

    The series gives the bed-normal thickness and the along-bed speed into the domain (or the flux per
    unit bed width); the characteristic choice is that of core.boundary1d.inflow_state, applied to the
    slope-aligned variables h = c m, u = |V_n| of the normal direction."""
    stretch = math.sqrt(1.0 + sn * sn)  # along-bed length per map length in the normal direction
    h_inside = c * m_in
    u_inside = film_velocity(m_in, pn_in, dry) * stretch
    h_g, u_g = inflow_state(series, mode, time, h_inside, u_inside, kg * c, dry)
    m_g = h_g / c
    return m_g, m_g * u_g / stretch, 0.0


@njit(cache=True, error_model="numpy")
def fill_ghosts(m, px, py, geo, ipar, par, series, modes, time, box):
    """Fill NG ghost layers on every edge: outflow (zero gradient), periodic, inflow; wall ghosts are
    closed cells (geo open = 0) and are left alone.

    Only the ghosts the kernels can read for the box are filled: the kernels read the state at most NG cells
    around the box, so an edge's ghosts are filled where the box comes within GHOST_READ (= NG + 1) cells of
    it, over the rows (columns) of the box plus GHOST_READ. Ghosts further away keep stale values and are
    never read (a box touching a periodic edge or next to an inflow edge spans its direction, so those edges
    are filled whole). Without this, a small flow on a large grid maps and writes the edge pages of the state
    planes every step."""
    ny, nx = m.shape
    dry = par[P_DRY]
    kg = par[P_K] * par[P_G]
    bcw, bce, bcs, bcn = ipar[I_BCW], ipar[I_BCE], ipar[I_BCS], ipar[I_BCN]
    first_i = NG
    last_i = nx - NG - 1
    first_j = NG
    last_j = ny - NG - 1
    j0, j1, i0, i1 = box[0], box[1], box[2], box[3]
    if j1 <= j0 or i1 <= i0:
        return
    if i0 - GHOST_READ >= NG:
        bcw = -1  # west ghosts out of reach
    if i1 + GHOST_READ <= nx - NG:
        bce = -1
    if j0 - GHOST_READ >= NG:
        bcs = -1
    if j1 + GHOST_READ <= ny - NG:
        bcn = -1
    for j in range(max(NG, j0 - GHOST_READ), min(ny - NG, j1 + GHOST_READ)):
        for k in range(NG):
            gw = NG - 1 - k
            ge = last_i + 1 + k
            if bcw == BC_OUTFLOW:
                m[j, gw] = m[j, first_i]
                px[j, gw] = px[j, first_i]
                py[j, gw] = py[j, first_i]
            elif bcw == BC_PERIODIC:
                m[j, gw] = m[j, last_i - k]
                px[j, gw] = px[j, last_i - k]
                py[j, gw] = py[j, last_i - k]
            elif bcw == BC_INFLOW:
                mg, pn, pt = _inflow_ghost(series[WEST], modes[WEST], time, m[j, first_i], px[j, first_i],
                                           py[j, first_i], geo[GEO_C, j, first_i], geo[GEO_SX, j, first_i],
                                           kg, dry)
                m[j, gw] = mg
                px[j, gw] = pn
                py[j, gw] = pt
            if bce == BC_OUTFLOW:
                m[j, ge] = m[j, last_i]
                px[j, ge] = px[j, last_i]
                py[j, ge] = py[j, last_i]
            elif bce == BC_PERIODIC:
                m[j, ge] = m[j, first_i + k]
                px[j, ge] = px[j, first_i + k]
                py[j, ge] = py[j, first_i + k]
            elif bce == BC_INFLOW:
                mg, pn, pt = _inflow_ghost(series[EAST], modes[EAST], time, m[j, last_i], -px[j, last_i],
                                           py[j, last_i], geo[GEO_C, j, last_i], geo[GEO_SX, j, last_i],
                                           kg, dry)
                m[j, ge] = mg
                px[j, ge] = -pn
                py[j, ge] = pt
    for i in range(max(0, i0 - GHOST_READ), min(nx, i1 + GHOST_READ)):
        for k in range(NG):
            gs = NG - 1 - k
            gn = last_j + 1 + k
            if bcs == BC_OUTFLOW:
                m[gs, i] = m[first_j, i]
                px[gs, i] = px[first_j, i]
                py[gs, i] = py[first_j, i]
            elif bcs == BC_PERIODIC:
                m[gs, i] = m[last_j - k, i]
                px[gs, i] = px[last_j - k, i]
                py[gs, i] = py[last_j - k, i]
            elif bcs == BC_INFLOW:
                mg, pn, pt = _inflow_ghost(series[SOUTH], modes[SOUTH], time, m[first_j, i], py[first_j, i],
                                           px[first_j, i], geo[GEO_C, first_j, i], geo[GEO_SY, first_j, i],
                                           kg, dry)
                m[gs, i] = mg
                py[gs, i] = pn
                px[gs, i] = pt
            if bcn == BC_OUTFLOW:
                m[gn, i] = m[last_j, i]
                px[gn, i] = px[last_j, i]
                py[gn, i] = py[last_j, i]
            elif bcn == BC_PERIODIC:
                m[gn, i] = m[first_j + k, i]
                px[gn, i] = px[first_j + k, i]
                py[gn, i] = py[first_j + k, i]
            elif bcn == BC_INFLOW:
                mg, pn, pt = _inflow_ghost(series[NORTH], modes[NORTH], time, m[last_j, i], -py[last_j, i],
                                           px[last_j, i], geo[GEO_C, last_j, i], geo[GEO_SY, last_j, i],
                                           kg, dry)
                m[gn, i] = mg
                py[gn, i] = -pn
                px[gn, i] = pt


@njit(**NO_NRT)
def _boundary_outflow(work, box, ny, nx, weight, budget, spans):
    """Add weight x (mass flux out of the domain per unit length, summed over each edge) to budget (the edge
    faces of the computed cells of `set_spans`; elsewhere the edge cells are dry)."""
    j0, j1, i0, i1 = box[0], box[1], box[2], box[3]
    if i0 == NG:
        for j in range(j0, j1):
            ca, cb = _cell_span(spans, box, j)
            if cb > ca and ca == NG and work[W_LX, j, NG - 1] == 0.0:
                budget[WEST] -= weight * work[W_FXM, j, NG - 1]
    if i1 == nx - NG:
        for j in range(j0, j1):
            ca, cb = _cell_span(spans, box, j)
            if cb > ca and cb == nx - NG and work[W_LX, j, nx - NG - 1] == 0.0:
                budget[EAST] += weight * work[W_FXM, j, nx - NG - 1]
    if j0 == NG:
        ca, cb = _cell_span(spans, box, NG)
        for i in range(ca, cb):
            if work[W_LY, NG - 1, i] == 0.0:
                budget[SOUTH] -= weight * work[W_FYM, NG - 1, i]
    if j1 == ny - NG:
        ca, cb = _cell_span(spans, box, ny - NG - 1)
        for i in range(ca, cb):
            if work[W_LY, ny - NG - 1, i] == 0.0:
                budget[NORTH] += weight * work[W_FYM, ny - NG - 1, i]


@njit(**KERNEL)
def _accept_row(m, px, py, m_new, px_new, py_new, geo, peaks, j, a, b, dry, threshold, time, kinetic):
    """`_accept`'s per-cell work on the cells a..b-1 of row j, without branches, so that the loop vectorises:
    the copy of the accepted state, the peaks (h_max; speed_max and arrival time where h exceeds the arrival
    threshold: the speed of films at a flow's edge is not resolved and would dominate a hazard map) and
    kinetic[i] = 1/2 m |V|^2 of the wet cells (m > 0; zero elsewhere)."""
    jc = np.uint64(j)
    for k in range(b - a):
        i = np.uint64(a + k)  # unsigned: no wrap-around test per access (see `_flux_row`)
        mm = m_new[jc, i]
        qx = px_new[jc, i]
        qy = py_new[jc, i]
        m[jc, i] = mm
        px[jc, i] = qx
        py[jc, i] = qy
        wet = mm > 0.0
        h = geo[GEO_C, jc, i] * mm
        ux = film_velocity(mm, qx, dry)
        uy = film_velocity(mm, qy, dry)
        proj = geo[GEO_SX, jc, i] * ux + geo[GEO_SY, jc, i] * uy
        v2 = ux * ux + uy * uy + proj * proj
        kinetic[i] = 0.5 * mm * v2 if wet else 0.0
        h_max = peaks[PK_HMAX, jc, i]
        peaks[PK_HMAX, jc, i] = h if wet and h > h_max else h_max
        thick = wet and h > threshold
        v = math.sqrt(v2)
        v_max = peaks[PK_VMAX, jc, i]
        peaks[PK_VMAX, jc, i] = v if thick and v > v_max else v_max
        arrival = peaks[PK_ARRIVAL, jc, i]
        peaks[PK_ARRIVAL, jc, i] = time if thick and arrival < 0.0 else arrival


@njit(parallel=True, cache=True, error_model="numpy")
def _accept(m, px, py, m_new, px_new, py_new, geo, peaks, box, par, time, row_stats, spans, threads):
    """Copy the accepted state, update the peaks, and reduce the wet extent and kinetic energy per row.

    row_stats[0, j] / [1, j]: first / last wet column of row j (or -1); row_stats[2, j]: sum of
    1/2 m |V|^2 over the row (per unit density and cell area). Only the computed cells of `set_spans` (the
    other cells of the box are dry and stay so in the step). threads: see `_spread`."""
    j0, j1, i0, i1 = box[0], box[1], box[2], box[3]
    dry = par[P_DRY]
    threshold = par[P_ARRIVE]
    threads = max(threads, 1)
    for q in prange(j1 - j0):
        j = max(j0 + _spread(q, j1 - j0, threads), 0)  # (>= 0 anyway: lets LLVM drop numba's wrap-around tests)
        first = -1
        last = -1
        energy = 0.0
        ca, cb = _cell_span(spans, box, j)
        kinetic = np.zeros(max(cb, 1))
        if cb > ca:
            _accept_row(m, px, py, m_new, px_new, py_new, geo, peaks, j, ca, cb, dry, threshold, time, kinetic)
        for col in range(ca, cb):
            i = max(col, 0)
            if m_new[j, i] > 0.0:
                if first < 0:
                    first = i
                last = i
            energy += kinetic[i]  # in column order, as one loop over the cells would sum (zero on the dry cells)
        row_stats[0, j] = first
        row_stats[1, j] = last
        row_stats[2, j] = energy


@njit(**NO_NRT)
def _clip_box(jlo, jhi, ilo, ihi, box, ipar, ny, nx):
    """box = wet extent [jlo, jhi] x [ilo, ihi] plus HALO cells, clipped to the interior. Inflow edges are
    always inside; a box that touches a periodic edge spans the whole periodic direction."""
    if ipar[I_FULL_BOX] != 0:
        box[0] = NG
        box[1] = ny - NG
        box[2] = NG
        box[3] = nx - NG
        return
    if jhi < 0:
        box[0] = NG
        box[1] = NG
        box[2] = NG
        box[3] = NG
    else:
        box[0] = max(NG, jlo - HALO)
        box[1] = min(ny - NG, jhi + HALO + 1)
        box[2] = max(NG, ilo - HALO)
        box[3] = min(nx - NG, ihi + HALO + 1)
    inflow = False
    for e in range(4):
        if ipar[I_BCW + e] == BC_INFLOW:
            inflow = True
    if inflow and jhi < 0:
        box[0] = NG
        box[1] = ny - NG
        box[2] = NG
        box[3] = nx - NG
    if ipar[I_BCW] == BC_INFLOW:
        box[2] = NG
    if ipar[I_BCE] == BC_INFLOW:
        box[3] = nx - NG
    if ipar[I_BCS] == BC_INFLOW:
        box[0] = NG
    if ipar[I_BCN] == BC_INFLOW:
        box[1] = ny - NG
    if ipar[I_BCW] == BC_PERIODIC and (box[2] == NG or box[3] == nx - NG):
        box[2] = NG
        box[3] = nx - NG
    if ipar[I_BCS] == BC_PERIODIC and (box[0] == NG or box[1] == ny - NG):
        box[0] = NG
        box[1] = ny - NG


@njit(**NO_NRT)
def wet_box(box, row_stats, ipar, ny, nx, energy_out, spans):
    """Move the box to the wet extent found by `_accept` (plus HALO), and the spans with it (`set_spans`);
    energy_out[0] = kinetic energy sum."""
    j0, j1 = box[0], box[1]
    jlo = ny
    jhi = -1
    ilo = nx
    ihi = -1
    energy = 0.0
    for j in range(j0, j1):
        energy += row_stats[2, j]
        if row_stats[0, j] >= 0:
            jlo = min(jlo, j)
            jhi = max(jhi, j)
            ilo = min(ilo, int(row_stats[0, j]))
            ihi = max(ihi, int(row_stats[1, j]))
    energy_out[0] = energy
    _clip_box(jlo, jhi, ilo, ihi, box, ipar, ny, nx)
    set_spans(spans, row_stats[0], row_stats[1], j0, j1, box, ipar, ny, nx)


@njit(**NO_NRT)
def scan_box(m, box, ipar):
    """Set the box from the whole interior (at the start of a run or after the state was edited)."""
    ny, nx = m.shape
    jlo = ny
    jhi = -1
    ilo = nx
    ihi = -1
    for j in range(NG, ny - NG):
        for i in range(NG, nx - NG):
            if m[j, i] > 0.0:
                jlo = min(jlo, j)
                jhi = max(jhi, j)
                ilo = min(ilo, i)
                ihi = max(ihi, i)
    _clip_box(jlo, jhi, ilo, ihi, box, ipar, ny, nx)


@njit(**NO_NRT)
def _any_rest(m, px, py, geo, box, dry):
    """True where the box holds an open cell wetter than h_dry at rest (P = 0)."""
    for j in range(box[0], box[1]):
        for i in range(box[2], box[3]):
            if (px[j, i] == 0.0 and py[j, i] == 0.0 and geo[GEO_OPEN, j, i] != 0.0
                    and geo[GEO_C, j, i] * m[j, i] > dry):
                return True
    return False


@njit(cache=True, error_model="numpy")
def advance(m, px, py, geo, work, peaks, box, par, ipar, law, params, series, modes, time, t_stop,
            max_steps, budget, energy, speed_rows, row_stats):
    """Advance (m, px, py) in place from `time` towards `t_stop`, at most `max_steps` steps.

    box = [j0, j1, i0, i1], the computed (wet + halo) cells in padded indices, is kept up to date.
    budget[edge] accumulates the mass (m^3) that left through each edge. energy = [kinetic energy now,
    peak] (per unit density); when par[P_REST] >= 0 and the energy falls to par[P_REST] x its peak after
    having been positive, the run stops with STATUS_AT_REST.
    Returns (time, steps, status, last dt).
    """
    ny, nx = m.shape
    order = ipar[I_ORDER]
    limiter = ipar[I_LIMITER] if order == 2 else LIMITER_NONE
    lim_ipar = ipar.copy()
    lim_ipar[I_LIMITER] = limiter
    cfl = par[P_CFL]
    dx = par[P_DX]
    dy = par[P_DY]
    area = dx * dy
    m1 = work[W_M1]
    px1 = work[W_PX1]
    py1 = work[W_PY1]
    m2 = work[W_M2]
    px2 = work[W_PX2]
    py2 = work[W_PY2]
    bad_rows = np.zeros(ny, dtype=np.int64)
    rest_rows = np.zeros(ny, dtype=np.int64)
    # any_rest: does the state of the next stage hold wet cells at rest (P = 0) in the box? If not, `hold_and_update`
    # skips the step faces (`_step_face`) and leaves the step flags as they are; a function of the state, so that
    # results do not depend on how a run is split into calls
    any_rest = _any_rest(m, px, py, geo, box, par[P_DRY])
    # the columns each pass computes per row (`set_spans`), from the state's wet extent, then kept up to date by
    # wet_box
    spans = np.zeros((SPAN_ROWS, ny), dtype=np.int64)
    first = np.full(ny, -1.0)
    last = np.full(ny, -1.0)
    row_extent(m, box, first, last)
    set_spans(spans, first, last, box[0], box[1], box, ipar, ny, nx)
    flow = np.zeros(4)
    steps = 0
    dt = 0.0
    while time < t_stop:
        if steps >= max_steps:
            return time, steps, STATUS_STEP_LIMIT, dt
        if box[1] <= box[0] or box[3] <= box[2]:
            # nothing wet: jump to t_stop
            time = t_stop
            break
        fill_ghosts(m, px, py, geo, ipar, par, series, modes, time, box)
        smx, smy = compute_fluxes(m, px, py, geo, work, box, par, lim_ipar, law, params, speed_rows, spans)
        rate = smx / dx + smy / dy
        if rate > 0.0:
            dt = cfl / rate
        else:
            dt = t_stop - time
        last = False
        if time + dt >= t_stop:
            dt = t_stop - time
            last = True
        status = STATUS_OK
        rest_start = any_rest
        for attempt in range(12):
            if attempt > 0:
                compute_fluxes(m, px, py, geo, work, box, par, lim_ipar, law, params, speed_rows, spans)
                any_rest = rest_start  # the retried stage starts again from (m, px, py)
            bad = hold_and_update(m, px, py, m, px, py, 0.0, 1.0, dt, geo, work, box, par, law, params, limiter,
                                  any_rest, m1, px1, py1, bad_rows, rest_rows, spans, ipar)
            flow[:] = 0.0
            weight = 1.0 if order == 1 else 0.5
            any_rest = rest_rows[box[0]:box[1]].sum() > 0
            _boundary_outflow(work, box, ny, nx, weight, flow, spans)
            if bad == 0 and order == 2:
                fill_ghosts(m1, px1, py1, geo, ipar, par, series, modes, time + dt, box)
                compute_fluxes(m1, px1, py1, geo, work, box, par, lim_ipar, law, params, speed_rows, spans)
                bad = hold_and_update(m, px, py, m1, px1, py1, 0.5, 0.5, dt, geo, work, box, par, law, params,
                                      limiter, any_rest, m2, px2, py2, bad_rows, rest_rows, spans, ipar)
                any_rest = rest_rows[box[0]:box[1]].sum() > 0
                _boundary_outflow(work, box, ny, nx, 0.5, flow, spans)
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
        t_new = t_stop if last else time + dt
        if order == 1:
            _accept(m, px, py, m1, px1, py1, geo, peaks, box, par, t_new, row_stats, spans, ipar[I_THREADS])
        else:
            _accept(m, px, py, m2, px2, py2, geo, peaks, box, par, t_new, row_stats, spans, ipar[I_THREADS])
        for e in range(4):
            budget[e] += dt * flow[e] * (dy if e < 2 else dx)
        wet_box(box, row_stats, ipar, ny, nx, energy, spans)
        energy[0] *= area
        if energy[0] > energy[1]:
            energy[1] = energy[0]
        steps += 1
        time = t_new
        if par[P_REST] >= 0.0 and energy[1] > 0.0 and energy[0] <= par[P_REST] * energy[1]:
            return time, steps, STATUS_AT_REST, dt
    return time, steps, STATUS_OK, dt
