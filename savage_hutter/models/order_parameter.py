"""Aranson–Tsimring reduced order-parameter model of partially fluidised thin granular layers.

The scene (physics.md §9; the seed lecture's dimensionless units; x downhill, y across the slope):

    A_t = Λ A + ∇²A + (8(2 − δ)/(3π)) A² − (3/4) A³,   Λ = δ − 1 − π²/(4h²),
    δ   = δ0 − β h_x,
    h_t + ∂x(α A h³) = 0.

J = α A h³ ≥ 0 is the downhill grain flux (the transverse flux is neglected, as in the lecture); a layer
thickening downhill (h_x > 0) has a gentler surface and so a smaller δ. α = 0 freezes h.

Time stepping (details and the proof sketches are in `savage_hutter.core.order_parameter`): each step is a
linearly implicit Euler step for A (diffusion, the decay part of the linear term and the cubic implicit,
the growth part explicit; unconditionally stable and positivity preserving, one tridiagonal solve per
line, x and y sweeps in 2D), followed by a conservative first-order upwind update of h with the new A.
The only step limit is the CFL condition of the explicit mass/slope coupling,
dt ≤ cfl Δx / max s with s = ½[u + √(u² + 4βαh³|A − 8A²/(3π)|)], u = 3αAh², and the accuracy cap dt_max.
Mass changes only through the boundaries (to round-off), h ≥ 0 and A ≥ 0 always.

Boundaries in x (``left``/``right`` in 1D, ``west``/``east`` in 2D): "no_flux" (J = 0, ∂A/∂x = 0),
"periodic" (both ends), ``{"flux": J0}`` on the uphill end (the lecture's fixed-flux hopper inlet: J0
enters the first cell), and "outflow" on the downhill end (grains leave with the donor flux, ∂A/∂x = 0).
Across the slope (2D, ``y``): "no_flux" or "periodic".

``inlet_A`` is the condition on A at a fixed-flux inlet (ignored at any other uphill end):

- ``"flux"`` (the default): the lecture's literal J = α A h³ = J0 on the inlet face, A_f = min(J0/(α h0³),
  cap) with h0 the first cell's thickness and cap = `INLET_CAP` = 2/√3 ≈ 1.155: the largest amplitude of any
  flowing state A+(δ ≤ 2, h → ∞), so the condition is never clipped on a flowing layer, and below 3π/8 ≈ 1.178,
  above which A − 8A²/(3π) < 0 and the (h, A) system can lose hyperbolicity; the cap only acts while the first
  cell is too thin to carry J0 on any flowing state (e.g. a chute fed empty). Grid-convergent.
- ``("flux", cap)``: the same with another cap;
- ``"zero_gradient"`` (or ``None``): ∂A/∂x = 0, the default before this release. It has no grid limit when
  the inlet layer is solid (the feed piles up in the first cell once Δx ≤ 0.125; docs/order_parameter.md,
  "Fixed flux: second look"); kept so that earlier Δx = 0.5 runs stay reproducible;
- a number A_f ≥ 0: A on the inlet face.

``delta_range = (lo, hi)`` clips δ = δ0 − β h_x (default: no clip). The single-mode cubic is valid near
δ ≈ 1; for β|h_x| ≳ 1 it reaches a spurious branch on which the problem is ill posed (see the kernel
module); a clip such as (0.5, 1.8) keeps it well posed.

``seed = ε`` (default 0) raises A to at least ε, before each step, where Λ > 0 (a linearly unstable solid),
standing in for the noise that triggers it; A = 0 is otherwise invariant. A metastable solid is never touched.

Closed-form helpers: `branch_amplitudes`, `front_speed`, `h_min`, `h_c`, `lam`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..core import order_parameter as _k

__all__ = [
    "lam", "a_coef", "branch_amplitudes", "front_speed", "h_min", "h_c",
    "OrderParameter1D", "OrderParameter2D", "Result", "INLET_CAP",
]

# The default cap of the literal inlet A_f = min(J0/(α h0³), cap): A+(δ = 2, h → ∞) = 2/√3, the supremum of
# the flowing branch for δ ≤ 2 (a(δ) ≥ 0), and below 3π/8 (hyperbolicity of the (h, A) coupling; module doc).
INLET_CAP = 2.0 / math.sqrt(3.0)


# ----------------------------------------------------------------------------------------- theory
def a_coef(delta):
    return 8.0 * (2.0 - delta) / (3.0 * math.pi)


def lam(delta, h):
    """Λ = δ − 1 − π²/(4h²)."""
    return delta - 1.0 - math.pi ** 2 / (4.0 * h * h)


def branch_amplitudes(delta, h):
    """(A+, A−) = (2/3)[a ± √(a² + 3Λ)], the nonzero roots of ΛA + aA² − (3/4)A³; NaN where none exist."""
    a = a_coef(delta)
    disc = a * a + 3.0 * lam(delta, h)
    if disc < 0.0:
        return float("nan"), float("nan")
    r = math.sqrt(disc)
    return 2.0 / 3.0 * (a + r), 2.0 / 3.0 * (a - r)


def front_speed(delta, h):
    """c = max(√(3/8)(A+ − 2A−), 2√Λ) of a fluidisation front invading the solid at fixed h."""
    ap, am = branch_amplitudes(delta, h)
    c = math.sqrt(3.0 / 8.0) * (ap - 2.0 * am)
    L = lam(delta, h)
    if L > 0.0:
        c = max(c, 2.0 * math.sqrt(L))
    return c


def h_min(delta):
    """Thinnest layer with a flowing state: π / (2 √(δ − 1 + 64(2 − δ)²/(27π²)))."""
    return math.pi / (2.0 * math.sqrt(delta - 1.0 + 64.0 * (2.0 - delta) ** 2 / (27.0 * math.pi ** 2)))


def h_c(delta):
    """Thickness above which the solid is linearly unstable: π / (2 √(δ − 1)) (δ > 1)."""
    return math.pi / (2.0 * math.sqrt(delta - 1.0))


# ----------------------------------------------------------------------------------------- driver
_X_BC = {"no_flux": _k.BC_NOFLUX, "periodic": _k.BC_PERIODIC, "outflow": _k.BC_OUTFLOW}
_Y_BC = {"no_flux": _k.BC_NOFLUX, "periodic": _k.BC_PERIODIC}


def _x_bcs(left, right):
    J0 = 0.0
    if isinstance(left, dict):
        if set(left) != {"flux"}:
            raise ValueError(f"left/west boundary table must be {{'flux': J0}}, got {left!r}")
        J0 = float(left["flux"])
        if not (J0 >= 0.0 and math.isfinite(J0)):
            raise ValueError(f"inlet flux must be finite and >= 0, got {J0}")
        lc = _k.BC_FLUX
    else:
        if left not in ("no_flux", "periodic"):
            raise ValueError(f"left/west boundary must be 'no_flux', 'periodic' or {{'flux': J0}}, got {left!r}")
        lc = _X_BC[left]
    if right not in ("no_flux", "periodic", "outflow"):
        raise ValueError(f"right/east boundary must be 'no_flux', 'outflow' or 'periodic', got {right!r}")
    rc = _X_BC[right]
    if (lc == _k.BC_PERIODIC) != (rc == _k.BC_PERIODIC):
        raise ValueError("a periodic x boundary must be periodic at both ends")
    return lc, rc, J0


@dataclass
class Result:
    """Frames of a run: ``t`` (n_frames,), ``h`` and ``A`` (n_frames, [ny,] nx), the cumulative boundary
    budget ``mass_in``/``mass_out`` (n_frames,), ``mass`` (n_frames,) = Σ h ΔxΔy (Σ h Δx in 1D), and the
    number of steps."""
    t: np.ndarray
    h: np.ndarray
    A: np.ndarray
    mass: np.ndarray
    mass_in: np.ndarray
    mass_out: np.ndarray
    steps: int
    x: np.ndarray
    y: np.ndarray | None = None
    meta: dict = field(default_factory=dict)


class _Base:
    def _model_parameters(self, delta0, beta, alpha, delta_range, seed, inlet_A):
        """delta0, beta, alpha, the delta clip, the seed floor of A and the inlet condition of A."""
        self.delta0, self.beta, self.alpha = float(delta0), float(beta), float(alpha)
        self.dlo, self.dhi = self._delta_range(delta_range)
        if not (seed >= 0.0 and math.isfinite(seed)):
            raise ValueError("seed must be finite and >= 0")
        self.seed = float(seed)
        self.inlet_mode, self.inlet_value = self._inlet(inlet_A)

    def _start(self, dt_max, cfl):
        """Step controls, time, step count, the running maxima and the boundary mass budget at t = 0."""
        self.dt_max, self.cfl = float(dt_max), float(cfl)
        self.t = 0.0
        self.steps = 0
        self.h_max = self.h.copy()
        self.u_max = self.velocity()
        self.mass_in = 0.0
        self.mass_out = 0.0

    def _record(self, t, steps, mass_in, mass_out):
        """Book a kernel call (new time, steps taken, mass in and out); non-finite fields raise."""
        self.t, self.steps = t, self.steps + steps
        self.mass_in += mass_in
        self.mass_out += mass_out
        if not (np.all(np.isfinite(self.h)) and np.all(np.isfinite(self.A))):
            raise FloatingPointError(f"order-parameter run went non-finite at t = {t}")
        return self

    _INLET_ALLOWED = ('inlet_A must be "flux" (default: A = J0/(alpha h^3) on the inlet face, capped at '
                      '2/sqrt(3)), ("flux", cap >= 0), "zero_gradient" (or None: dA/dx = 0) or a number >= 0')

    def _inlet(self, inlet_A):
        """(kernel mode, value) of ``inlet_A`` (module docstring): "flux" or ("flux", cap): A_f = min(J0/(α h0³),
        cap) with h0 the first cell's thickness; "zero_gradient" or None: ∂A/∂n = 0; a number: A_f."""
        if inlet_A is None or (isinstance(inlet_A, str) and inlet_A == "zero_gradient"):
            return _k.INLET_NEUMANN, 0.0
        if isinstance(inlet_A, str):
            if inlet_A != "flux":
                raise ValueError(f"{self._INLET_ALLOWED}, got {inlet_A!r}")
            return _k.INLET_FLUX, INLET_CAP
        if isinstance(inlet_A, (tuple, list)):
            if not (len(inlet_A) == 2 and isinstance(inlet_A[0], str) and inlet_A[0] == "flux"):
                raise ValueError(f"{self._INLET_ALLOWED}, got {inlet_A!r}")
            mode, value = _k.INLET_FLUX, inlet_A[1]
        else:
            mode, value = _k.INLET_FIXED, inlet_A
        if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)) \
                or not (math.isfinite(value) and value >= 0.0):
            raise ValueError(f"{self._INLET_ALLOWED}, got {inlet_A!r}")
        return mode, float(value)

    def inlet(self):
        """The A condition at a fixed-flux inlet as a value ``inlet_A`` accepts: "zero_gradient", ("flux", cap)
        or the fixed face value."""
        if self.inlet_mode == _k.INLET_NEUMANN:
            return "zero_gradient"
        if self.inlet_mode == _k.INLET_FLUX:
            return ("flux", self.inlet_value)
        return self.inlet_value

    def _check_params(self, delta0, beta, alpha, dt_max, cfl):
        for name, v in (("delta0", delta0), ("beta", beta), ("alpha", alpha), ("dt_max", dt_max), ("cfl", cfl)):
            if not math.isfinite(v):
                raise ValueError(f"{name} must be finite")
        if alpha < 0.0:
            raise ValueError("alpha (mobility) must be >= 0")
        if dt_max <= 0.0:
            raise ValueError("dt_max must be > 0")
        if not 0.0 < cfl <= 0.9:
            raise ValueError("cfl must be in (0, 0.9]")

    @staticmethod
    def _delta_range(delta_range):
        if delta_range is None:
            return -1e300, 1e300
        lo, hi = (float(v) for v in delta_range)
        if not lo < hi:
            raise ValueError("delta_range must be (lo, hi) with lo < hi")
        return lo, hi

    def _state(self, h, A, shape):
        h = np.ascontiguousarray(np.broadcast_to(np.asarray(h, dtype=np.float64), shape)).copy()
        A = np.ascontiguousarray(np.broadcast_to(np.asarray(A, dtype=np.float64), shape)).copy()
        if not (np.all(np.isfinite(h)) and np.all(np.isfinite(A))):
            raise ValueError("h and A must be finite")
        if np.any(h < 0.0):
            raise ValueError("h must be >= 0")
        np.maximum(A, 0.0, out=A)  # A < 0 (rho > 1) is unphysical; the scheme keeps A >= 0
        return h, A

    def velocity(self):
        """Depth-averaged downhill velocity J/h = α A h² (the flux per unit thickness; 0 where h = 0)."""
        return self.alpha * self.A * self.h * self.h

    def run(self, times, max_steps=100_000_000):
        """Advance to each of the increasing ``times`` (≥ the current time), keeping a frame at the current
        time and at each of them. Returns a `Result`."""
        times = np.asarray(times, dtype=np.float64)
        if np.any(np.diff(times) < 0) or (times.size and times[0] < self.t):
            raise ValueError("times must be increasing and not before the current time")
        fr_t, fr_h, fr_A, fr_m, fr_in, fr_out = [self.t], [self.h.copy()], [self.A.copy()], [self.mass()], \
            [self.mass_in], [self.mass_out]
        for tt in times:
            self.advance(float(tt), max_steps=max_steps)
            fr_t.append(self.t)
            fr_h.append(self.h.copy())
            fr_A.append(self.A.copy())
            fr_m.append(self.mass())
            fr_in.append(self.mass_in)
            fr_out.append(self.mass_out)
        return Result(np.array(fr_t), np.array(fr_h), np.array(fr_A), np.array(fr_m), np.array(fr_in),
                      np.array(fr_out), self.steps, self.x, getattr(self, "y", None),
                      dict(delta0=self.delta0, beta=self.beta, alpha=self.alpha, inlet_A=self.inlet()))


