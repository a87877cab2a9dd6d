"""The Aranson–Tsimring order-parameter model as a config scene: ``[scene] equations = "order_parameter"``.

Equations, scheme and stability limit: `savage_hutter.models.order_parameter` and
`savage_hutter.core.order_parameter` (physics.md §9; the seed lecture):

    A_t = Λ A + ∇²A + (8(2 − δ)/(3π)) A² − (3/4) A³,   Λ = δ − 1 − π²/(4h²),   δ = δ0 − β h_x,
    h_t + ∂x J = 0,   J = α A h³   (x downhill; the transverse flux is neglected, as in the lecture).

Everything is in the lecture's dimensionless units (lengths ~ grain diameters, time ~ the order-parameter
relaxation time), including `[domain]` and `[time]`.

Output fields of `frame()`: ``h``, ``A`` and the depth-averaged downhill velocity ``u = J/h = α A h²``
(the depth-integrated flux per unit thickness of the lecture's shear profile; 0 where A = 0), plus ``v = 0``
in 2D (no transverse flux in the model). `volume()` is Σ h Δx (1D) or Σ h Δx Δy (2D, x and y along the
inclined plane, so no 1/cos θ). `peaks()` are maxima over every time step.

Config sections taken by the scene (`CONFIG_KEYS`, or `config_keys(dimension)` for the exact per-dimension
schema; ``[scene]``, ``[time]`` and ``[output]`` are the runner's):

- ``[order_parameter]`` ``delta0`` (required), ``beta`` (0), ``alpha`` (0; 0 freezes h),
  ``delta_range`` ([] = no clip, or [lo, hi]), ``seed`` (0), ``inlet_A`` (the condition on A at a fixed-flux
  inlet: ``"flux"``, the default, A = J0/(α h³) on the inlet face capped at 2/√3, the lecture's J = α A h³ = J0
  and grid-convergent; ``"zero_gradient"``, ∂A/∂x = 0, the default before this release, which has no grid limit
  when the inlet layer is solid; or a number ≥ 0, A on the face. Only used with a ``{ flux = J0 }`` uphill end).
- ``[numerics]`` ``cfl`` (0.5, in (0, 0.9]), ``dt_max`` (0.05), ``max_steps``.
- ``[domain]`` ``x_min`` (0), ``x_max``, ``cells``; in 2D also ``y_min`` (0), ``y_max``, ``cells_y``.
- ``[initial]`` ``thickness`` (uniform h0), ``A`` (uniform A0, default 0), ``perturbation``
  (``{shape = "disc", center = [x] or [x, y], radius, A}`` sets A inside the disc / interval;
  ``{shape = "box", x_start, x_end, A}`` a band across the slope), or ``file`` (NetCDF with ``h`` and ``A``
  on the cell centres, 1D ``(x,)`` or 2D ``(y, x)``; then ``thickness`` must not be given).
- ``[boundary]`` 1D ``left``/``right``, 2D ``west``/``east``/``south``/``north``: uphill end (left/west)
  ``"no_flux"``, ``"periodic"`` or ``{ flux = J0 }`` (the lecture's hopper inlet J = J0; A there: ``inlet_A``);
  downhill end (right/east) ``"no_flux"``, ``"outflow"`` or ``"periodic"``; across (south/north, equal)
  ``"no_flux"`` or ``"periodic"``.

The Saint-Venant friction law ``[friction] law = "order_parameter"`` is a different thing (docs/friction.md);
it is 1D-only this release, and a 2D Saint-Venant run with it must be rejected with
``ConfigError("friction.law", '"order_parameter" is 1D only (the 2D Saint-Venant solver has no A field)')``.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..core.chute1d import STATUS_NONFINITE, STATUS_OK, STATUS_STEP_LIMIT
from ..schema import (ConfigError, Key, non_negative, positive, prune_filled, same_value, scene_dimension,
                      validate_table)
from .order_parameter import OrderParameter1D, OrderParameter2D

__all__ = ["CONFIG_KEYS", "config_keys", "validate_section", "OrderParameterScene"]


def _cfl(v):
    return None if 0.0 < v <= 0.9 else "must lie in (0, 0.9]"


def _range(v):
    if v == []:
        return None
    if len(v) == 2 and all(isinstance(a, (int, float)) and not isinstance(a, bool) for a in v) and v[0] < v[1]:
        return None
    return "must be [] (no clip) or [lo, hi] with lo < hi"


def _inlet(v):
    if isinstance(v, str):
        return None if v in ("no_flux", "periodic") else 'allowed: "no_flux", "periodic" or { flux = J0 }'
    if set(v) != {"flux"} or isinstance(v["flux"], bool) or not isinstance(v["flux"], (int, float)) \
            or not (math.isfinite(v["flux"]) and v["flux"] >= 0):
        return "must be { flux = J0 } with a number J0 >= 0"
    return None


INLET_A_NAMES = ("flux", "zero_gradient")


def _inlet_A(v):
    if isinstance(v, str):
        return None if v in INLET_A_NAMES else \
            'allowed: "flux" (A = J0/(alpha h^3) on the inlet face), "zero_gradient" (dA/dx = 0) or a number >= 0'
    return None if v >= 0 else 'must be "flux", "zero_gradient" or a number >= 0 (A on the inlet face)'


def _outlet(v):
    return None if v in ("no_flux", "periodic", "outflow") else 'allowed: "no_flux", "outflow", "periodic"'


def _across(v):
    return None if v in ("no_flux", "periodic") else 'allowed: "no_flux", "periodic"'


ORDER_PARAMETER = {
    "delta0": Key(float, doc="δ0, the chute's stress ratio (tanθ − tanφ1)/(tanφ2 − tanφ1)"),
    "beta": Key(float, 0.0, "β, local-slope coupling in δ = δ0 − β h_x"),
    "alpha": Key(float, 0.0, "α, mobility in J = α A h³ (0 freezes h)", check=non_negative),
    "delta_range": Key(list, [], "[] or [lo, hi]: clip δ (keeps large β|h_x| well posed)", check=_range),
    "seed": Key(float, 0.0, "floor ε for A where the solid is linearly unstable (Λ > 0)", check=non_negative),
    "inlet_A": Key((str, float), "flux", 'A at a fixed-flux inlet: "flux" (J0/(α h³) on the face, capped at 2/√3), '
                   '"zero_gradient" (∂A/∂x = 0) or a number >= 0', check=_inlet_A),
}
NUMERICS = {
    "cfl": Key(float, 0.5, "Courant number of the explicit mass/slope coupling", check=_cfl),
    "dt_max": Key(float, 0.05, "largest time step (accuracy of the first-order A step)", check=positive),
    "max_steps": Key(int, 100_000_000, "abort the run after this many time steps", check=positive),
}
_DOMAIN_1D = {
    "x_min": Key(float, 0.0, "uphill end"),
    "x_max": Key(float, doc="downhill end"),
    "cells": Key(int, doc="cells along x (downhill)", check=positive),
}
_DOMAIN_2D = dict(_DOMAIN_1D, **{
    "y_min": Key(float, 0.0, "one side across the slope"),
    "y_max": Key(float, doc="the other side"),
    "cells_y": Key(int, doc="cells across the slope", check=positive),
})
INITIAL = {
    "thickness": Key(float, -1.0, "uniform layer thickness h0 (required unless file)"),
    "A": Key(float, 0.0, "uniform order parameter A0 (>= 0)", check=non_negative),
    "perturbation": Key(dict, {}, '{shape = "disc", center, radius, A} or {shape = "box", x_start, x_end, A}'),
    "file": Key(str, "", "NetCDF with h and A on the cell centres"),
}
_BOUNDARY_1D = {
    "left": Key((str, dict), "no_flux", 'uphill end: "no_flux", "periodic" or { flux = J0 }', check=_inlet),
    "right": Key(str, "outflow", 'downhill end: "no_flux", "outflow" or "periodic"', check=_outlet),
}
_BOUNDARY_2D = {
    "west": Key((str, dict), "no_flux", 'uphill end: "no_flux", "periodic" or { flux = J0 }', check=_inlet),
    "east": Key(str, "outflow", 'downhill end: "no_flux", "outflow" or "periodic"', check=_outlet),
    "south": Key(str, "periodic", 'across the slope: "no_flux" or "periodic" (same as north)', check=_across),
    "north": Key(str, "periodic", 'across the slope: "no_flux" or "periodic" (same as south)', check=_across),
}
_PERTURBATION = {
    "disc": {"shape": Key(str), "center": Key(list, doc="[x] (1D) or [x, y] (2D)"),
             "radius": Key(float, check=positive), "A": Key(float, check=non_negative)},
    "box": {"shape": Key(str), "x_start": Key(float), "x_end": Key(float), "A": Key(float, check=non_negative)},
}


def config_keys(dimension: int) -> dict[str, dict[str, Key]]:
    """The schema of every section the scene takes, for ``[scene] dimension`` 1 or 2."""
    two = dimension == 2
    return {
        "order_parameter": ORDER_PARAMETER,
        "numerics": NUMERICS,
        "domain": _DOMAIN_2D if two else _DOMAIN_1D,
        "initial": INITIAL,
        "boundary": _BOUNDARY_2D if two else _BOUNDARY_1D,
    }


# The union over both dimensions (the 2D-only keys are y_min, y_max, cells_y and west/east/south/north);
# `OrderParameterScene.from_config` re-validates each section against `config_keys(dimension)`, so a
# 2D-only key in a 1D run is an error there.
CONFIG_KEYS: dict[str, dict[str, Key]] = {
    "order_parameter": ORDER_PARAMETER,
    "numerics": NUMERICS,
    "domain": {**_DOMAIN_2D, "y_max": Key(float, 0.0, "2D: the other side"),
               "cells_y": Key(int, 0, "2D: cells across the slope")},
    "initial": INITIAL,
    "boundary": {**_BOUNDARY_1D, **_BOUNDARY_2D},
}


def _section(cfg, name: str, dimension: int) -> dict:
    schema = config_keys(dimension)[name]
    out = validate_table(name, prune_filled(dict(cfg.get(name, {}) or {}), schema, CONFIG_KEYS[name]), schema)
    if name == "order_parameter":
        _check_inlet_A(cfg, out, dimension)
    return out


def _check_inlet_A(cfg, op: dict, dimension: int) -> None:
    """A non-default ``inlet_A`` needs a fixed-flux uphill end (keys a module does not use are errors)."""
    if same_value(op["inlet_A"], ORDER_PARAMETER["inlet_A"].default):
        return
    side = "west" if dimension == 2 else "left"
    if not isinstance(cfg.get("boundary", {}) or {}, dict):
        return  # reported as boundary's own error
    uphill = _section(cfg, "boundary", dimension)[side]  # a bad boundary value is reported first
    if not isinstance(uphill, dict):
        raise ConfigError("order_parameter.inlet_A", f"got {op['inlet_A']!r}; only used with a fixed-flux inlet, "
                          f"boundary.{side} = {{ flux = J0 }} (boundary.{side} is {uphill!r})")


def validate_section(cfg, name: str, dimension: int) -> dict:
    """One section with the cross-key rules of from_config that need no other file (a non-default inlet_A needs a
    fixed-flux uphill end): for `savage-hutter check` and `load_config` to catch what `run` would."""
    schema = config_keys(dimension)[name]
    out = validate_table(name, cfg.get(name, {}), schema)
    if name == "order_parameter":
        _check_inlet_A(cfg, out, dimension)
    return out


class OrderParameterScene:
    """A 1D or 2D order-parameter run built from a validated config (see the module docstring).

    Attributes: ``time``, ``steps``, ``x`` (cell centres), ``y`` (2D), ``dimension``, ``mass_in`` and
    ``mass_out`` (boundary budget), and ``model`` (the underlying `OrderParameter1D`/`OrderParameter2D`).
    """

    def __init__(self, model, dimension: int, x: np.ndarray, y: np.ndarray | None, max_steps: int):
        self.model = model
        self.dimension = dimension
        self.x = x
        self.y = y
        self.max_steps = max_steps

    # ------------------------------------------------------------------------------ construction
    @classmethod
    def from_config(cls, cfg) -> "OrderParameterScene":
        """cfg: a mapping of section dicts keyed like the TOML (``scene``, ``domain``, ``initial``,
        ``boundary``, ``order_parameter``, ``numerics``; validated or raw). Relative file names are resolved
        against ``cfg.base_dir`` when cfg has one. Raises `ConfigError`."""
        dimension = scene_dimension(cfg)
        op = _section(cfg, "order_parameter", dimension)
        num = _section(cfg, "numerics", dimension)
        dom = _section(cfg, "domain", dimension)
        ini = _section(cfg, "initial", dimension)
        bnd = _section(cfg, "boundary", dimension)
        base = Path(getattr(cfg, "base_dir", ".") or ".")

        if not dom["x_max"] > dom["x_min"]:
            raise ConfigError("domain.x_max", f"got {dom['x_max']!r}; must exceed x_min = {dom['x_min']!r}")
        nx = dom["cells"]
        dx = (dom["x_max"] - dom["x_min"]) / nx
        x = dom["x_min"] + (np.arange(nx) + 0.5) * dx
        y = None
        shape = (nx,)
        if dimension == 2:
            if not dom["y_max"] > dom["y_min"]:
                raise ConfigError("domain.y_max", f"got {dom['y_max']!r}; must exceed y_min = {dom['y_min']!r}")
            ny = dom["cells_y"]
            dy = (dom["y_max"] - dom["y_min"]) / ny
            y = dom["y_min"] + (np.arange(ny) + 0.5) * dy
            shape = (ny, nx)
        h0, A0 = cls._initial(ini, x, y, shape, base)

        delta_range = tuple(float(v) for v in op["delta_range"]) or None
        common = dict(delta0=op["delta0"], beta=op["beta"], alpha=op["alpha"], dt_max=num["dt_max"],
                      cfl=num["cfl"], delta_range=delta_range, seed=op["seed"], inlet_A=op["inlet_A"])
        try:
            if dimension == 1:
                left, right = bnd["left"], bnd["right"]
                if (left == "periodic") != (right == "periodic"):
                    raise ConfigError("boundary.right", "periodic must be set on both ends (left and right)")
                model = OrderParameter1D(h=h0, A=A0, dx=dx, left=left, right=right, **common)
            else:
                west, east = bnd["west"], bnd["east"]
                if (west == "periodic") != (east == "periodic"):
                    raise ConfigError("boundary.east", "periodic must be set on both ends (west and east)")
                if bnd["south"] != bnd["north"]:
                    raise ConfigError("boundary.north", f"got {bnd['north']!r}; must equal south ({bnd['south']!r})")
                model = OrderParameter2D(h=h0, A=A0, dx=dx, dy=dy, west=west, east=east, y=bnd["south"], **common)
        except ValueError as exc:
            if isinstance(exc, ConfigError):
                raise
            raise ConfigError("order_parameter", str(exc)) from None
        model.x = x
        if y is not None:
            model.y = y
        return cls(model, dimension, x, y, num["max_steps"])

    @staticmethod
    def _initial(ini, x, y, shape, base):
        if ini["file"]:
            if ini["thickness"] != -1.0:
                raise ConfigError("initial.thickness", "give either thickness or file, not both")
            import xarray as xr
            path = base / ini["file"]
            try:
                with xr.open_dataset(path, decode_times=False) as ds:
                    h = np.asarray(ds["h"].values, dtype=float)
                    A = np.asarray(ds["A"].values, dtype=float) if "A" in ds else np.zeros_like(h)
            except (OSError, KeyError, ValueError) as exc:
                raise ConfigError("initial.file", f"{path}: {exc}") from None
            if h.shape != shape or A.shape != shape:
                raise ConfigError("initial.file", f"{path}: h and A must have shape {shape}, got {h.shape}")
            if np.any(~np.isfinite(h)) or np.any(h < 0) or np.any(~np.isfinite(A)):
                raise ConfigError("initial.file", f"{path}: h must be finite and >= 0, A finite")
            return h, A
        if ini["thickness"] < 0.0:
            raise ConfigError("initial.thickness", "missing; must be a number >= 0 (or give file)")
        h = np.full(shape, ini["thickness"])
        A = np.full(shape, ini["A"])
        pert = ini["perturbation"]
        if pert:
            kind = pert.get("shape")
            if not isinstance(kind, str) or kind not in _PERTURBATION:
                raise ConfigError("initial.perturbation.shape", f'got {kind!r}; allowed: "disc", "box"')
            p = validate_table("initial.perturbation", pert, _PERTURBATION[kind])
            X = x if y is None else np.meshgrid(x, y)[0]
            if kind == "box":
                mask = (X >= p["x_start"]) & (X <= p["x_end"])
            else:
                c = p["center"]
                if len(c) != (1 if y is None else 2) or not all(isinstance(v, (int, float)) for v in c):
                    raise ConfigError("initial.perturbation.center",
                                      f"got {c!r}; must be [x] in 1D or [x, y] in 2D")
                r2 = (X - c[0]) ** 2
                if y is not None:
                    r2 = r2 + (np.meshgrid(x, y)[1] - c[1]) ** 2
                mask = r2 < p["radius"] ** 2
            A = np.where(mask, p["A"], A)
        return h, A

    # ------------------------------------------------------------------------------ running
    @property
    def time(self) -> float:
        return self.model.t

    @property
    def steps(self) -> int:
        return self.model.steps

    @property
    def mass_in(self) -> float:
        return self.model.mass_in

    @property
    def mass_out(self) -> float:
        return self.model.mass_out

    def advance(self, t_stop: float, max_steps: int | None = None) -> int:
        """Advance towards t_stop by at most max_steps steps; returns STATUS_OK, STATUS_STEP_LIMIT (stopped
        short of t_stop) or STATUS_NONFINITE (of `savage_hutter.core.chute1d`). h < 0 cannot occur."""
        max_steps = self.max_steps if max_steps is None else int(max_steps)
        try:
            self.model.advance(float(t_stop), max_steps=max_steps)
        except FloatingPointError:
            return STATUS_NONFINITE
        if self.model.t < t_stop:
            return STATUS_STEP_LIMIT
        return STATUS_OK

    def frame(self) -> dict[str, np.ndarray]:
        """Copies of h, u (= α A h², downhill), A, and v (= 0) in 2D; arrays (nx,) or (ny, nx)."""
        out = {"h": self.model.h.copy(), "u": self.model.velocity(), "A": self.model.A.copy()}
        if self.dimension == 2:
            out["v"] = np.zeros_like(out["h"])
        return out

    def volume(self) -> float:
        """Σ h Δx (1D) or Σ h Δx Δy (2D)."""
        return self.model.mass()

    def peaks(self) -> dict[str, np.ndarray]:
        """Maxima over every time step so far: ``h_max`` and ``speed_max`` (of α A h²)."""
        return {"h_max": self.model.h_max.copy(), "speed_max": self.model.u_max.copy()}
