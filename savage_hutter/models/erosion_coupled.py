"""Coupled two-layer erosion/deposition (issue 7, mode 2): a Saint-Venant flow over an erodible static bed.

The flowing layer is the Saint-Venant layer (h, hu) of the existing drivers (`grids.chute1d.Chute` in 1D,
`grids.raster2d.Raster2D` in 2D), with any friction law. The static layer S = b - b_rock >= 0 lies on a
fixed bedrock b_rock; the exchange Gamma (static -> flow positive; physics.md section 8, written for the
flowing layer's thickness) is

    BCRE (Bouchaud et al. 1994):            Gamma = gamma (tan(alpha) - tan(theta_r)) h
    BRdG (Boutreux, Raphael, de Gennes 1998): Gamma = v_up (tan(alpha) - tan(theta_n))   where h > r_min

with alpha the inclination of the static surface (1D: alpha = theta_chute - atan(b_x), b the bed offset
normal to the chute; 2D: tan(alpha) = |grad z|). It is an operator split: after every Saint-Venant step of
length dt the kernels `core.erosion.coupled_exchange_1d/2d` solve

    h_t = Gamma,   S_t = b_t = -Gamma,   (hu)_t = 0 for erosion,   u_t = 0 for deposition

over dt: eroded grains enter the flow at rest (momentum conserved, u drops), deposited grains leave with the
flow's velocity. The exchange is bounded (-h <= e <= S): the bed never goes below the bedrock and h stays
>= 0, so static + flowing mass is conserved cell by cell. Erosion needs a moving flow (hu != 0); deposition
works on a resting layer too. BCRE is integrated exactly for the frozen slope (h e^{k dt}); both laws are
sub-cycled so the static waves (speed v_up or gamma h) move at most 0.9 cells per sub-step. The slope the flow
feels changes with b: in 1D the driver's bed-offset array is updated in place (its gradient enters the
gravity source and the well-balanced reconstruction at the next step); in 2D the geometry (slopes, metric,
cos) is precomputed by Raster2D, so it is rebuilt from the updated bed every `rebuild_every` steps through
the public API (`Raster2D.from_arrays` + `set_state`), carrying over time, steps, peak fields and budgets.

    from savage_hutter.models.erosion_coupled import Coupled1D
    run = Coupled1D.from_config(cfg)          # cfg: validated sections incl. [erosion] (CONFIG_KEYS)
    run.advance(10.0, 10**6); run.frame()     # h, u, static_thickness, b, bed_change
"""
from __future__ import annotations

import math

import numpy as np

from ..core import boundary1d as bc
from ..core import chute1d as kernels
from ..core import erosion as k
from ..schema import ConfigError, Key, non_negative, positive, validate_table
from .erosion import ExchangeLaw

__all__ = ["CONFIG_KEYS", "Coupled1D", "Coupled2D", "exchange_law_from_config", "validate_erosion"]


def _angle(v):
    return None if 0.0 <= v < 90.0 else "must lie in [0, 90) degrees"


SOURCE = {
    "rate": Key(float, doc="pouring rate: volume per unit map area and time (m/s) inside the disc", check=positive),
    "x": Key(float, doc="centre x of the pouring disc (m)"),
    "y": Key(float, doc="centre y of the pouring disc (m)"),
    "radius": Key(float, doc="radius of the pouring disc (m)", check=positive),
    "t_end": Key(float, -1.0, "pouring stops at this time (s; negative: never)"),
}

