"""The kinematic two-layer model as a config scene: ``[scene] equations = "two_layer_kinematic"``.

Equations (physics.md section 8; BCRE 1994-95, Boutreux-Raphael-de Gennes 1998), x horizontal and downhill:

    R_t + (v R)_x = Gamma + D R_xx,   H_t = -Gamma - omega (x - x_axis)
    BCRE: Gamma = gamma (theta - theta_r) R;   BRdG: Gamma = v_up (theta - theta_n) where R > r_min

The scheme is `savage_hutter.core.erosion` (kernels) driven by `savage_hutter.models.erosion.Kinematic1D/2D`.
In the output, ``h`` is the rolling thickness R, ``b`` the static surface H (with a time dimension),
``static_thickness`` = H - B (NaN without a bedrock, e.g. a drum), ``bed_change`` = H - H(t = 0) (deposition
> 0, the erosion/deposition map), ``static_relief`` = H minus the initial plane of ``[initial]`` (a disturbance), ``u`` (``v``) the rolling velocity (v along x in 1D where R > 0; in 2D the
steepest-descent direction of H times v, slowed below the slope s_min).

Sections taken by the scene (`CONFIG_KEYS`, or `config_keys(dimension)` for the exact per-dimension schema;
``[scene]``, ``[time]`` and ``[output]`` are the runner's):

- ``[erosion]`` ``law`` ("bcre": ``gamma``, ``theta_r_deg``; "brdg": ``v_up``, ``theta_n_deg``, ``r_min``),
  ``rolling_speed`` (v, required), ``diffusion`` (D, m^2/s, 0), ``theta_max_deg``/``v_max`` (spontaneous
  avalanching, off), ``erodible_thickness`` (H - B at t = 0: a number >= 0, or a CSV ``x,thickness`` in 1D;
  a negative number (default) means no bedrock), 1D: ``rotation`` (drum omega, 1/s; needs no bedrock) and
  ``axis`` (default the domain centre); 2D: ``s_min`` (1e-3) and ``source = {rate, x, y, radius, t_end}``.
- ``[domain]`` ``x_min`` (0), ``x_max``, ``cells``; 2D also ``y_min`` (0), ``y_max``, ``cells_y``.
- ``[initial]`` ``static_slope_deg`` (the static surface falls along +x at this angle, 0), ``static_height``
  (H at x = x_max, 0), ``rolling`` (uniform R at t = 0, 0), 1D ``static_bump = {center, width, amplitude}``
  (a Gaussian added to the static surface: the disturbance that travels uphill at v_up or gamma R0).
- ``[numerics]`` ``order`` (1 or 2; 1D only, 2D is first order), ``cfl`` (0.9, in (0, 1]), ``max_steps``.
- ``[boundary]`` 1D ``left`` = "wall" | "open" | ``{ inflow = { flux = Q } }`` (the pouring of a heap, m^2/s),
  ``right`` = "wall" | "open"; 2D ``west``/``east``/``south``/``north`` = "wall" | "open" (default "open").
"""
from __future__ import annotations

import math

import numpy as np

from ..core.chute1d import STATUS_OK
from ..schema import (ConfigError, Key, closed_interval, non_negative, positive, prune_filled, same_value,
                      scene_dimension, validate_table)
from .erosion import Kinematic1D, Kinematic2D
from .erosion_coupled import EROSION as _COUPLED, LAW_KEYS, SOURCE, exchange_law_from_config

__all__ = ["CONFIG_KEYS", "config_keys", "validate_section", "KinematicScene"]

_SHARED = {key: _COUPLED[key] for key in ("law", "gamma", "theta_r_deg", "v_up", "theta_n_deg", "theta_max_deg",
                                           "v_max")}