class OrderParameter1D(_Base):
    """1D chute (x downhill) on ``cells`` uniform cells of width ``dx``.

    >>> s = OrderParameter1D(h=5.0, A=A0, dx=0.25, delta0=1.05, beta=0.0, alpha=0.0)
    >>> res = s.run(np.arange(1, 101) * 1.0)
    """

    def __init__(self, h, A, dx, *, delta0, beta=0.0, alpha=0.0, left="no_flux", right="outflow",
                 dt_max=0.05, cfl=0.5, cells=None, delta_range=None, seed=0.0, inlet_A="flux"):
        self._check_params(delta0, beta, alpha, dt_max, cfl)
        if not dx > 0:
            raise ValueError("dx must be > 0")
        if cells is None:
            cells = np.size(h) if np.ndim(h) else np.size(A)
        self.h, self.A = self._state(h, A, (int(cells),))
        self.dx = float(dx)
        self.x = (np.arange(self.h.size) + 0.5) * self.dx
        self._model_parameters(delta0, beta, alpha, delta_range, seed, inlet_A)
        self.left_code, self.right_code, self.J0 = _x_bcs(left, right)
        self._start(dt_max, cfl)

    def mass(self):
        return float(self.h.sum() * self.dx)

    def advance(self, t_stop, max_steps=100_000_000):
        t, n, mi, mo = _k.advance_1d(self.A, self.h, self.dx, self.t, float(t_stop), self.dt_max, self.cfl,
                                     self.delta0, self.beta, self.alpha, self.dlo, self.dhi, self.seed, self.left_code, self.right_code,
                                     self.J0, int(max_steps), self.h_max, self.u_max, self.inlet_mode,
                                     self.inlet_value)
        return self._record(t, n, mi, mo)