EROSION = {
    "law": Key(str, doc="exchange law", choices=("bcre", "brdg")),
    "gamma": Key(float, 0.0, "bcre: rate gamma (1/s)", check=positive),
    "theta_r_deg": Key(float, 0.0, "bcre: angle of repose theta_r (degrees)", check=_angle),
    "v_up": Key(float, 0.0, "brdg: uphill speed v_up (m/s)", check=positive),
    "theta_n_deg": Key(float, 0.0, "brdg: neutral angle theta_n (degrees)", check=_angle),
    "theta_max_deg": Key(float, 90.0, "spontaneous avalanching above this static angle (degrees; 90 = off)",
                         check=lambda v: None if 0.0 <= v <= 90.0 else "must lie in [0, 90]"),
    "v_max": Key(float, 0.0, "spontaneous avalanching rate v_max (m/s)", check=non_negative),
    "r_min": Key(float, -1.0, "brdg: exchange only where the flow is thicker than this (m; default "
                 "numerics.dry_thickness)"),
    "erodible_thickness": Key((float, str), doc="erodible static layer on the bedrock: a number (m; 1D "
                              "normal to the chute, 2D vertical) or a file (1D: CSV x,thickness; 2D: .asc/.tif "
                              "raster on the DEM)"),
    "erodible_x": Key(list, [], "1D: [x_start, x_end] of the erodible reach (default the whole chute)"),
    "rebuild_every": Key(int, 10, "2D: rebuild the bed geometry from the eroded bed every this many steps",
                         check=positive),
    "source": Key(dict, {}, "2D: pouring at rest {rate, x, y, radius, t_end}"),
}

# the [erosion] section of a Saint-Venant scene (mode 2)
CONFIG_KEYS = {"erosion": EROSION}

LAW_KEYS = {"bcre": {"gamma", "theta_r_deg"}, "brdg": {"v_up", "theta_n_deg", "r_min"}}
COMMON_KEYS = {"law", "theta_max_deg", "v_max", "erodible_thickness", "erodible_x", "rebuild_every", "source"}


def validate_erosion(table: dict, path: str = "erosion", schema: dict | None = None) -> dict:
    """Validate an [erosion] table: the keys of its law only, the law's parameters present, the source table."""
    schema = EROSION if schema is None else schema
    if not isinstance(table, dict):
        raise ConfigError(path, "must be a table")
    law = table.get("law")
    if not isinstance(law, str) or law not in LAW_KEYS:
        raise ConfigError(f"{path}.law", f"got {law!r}; allowed: \"bcre\", \"brdg\"")
    used = (set(schema) - set().union(*LAW_KEYS.values())) | LAW_KEYS[law]
    # a table already filled with the defaults of every key (validate_table against CONFIG_KEYS) is accepted:
    # the other law's keys at their defaults count as absent
    table = {key: v for key, v in table.items()
             if key in used or key not in schema or not (type(v) is type(schema[key].default) and v == schema[key].default)}
    for key in table:
        if key in schema and key not in used:
            raise ConfigError(f"{path}.{key}", f"not used with law = \"{law}\"; keys used: " + ", ".join(sorted(used)))
    out = validate_table(path, table, {kk: v for kk, v in schema.items() if kk in used})
    for key in ("gamma", "theta_r_deg") if law == "bcre" else ("v_up", "theta_n_deg"):
        if key not in table:
            raise ConfigError(f"{path}.{key}", f"missing; law = \"{law}\" needs it")
    if out.get("theta_max_deg", 90.0) < 90.0 and not out.get("v_max", 0.0) > 0:
        raise ConfigError(f"{path}.v_max", "theta_max_deg < 90 needs v_max > 0")
    if "erodible_x" in out and out["erodible_x"]:
        ex = out["erodible_x"]
        if len(ex) != 2 or not all(isinstance(v, (int, float)) for v in ex) or not ex[1] > ex[0]:
            raise ConfigError(f"{path}.erodible_x", f"got {ex!r}; must be [x_start, x_end] with x_end > x_start")
    if "source" in out and out["source"]:
        out["source"] = validate_table(f"{path}.source", out["source"], SOURCE)
    if isinstance(out.get("erodible_thickness"), float) and out["erodible_thickness"] < 0:
        raise ConfigError(f"{path}.erodible_thickness", "must be >= 0")
    return out


def exchange_law_from_config(ero: dict, r_min_default: float = 0.0) -> ExchangeLaw:
    """ExchangeLaw of a validated [erosion] table."""
    spont = {}
    if ero.get("theta_max_deg", 90.0) < 90.0:
        spont = {"theta_max_deg": ero["theta_max_deg"], "v_max": ero["v_max"]}
    if ero["law"] == "bcre":
        return ExchangeLaw.bcre(ero["gamma"], ero["theta_r_deg"], **spont)
    r_min = ero.get("r_min", -1.0)
    return ExchangeLaw.brdg(ero["v_up"], ero["theta_n_deg"], r_min=r_min if r_min >= 0 else r_min_default, **spont)