_EROSION_1D = _SHARED | {
    "r_min": Key(float, 0.0, "brdg: exchange only where R > r_min (m)", check=non_negative),
    "rolling_speed": Key(float, doc="rolling speed v (m/s, downhill)", check=positive),
    "diffusion": Key(float, 0.0, "rolling-layer diffusion D (m^2/s)", check=non_negative),
    "erodible_thickness": Key((float, str), -1.0, "H - B at t = 0 (m; negative: no bedrock) or a CSV x,thickness"),
    "rotation": Key(float, 0.0, "drum rotation omega (1/s; > 0 lifts the uphill side; needs no bedrock)"),
    "axis": Key(float, math.nan, "drum axis x (m; default the domain centre)"),
}
_EROSION_2D = {kk: v for kk, v in _EROSION_1D.items() if kk not in ("rotation", "axis")} | {
    "erodible_thickness": Key(float, -1.0, "H - B at t = 0 (m; negative: no bedrock)"),
    "s_min": Key(float, 1e-3, "slope below which the grains slow down", check=positive),
    "source": Key(dict, {}, "pouring {rate (m/s), x, y, radius, t_end}"),
}
_DOMAIN_1D = {
    "x_min": Key(float, 0.0, "uphill end (m)"),
    "x_max": Key(float, doc="downhill end (m)"),
    "cells": Key(int, doc="cells along x", check=positive),
}
_DOMAIN_2D = _DOMAIN_1D | {
    "y_min": Key(float, 0.0, "one side (m)"),
    "y_max": Key(float, doc="the other side (m)"),
    "cells_y": Key(int, doc="cells along y", check=positive),
}
INITIAL = {
    "static_slope_deg": Key(float, 0.0, "the static surface H falls along +x at this angle (degrees)",
                            check=closed_interval(-89.0, 89.0)),
    "static_height": Key(float, 0.0, "H at x = x_max (m)"),
    "rolling": Key(float, 0.0, "uniform rolling thickness R at t = 0 (m)", check=non_negative),
    "static_bump": Key(dict, {}, "1D: a Gaussian bump {center (m), width (m), amplitude (m)} on the static surface"),
}
BUMP = {"center": Key(float, doc="bump centre x (m)"), "width": Key(float, doc="bump e-folding half-width (m)",
                                                                    check=positive),
        "amplitude": Key(float, doc="bump height (m)")}
NUMERICS = {
    "order": Key(int, 2, "1 or 2 (2D: 1)", check=lambda v: None if v in (1, 2) else "must be 1 or 2"),
    "cfl": Key(float, 0.9, "Courant number", check=lambda v: None if 0 < v <= 1 else "must lie in (0, 1]"),
    "max_steps": Key(int, 100_000_000, "abort the run after this many steps", check=positive),
}

_NUMERICS_2D = {kk: v for kk, v in NUMERICS.items() if kk != "order"}  # 2D is first order


def _side(allowed, inflow=False):
    def check(value):
        if isinstance(value, str):
            return None if value in allowed else "allowed: " + ", ".join(f'"{a}"' for a in allowed) + (
                ", or { inflow = { flux = Q } }" if inflow else "")
        if inflow and isinstance(value, dict) and set(value) == {"inflow"} and isinstance(value["inflow"], dict) \
                and set(value["inflow"]) == {"flux"} and isinstance(value["inflow"]["flux"], (int, float)) \
                and not isinstance(value["inflow"]["flux"], bool) and value["inflow"]["flux"] >= 0:
            return None
        return "must be " + " or ".join(f'"{a}"' for a in allowed) + (" or { inflow = { flux = Q >= 0 } }" if inflow else "")
    return check


_BOUNDARY_1D = {
    "left": Key((str, dict), "wall", 'uphill end: "wall", "open" or { inflow = { flux = Q } } (m^2/s)',
                check=_side(("wall", "open"), inflow=True)),
    "right": Key(str, "wall", 'downhill end: "wall" or "open"', check=_side(("wall", "open"))),
}
_BOUNDARY_2D = {e: Key(str, "open", f'{e} side: "wall" or "open"', check=_side(("wall", "open")))
                for e in ("west", "east", "south", "north")}


def config_keys(dimension: int) -> dict[str, dict[str, Key]]:
    """The schema of every section the kinematic scene takes, for ``[scene] dimension`` 1 or 2."""
    two = dimension == 2
    return {"erosion": _EROSION_2D if two else _EROSION_1D, "domain": _DOMAIN_2D if two else _DOMAIN_1D,
            "initial": INITIAL, "numerics": _NUMERICS_2D if two else NUMERICS,
            "boundary": _BOUNDARY_2D if two else _BOUNDARY_1D}


# the union over both dimensions; from_config re-validates against config_keys(dimension)
CONFIG_KEYS: dict[str, dict[str, Key]] = {
    "erosion": _EROSION_1D | _EROSION_2D | {"erodible_thickness": _EROSION_1D["erodible_thickness"]},
    "domain": _DOMAIN_1D | {"y_min": _DOMAIN_2D["y_min"], "y_max": Key(float, 0.0, "2D: the other side (m)"),
                            "cells_y": Key(int, 0, "2D: cells along y")},
    "initial": INITIAL,
    "numerics": NUMERICS,
    "boundary": _BOUNDARY_1D | _BOUNDARY_2D,
}