class OrderParameter2D(_Base):
    """2D layer: arrays ``h[j, i]``, ``A[j, i]`` with i along x (downhill) and j along y (across).

    ``west`` is the uphill end, ``east`` the downhill end, ``y`` the boundary on both sides across the slope.
    """

    def __init__(self, h, A, dx, dy=None, *, delta0, beta=0.0, alpha=0.0, west="no_flux", east="outflow",
                 y="periodic", dt_max=0.05, cfl=0.5, shape=None, delta_range=None, seed=0.0, inlet_A="flux"):
        self._check_params(delta0, beta, alpha, dt_max, cfl)
        dy = dx if dy is None else dy
        if not (dx > 0 and dy > 0):
            raise ValueError("dx and dy must be > 0")
        if shape is None:
            shape = np.shape(h) if np.ndim(h) == 2 else np.shape(A)
        if len(shape) != 2:
            raise ValueError("2D fields must be (ny, nx) arrays")
        self.h, self.A = self._state(h, A, tuple(shape))
        self.dx, self.dy = float(dx), float(dy)
        self.x = (np.arange(shape[1]) + 0.5) * self.dx
        self.y = (np.arange(shape[0]) + 0.5) * self.dy
        self._model_parameters(delta0, beta, alpha, delta_range, seed, inlet_A)
        self.west_code, self.east_code, self.J0 = _x_bcs(west, east)
        if y not in _Y_BC:
            raise ValueError(f"y boundary must be 'no_flux' or 'periodic', got {y!r}")
        self.y_code = _Y_BC[y]
        self._start(dt_max, cfl)

    def mass(self):
        return float(self.h.sum() * self.dx * self.dy)

    def advance(self, t_stop, max_steps=100_000_000):
        t, n, mi, mo = _k.advance_2d(self.A, self.h, self.dx, self.dy, self.t, float(t_stop), self.dt_max,
                                     self.cfl, self.delta0, self.beta, self.alpha, self.dlo, self.dhi, self.seed, self.west_code,
                                     self.east_code, self.y_code, self.J0, int(max_steps), self.h_max, self.u_max,
                                     self.inlet_mode, self.inlet_value)
        return self._record(t, n, mi, mo)