def _status_ok(code):
    return code in (kernels.STATUS_OK, kernels.STATUS_STEP_LIMIT)


# ---------------------------------------------------------------------------------------------------- 1D


class Coupled1D:
    """A 1D chute (`grids.chute1d.Chute`) whose bed offset b = b_rock + S erodes and grows.

    chute: a built Chute (its bed offset is the bedrock b_rock); law: ExchangeLaw; erodible_thickness: S at
    t = 0 on the cell centres (number or array, normal to the chute), added on top of the bedrock.
    Every Saint-Venant step is followed by the exchange over the same dt (module docstring).
    """

    def __init__(self, chute, law: ExchangeLaw, erodible_thickness):
        self.chute = chute
        self.law = law
        self.par = law.params()
        ng = bc.NG
        self._ng = ng
        s0 = np.broadcast_to(np.asarray(erodible_thickness, float), chute.x.shape).astype(float)
        if np.any(s0 < 0) or not np.all(np.isfinite(s0)):
            raise ValueError("erodible_thickness must be finite and >= 0")
        self.bedrock = chute.bed.copy()
        chute.bed[ng:-ng] += s0
        bc.fill_static_ghosts(chute.bed, chute.bc_left, chute.bc_right)
        self.b0 = chute.bed[ng:-ng].copy()
        self.tan_chute = np.tan(chute.theta)
        self.exchanged = np.zeros(chute.h.size)
        self._slope = np.zeros(chute.h.size)
        self.right_wall = chute.bc_right == bc.BC_WALL
        self.bc_right = int(chute.bc_right)
        self.substeps = 0
        self.mass0 = self.total_mass()

    @classmethod
    def from_config(cls, cfg) -> "Coupled1D":
        """From validated sections: the Saint-Venant scene (Chute.from_config) and cfg["erosion"]."""
        from ..grids.chute1d import Chute

        ero = validate_erosion(cfg["erosion"])
        if ero["source"]:
            raise ConfigError("erosion.source", "only used in 2D (1D pours through an inflow boundary)")
        if ero["rebuild_every"] != EROSION["rebuild_every"].default:
            raise ConfigError("erosion.rebuild_every", "only used in 2D")
        chute = Chute.from_config(cfg)
        x = chute.x
        thick = ero["erodible_thickness"]
        if isinstance(thick, str):
            from topography.chute import read_columns

            base = getattr(cfg, "base_dir", None)
            path = thick if base is None else cfg.path(thick)
            xs, ts = read_columns(path, ("x", "thickness"), "erosion.erodible_thickness")
            if np.any(ts < 0):
                raise ConfigError("erosion.erodible_thickness", f"{path}: thickness must be >= 0")
            s0 = np.interp(x, xs, ts)
        else:
            s0 = np.full(x.shape, float(thick))
        if ero.get("erodible_x"):
            x0, x1 = ero["erodible_x"]
            s0 = np.where((x >= x0) & (x <= x1), s0, 0.0)
        law = exchange_law_from_config(ero, r_min_default=chute.dry)
        return cls(chute, law, s0)

    # -- the runner's interface
    @property
    def time(self) -> float:
        return self.chute.time

    @property
    def steps(self) -> int:
        return self.chute.steps

    @property
    def x(self) -> np.ndarray:
        return self.chute.x

    @property
    def dx(self) -> float:
        return self.chute.dx

    @property
    def bed(self) -> np.ndarray:
        """b (bed offset normal to the chute, m): bedrock plus static layer."""
        return self.chute.bed[self._ng:-self._ng]

    @property
    def static_thickness(self) -> np.ndarray:
        ng = self._ng
        return self.chute.bed[ng:-ng] - self.bedrock[ng:-ng]

    def slope(self) -> np.ndarray:
        """tan(alpha) of the static surface per cell, as the exchange uses it."""
        ng = self._ng
        b = self.chute.bed
        bx = (b[ng + 1:b.size - ng + 1] - b[ng:-ng]) / self.dx
        ta = self.tan_chute[ng:-ng]
        s = (ta - bx) / (1 + ta * bx)
        if self.right_wall:
            s[-1] = 0.0
        return s

    def volume(self) -> float:
        """Flowing volume per unit width, sum of h dx (m^2)."""
        return self.chute.volume()

    def total_mass(self) -> float:
        """Flowing plus static volume per unit width, sum of (h + S) dx (m^2)."""
        return float(np.sum(self.chute.thickness + self.static_thickness) * self.dx)

    def mass_error(self) -> float:
        """(total now - (total at t = 0 + inflow - outflow)) / total now."""
        expect = self.mass0 + self.chute.budget[0] - self.chute.budget[1]
        return (self.total_mass() - expect) / max(abs(self.total_mass()), 1e-300)

    def peaks(self) -> dict:
        c = self.chute
        return {"h_max": c.h_max[self._ng:-self._ng].copy(), "speed_max": c.speed_max[self._ng:-self._ng].copy()}

    def frame(self) -> dict:
        b = self.bed.copy()
        return {"h": self.chute.thickness.copy(), "u": self.chute.velocity.copy(),
                "static_thickness": self.static_thickness.copy(), "b": b, "bed_change": b - self.b0}

    def advance(self, t_stop: float, max_steps: int) -> int:
        """Advance towards t_stop by at most max_steps Saint-Venant steps, each followed by the exchange;
        returns the status code of core.chute1d."""
        c = self.chute
        ng = self._ng
        taken = 0
        while c.time < t_stop:
            if taken >= max_steps:
                return kernels.STATUS_STEP_LIMIT
            t0 = c.time
            code = c.advance(t_stop, 1)
            if not _status_ok(code):
                return code
            dt = c.time - t0
            taken += 1
            if dt > 0.0:
                self.substeps += k.coupled_exchange_1d(c.h, c.q, c.bed, self.bedrock, self.tan_chute, c.dx, dt,
                                                      self.law.law_id, self.par, ng, self.bc_right,
                                                      self._slope, self.exchanged)
                bc.fill_static_ghosts(c.bed, c.bc_left, c.bc_right)
                np.maximum(c.h_max, c.h, out=c.h_max)
        return kernels.STATUS_OK