def _section(cfg, name: str, dimension: int) -> dict:
    schema = config_keys(dimension)[name]
    raw = prune_filled(dict(cfg.get(name, {}) or {}), schema, CONFIG_KEYS[name])
    if name == "erosion":
        law = raw.get("law")
        if not isinstance(law, str) or law not in LAW_KEYS:
            raise ConfigError("erosion.law", f"got {law!r}; allowed: \"bcre\", \"brdg\"")
        other = set().union(*LAW_KEYS.values()) - LAW_KEYS[law]
        defaults = {kk: v for kk, v in raw.items() if kk in other and same_value(v, schema[kk].default)}
        raw = {kk: v for kk, v in raw.items() if kk not in defaults}
        for kk in raw:
            if kk in other:
                raise ConfigError(f"erosion.{kk}", f"not used with law = \"{law}\"")
        for kk in ("gamma", "theta_r_deg") if law == "bcre" else ("v_up", "theta_n_deg"):
            if kk not in raw:
                raise ConfigError(f"erosion.{kk}", f"missing; law = \"{law}\" needs it")
        out = validate_table(name, raw, {kk: v for kk, v in schema.items() if kk not in other})
        if out["theta_max_deg"] < 90.0 and not out["v_max"] > 0:
            raise ConfigError("erosion.v_max", "theta_max_deg < 90 needs v_max > 0")
        if out.get("source"):
            out["source"] = validate_table("erosion.source", out["source"], SOURCE)
        return out
    return validate_table(name, raw, schema)


def validate_section(cfg, name: str, dimension: int) -> dict:
    """One section of a kinematic scene with the cross-key rules of from_config (law-specific keys, required law
    parameters, theta_max_deg/v_max, the source table): for `savage-hutter check` to catch what `run` would."""
    return _section(cfg, name, dimension)


class KinematicScene:
    """A 1D or 2D kinematic BCRE/BRdG run built from a validated config (see the module docstring).

    Attributes: ``time``, ``steps``, ``x``, ``y`` (2D), ``dimension``, ``model`` (the Kinematic1D/2D).
    """

    def __init__(self, model, dimension: int):
        self.model = model
        self.dimension = dimension
        self.h0 = model.h.copy()

    @classmethod
    def from_config(cls, cfg) -> "KinematicScene":
        dimension = scene_dimension(cfg)
        ero = _section(cfg, "erosion", dimension)
        dom = _section(cfg, "domain", dimension)
        ini = _section(cfg, "initial", dimension)
        num = _section(cfg, "numerics", dimension)
        bnd = _section(cfg, "boundary", dimension)
        if not dom["x_max"] > dom["x_min"]:
            raise ConfigError("domain.x_max", f"got {dom['x_max']!r}; must exceed x_min = {dom['x_min']!r}")
        law = exchange_law_from_config(ero, r_min_default=0.0)
        slope = math.tan(math.radians(ini["static_slope_deg"]))
        x_max = dom["x_max"]
        plane = lambda x: ini["static_height"] + slope * (x_max - x)
        static = plane
        if ini["static_bump"]:
            if dimension == 2:
                raise ConfigError("initial.static_bump", "1D only")
            bump = validate_table("initial.static_bump", ini["static_bump"], BUMP)
            static = lambda x: plane(x) + bump["amplitude"] * np.exp(-((x - bump["center"]) / bump["width"]) ** 2)
        thick = ero["erodible_thickness"]
        try:
            if dimension == 1:
                if dom["cells"] < 2:
                    raise ConfigError("domain.cells", "must be >= 2")
                if isinstance(thick, str):
                    from topography.chute import read_columns

                    path = cfg.path(thick) if hasattr(cfg, "path") else thick
                    xs, ts = read_columns(path, ("x", "thickness"), "erosion.erodible_thickness")
                    if np.any(ts < 0):
                        raise ConfigError("erosion.erodible_thickness", f"{path}: thickness must be >= 0")
                    erodible = lambda x: np.interp(x, xs, ts)
                else:
                    erodible = thick if thick >= 0 else None
                if ero["rotation"] != 0.0 and erodible is not None:
                    raise ConfigError("erosion.rotation", "a drum has no bedrock: leave erodible_thickness unset")
                left = bnd["left"]
                left = ("inflow", float(left["inflow"]["flux"])) if isinstance(left, dict) else left
                axis = None if math.isnan(ero["axis"]) else ero["axis"]
                model = Kinematic1D(dom["x_min"], dom["x_max"], dom["cells"], static=static, law=law,
                                    rolling_speed=ero["rolling_speed"], erodible_thickness=erodible,
                                    rolling=ini["rolling"], diffusion=ero["diffusion"], left=left,
                                    right=bnd["right"], rotation=ero["rotation"], axis=axis, order=num["order"],
                                    cfl=num["cfl"], max_steps=num["max_steps"])
            else:
                if not dom["y_max"] > dom["y_min"]:
                    raise ConfigError("domain.y_max", f"got {dom['y_max']!r}; must exceed y_min = {dom['y_min']!r}")
                nx, ny = dom["cells"], dom["cells_y"]
                dx = (dom["x_max"] - dom["x_min"]) / nx
                dy = (dom["y_max"] - dom["y_min"]) / ny
                x = dom["x_min"] + (np.arange(nx) + 0.5) * dx
                y = dom["y_min"] + (np.arange(ny) + 0.5) * dy
                X, Y = np.meshgrid(x, y)
                source = 0.0
                src = ero["source"]
                if src:
                    disc = (X - src["x"]) ** 2 + (Y - src["y"]) ** 2 <= src["radius"] ** 2
                    if not disc.any():
                        raise ConfigError("erosion.source", "the pouring disc covers no cell centre")
                    source = np.where(disc, src["rate"], 0.0)
                model = Kinematic2D((ny, nx), dx, dy, static=static(X), law=law, rolling_speed=ero["rolling_speed"],
                                    erodible_thickness=thick if thick >= 0 else None, rolling=ini["rolling"],
                                    source=source, diffusion=ero["diffusion"], boundaries=dict(bnd),
                                    s_min=ero["s_min"], cfl=num["cfl"], origin=(dom["x_min"], dom["y_min"]),
                                    max_steps=num["max_steps"])
                model.source_t_end = src.get("t_end", -1.0) if src else -1.0
        except ValueError as exc:
            if isinstance(exc, ConfigError):
                raise
            raise ConfigError("erosion", str(exc)) from None
        scene = cls(model, dimension)
        scene.plane = plane(model.x) if dimension == 1 else plane(np.meshgrid(model.x, model.y)[0])
        return scene

    # -- the runner's interface
    @property
    def time(self) -> float:
        return self.model.t

    @property
    def steps(self) -> int:
        return self.model.steps

    @property
    def x(self) -> np.ndarray:
        return self.model.x

    @property
    def y(self):
        return self.model.y if self.dimension == 2 else None

    def advance(self, t_stop: float, max_steps: int) -> int:
        """At most max_steps steps towards t_stop; the status codes of core.chute1d. A 2D pouring source stops
        at its t_end (the step lands on it)."""
        m = self.model
        t_end = getattr(m, "source_t_end", -1.0)
        if self.dimension == 2 and t_end >= 0 and m.t < t_end < t_stop and np.any(m.source):
            before = m.steps
            code = m.advance(t_end, max_steps)
            if code != STATUS_OK:
                return code
            m.source[...] = 0.0
            max_steps -= m.steps - before
        elif self.dimension == 2 and t_end >= 0 and m.t >= t_end:
            m.source[...] = 0.0
        return m.advance(t_stop, max_steps)

    def _velocity(self):
        m = self.model
        if self.dimension == 1:
            return {"u": np.where(m.r > 0, m.v, 0.0)}
        gy, gx = np.gradient(m.h, m.dy, m.dx)
        g = np.sqrt(gx * gx + gy * gy)
        scale = np.where(m.r > 0, m.v / np.maximum(g, m.s_min), 0.0)
        return {"u": -gx * scale, "v": -gy * scale}

    def frame(self) -> dict:
        m = self.model
        out = {"h": m.r.copy(), "b": m.h.copy(),
               "static_thickness": np.where(np.isfinite(m.b), m.h - m.b, np.nan),
               "bed_change": m.h - self.h0, "static_relief": m.h - self.plane}
        out.update(self._velocity())
        return out

    def volume(self) -> float:
        """Rolling volume: sum R dx (1D, m^2) or sum R dx dy (2D, m^3)."""
        m = self.model
        return float(m.r.sum() * m.dx * (m.dy if self.dimension == 2 else 1.0))

    def peaks(self) -> dict:
        """h_max: the largest R of every step; speed_max: v wherever R was ever > 0 (the rolling speed is fixed)."""
        m = self.model
        return {"h_max": m.r_peak.copy(), "speed_max": np.where(m.r_peak > 0, m.v, 0.0)}

    def mass_error(self) -> float:
        return self.model.mass_error()