# ---------------------------------------------------------------------------------------------------- 2D


class Coupled2D:
    """A 2D raster run (`grids.raster2d.Raster2D`) over an erodible bed z = z_rock + S.

    z_rock: bedrock elevation (ny, nx); erodible_thickness: S (vertical, m; number or array); raster_kwargs:
    the keyword arguments of Raster2D.from_arrays (dx, dy, friction_law, boundary, order, ...; rest_fraction
    is forced to -1, a run over an erodible bed does not stop on its kinetic energy); thickness: the initial
    bed-normal flow thickness. source: optional pouring {rate (m/s), x, y, radius, t_end}: grains are added
    at rest to the flowing layer inside the disc (on cell centres x0 + i dx, y0 + j dy).
    The exchange follows every step; the geometry is rebuilt from the eroded bed every `rebuild_every`
    steps (and at the end of every advance call).
    """

    def __init__(self, z_rock, erodible_thickness, law: ExchangeLaw, thickness=None, source=None,
                 rebuild_every=10, **raster_kwargs):
        from ..grids.raster2d import Raster2D

        self._Raster2D = Raster2D
        self.z_rock = np.asarray(z_rock, float).copy()
        s0 = np.broadcast_to(np.asarray(erodible_thickness, float), self.z_rock.shape).astype(float)
        if np.any(s0 < 0) or not np.all(np.isfinite(s0)):
            raise ValueError("erodible_thickness must be finite and >= 0")
        self.z = self.z_rock + s0
        self.z0 = self.z.copy()
        raster_kwargs = dict(raster_kwargs)
        raster_kwargs["rest_fraction"] = -1.0
        self.kw = raster_kwargs
        self.run = Raster2D.from_arrays(self.z, thickness=thickness, **raster_kwargs)
        self.law = law
        self.par = law.params()
        self.rebuild_every = int(rebuild_every)
        self.open_cells = self.run.open_cells.copy()
        from ..grids.raster2d import boundary_codes

        codes = boundary_codes(raster_kwargs.get("boundary"))[0]
        self.extrapolate = np.array([0 if c == bc.BC_WALL else 1 for c in codes], dtype=np.int64)
        self.exchanged = np.zeros(self.z.shape)
        self._slope = np.zeros(self.z.shape)
        self.poured = 0.0
        self.substeps = 0
        self.rebuilds = 0
        self.rebuild_time = 0.0
        self._since = 0
        self.source_rate = np.zeros(self.z.shape)
        self.source_t_end = math.inf
        if source:
            X, Y = np.meshgrid(self.run.x, self.run.y)
            disc = (X - source["x"]) ** 2 + (Y - source["y"]) ** 2 <= source["radius"] ** 2
            if not np.any(disc & self.open_cells):
                raise ValueError("the pouring disc covers no open cell")
            self.source_rate = np.where(disc & self.open_cells, float(source["rate"]), 0.0)
            t_end = float(source.get("t_end", -1.0))
            self.source_t_end = math.inf if t_end < 0 else t_end
        c = float(k.static_wave_speed(law.law_id, self.par, 0.0))
        self._pour_dt = 0.5 * min(self.run.dx, self.run.dy) / c if c > 0 else math.inf
        self.mass0 = self.total_mass()

    @classmethod
    def from_config(cls, cfg) -> "Coupled2D":
        """From a validated dimension = 2 Saint-Venant config plus cfg["erosion"]: the DEM of [topography] is
        the bedrock, the erodible layer lies on top; [release] is the initial flow (bed-normal)."""
        import topography
        from landlab import NodeStatus

        from ..grids.raster2d import raster_options

        ero = validate_erosion(cfg["erosion"])
        if ero.get("erodible_x"):
            raise ConfigError("erosion.erodible_x", "only used in 1D (use a raster in 2D)")
        terrain = topography.terrain_from_table(cfg["topography"], cfg.base_dir)
        thickness = topography.release_from_table(cfg["release"], terrain, cfg.base_dir)
        grid = terrain.grid
        shape = grid.shape
        z = np.asarray(grid.at_node["topographic__elevation"], float).reshape(shape)
        closed = (grid.status_at_node == NodeStatus.CLOSED).reshape(shape)
        thick = ero["erodible_thickness"]
        if isinstance(thick, str):
            from topography.release import release_from_raster

            s0 = np.asarray(release_from_raster(cfg.path(thick), terrain, key="erosion.erodible_thickness"),
                            float).reshape(shape)
        else:
            s0 = float(thick)
        law = exchange_law_from_config(ero, r_min_default=cfg["numerics"]["dry_thickness"])
        scene = cls(z, s0, law, thickness=np.asarray(thickness, float).reshape(shape), source=ero.get("source") or None,
                   rebuild_every=ero.get("rebuild_every", 10),
                   dx=float(grid.dx), dy=float(grid.dy), closed=closed, x0=float(grid.x_of_node[0]),
                   y0=float(grid.y_of_node[0]), **raster_options(cfg))
        scene.terrain = terrain  # the DEM's CRS, for the output's grid_mapping
        return scene

    # -- the runner's interface
    @property
    def time(self) -> float:
        return self.run.time

    @property
    def steps(self) -> int:
        return self.run.steps

    @property
    def x(self) -> np.ndarray:
        return self.run.x

    @property
    def y(self) -> np.ndarray:
        return self.run.y

    @property
    def static_thickness(self) -> np.ndarray:
        return self.z - self.z_rock

    def volume(self) -> float:
        """Flowing volume, sum of h dx dy / cos (m^3)."""
        return self.run.volume()

    def total_mass(self) -> float:
        """Flowing plus static volume (m^3)."""
        return self.run.volume() + float(np.sum(self.static_thickness[self.open_cells])) * self.run.dx * self.run.dy

    def mass_error(self) -> float:
        """(total now - (total at t = 0 + poured - net outflow through the edges)) / total now."""
        expect = self.mass0 + self.poured - float(np.sum(self.run.budget))
        return (self.total_mass() - expect) / max(abs(self.total_mass()), 1e-300)

    def peaks(self) -> dict:
        """The 2D solver's peak fields (h_max, speed_max, pressure_max, arrival_time) and the deposit."""
        r = self.run
        return {"h_max": r.h_max.copy(), "speed_max": r.speed_max.copy(), "pressure_max": r.pressure_max.copy(),
                "arrival_time": r.arrival_time.copy(), "deposit": r.thickness.copy()}

    def frame(self) -> dict:
        return {"h": self.run.thickness.copy(), "u": self.run.velocity_x.copy(), "v": self.run.velocity_y.copy(),
                "static_thickness": self.static_thickness.copy(), "b": self.z.copy(), "bed_change": self.z - self.z0}

    def _state(self):
        r = self.run
        inner = r.interior
        return r.m[inner].copy(), r.px[inner].copy(), r.py[inner].copy()

    def _set(self, run, m, px, py):
        """Put (m, px, py) into run through its public set_state (thickness h = m cos, velocity p/m)."""
        with np.errstate(divide="ignore", invalid="ignore"):
            u = np.where(m > 0, px / np.where(m > 0, m, 1.0), 0.0)
            v = np.where(m > 0, py / np.where(m > 0, m, 1.0), 0.0)
        run.set_state(m * run.cos_theta, u, v)

    def rebuild(self) -> None:
        """Rebuild the Raster2D geometry from the current bed z, carrying over the state, time, steps, peaks,
        budgets and energy."""
        import time as _time

        t0 = _time.perf_counter()
        old = self.run
        m, px, py = self._state()
        new = self._Raster2D.from_arrays(self.z, thickness=None, **self.kw)
        self._set(new, m, px, py)
        new.time, new.steps = old.time, old.steps
        new.peaks[...] = old.peaks
        new.budget[...] = old.budget
        new.energy[...] = old.energy
        self.run = new
        self.rebuilds += 1
        self._since = 0
        self.rebuild_time += _time.perf_counter() - t0

    def advance(self, t_stop: float, max_steps: int) -> int:
        """Advance towards t_stop by at most max_steps Saint-Venant steps, each followed by the pouring and the
        exchange; returns the status code of core.chute1d / core.raster2d."""
        taken = 0
        status = kernels.STATUS_OK
        while self.run.time < t_stop:
            if taken >= max_steps:
                status = kernels.STATUS_STEP_LIMIT
                break
            t0 = self.run.time
            target = t_stop
            if self.run.time < self.source_t_end and np.any(self.source_rate):
                # Raster2D jumps straight to t_stop while nothing is wet: pour in steps that the exchange
                # resolves (the poured grains deposit while they arrive)
                target = min(t_stop, t0 + self._pour_dt)
            code = self.run.advance(target, 1)
            if not _status_ok(code):
                return code
            dt = self.run.time - t0
            taken += 1
            if dt <= 0.0:
                continue
            m, px, py = self._state()
            t_src = max(0.0, min(self.run.time, self.source_t_end) - t0)
            if t_src > 0.0 and np.any(self.source_rate):
                add = self.source_rate * t_src
                m += add  # poured grains arrive at rest: the momentum is unchanged
                self.poured += float(np.sum(add)) * self.run.dx * self.run.dy
            self.substeps += k.coupled_exchange_2d(m, px, py, self.z, self.z_rock, self.open_cells, self.run.dx,
                                                   self.run.dy, dt, self.law.law_id, self.par, self.extrapolate, self._slope,
                                                   self.exchanged)
            self._since += 1
            if self._since >= self.rebuild_every:
                self._set_and_rebuild(m, px, py)
            else:
                self._set(self.run, m, px, py)
        if self._since:
            self.rebuild()
        return status

    def _set_and_rebuild(self, m, px, py):
        self._set(self.run, m, px, py)
        self.rebuild()
