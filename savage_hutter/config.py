"""Config files: TOML in, a validated `Config` out (CONTRACT.md, "Config").

`load_config(path_or_dict, overrides=())` reads a TOML file (or takes a dict of the same shape), applies
`--set SECTION.KEY=VALUE` overrides, checks every key against its schema and returns a `Config`: a dict
of sections with all defaults filled in. Unknown sections and keys are errors, and so are keys that the
chosen friction law, initial shape or chute profile does not use. Every error is a `ConfigError` that
names the key path. Relative file names are resolved against the config file's folder.
"""
from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Any, Iterable

from . import friction
from .schema import (ConfigError, Key, closed_interval, netcdf_path, non_negative, open_interval,
                     positive, read_toml, validate_table)

SCENE = {
    "name": Key(str, "savage_hutter run", "free text, goes into the output's title"),
    "dimension": Key(int, 1, "1 = slope-aligned chute, 2 = raster DEM", check=lambda v: None if v in (1, 2) else
                     "must be 1 (slope-aligned chute) or 2 (raster DEM)"),
    "equations": Key(str, "saint_venant", "equations solved",
                     choices=("saint_venant", "order_parameter", "two_layer_kinematic")),
    "release_time": Key(str, "", "ISO date-time of the release, used as the CF time origin"),
}

PROFILES = ("constant", "slope_to_flat", "file")
DOMAIN = {
    "x_min": Key(float, doc="upstream end of the chute (m)"),
    "x_max": Key(float, doc="downstream end of the chute (m)"),
    "cells": Key(int, doc="number of cells", check=positive),
    "slope_deg": Key(float, 0.0, "chute inclination theta in degrees, downslope positive",
                     check=open_interval(-90.0, 90.0)),
    "profile": Key(str, "constant", "inclination profile", choices=PROFILES),
    "transition_start": Key(float, 0.0, "slope_to_flat: x where the circular arc begins (m)"),
    "radius": Key(float, 10.0, "slope_to_flat: radius of the arc (m)", check=positive),
    "final_slope_deg": Key(float, 0.0, "slope_to_flat: inclination after the arc (degrees)",
                           check=open_interval(-90.0, 90.0)),
    "profile_file": Key(str, "", "file: CSV with columns x (m) and theta_deg"),
    "bed_offset": Key(dict, {}, "bed offset b(x) normal to the chute: {file = CSV x,b} or a bump"),
}
# which optional domain keys each profile uses
PROFILE_KEYS = {
    "constant": {"slope_deg"},
    "slope_to_flat": {"slope_deg", "transition_start", "radius", "final_slope_deg"},
    "file": {"profile_file"},
}
DOMAIN_BASE = {"x_min", "x_max", "cells", "profile", "bed_offset"}

BED_OFFSET = {
    "shape": Key(str, "bump", "bed offset shape", choices=("bump", "step", "file")),
    "center": Key(float, 0.0, "bump/step: centre (m)"),
    "width": Key(float, 1.0, "bump: half-width of the cosine bump (m)", check=positive),
    "amplitude": Key(float, 0.0, "bump/step: height (m)"),
    "file": Key(str, "", "file: CSV with columns x (m) and b (m)"),
}
BED_OFFSET_KEYS = {"bump": {"center", "width", "amplitude"}, "step": {"center", "amplitude"}, "file": {"file"}}

PERTURBATION = {
    "amplitude": Key(float, doc="relative amplitude of the cosine perturbation"),
    "wavelength": Key(float, doc="wavelength (m)", check=positive),
    "field": Key(str, "h", "perturbed field", choices=("h", "u")),
    "phase_deg": Key(float, 0.0, "phase of the cosine in degrees"),
}

SHAPES = {
    "box": {
        "x_start": Key(float, doc="upstream edge of the box (m)"),
        "x_end": Key(float, doc="downstream edge of the box (m)"),
        "thickness": Key(float, doc="bed-normal thickness (m)", check=positive),
        "velocity": Key(float, 0.0, "initial velocity (m/s)"),
    },
    "parabolic_cap": {
        "center": Key(float, doc="centre x_c0 (m)"),
        "half_length": Key(float, doc="half-length G0 (m)", check=positive),
        "height": Key(float, doc="centre thickness H0 (m)", check=positive),
        "velocity": Key(float, 0.0, "initial velocity (m/s)"),
    },
    "uniform": {
        "thickness": Key(float, doc="bed-normal thickness (m)", check=non_negative),
        "velocity": Key(float, 0.0, "initial velocity (m/s)"),
        "perturbation": Key(dict, {}, "optional {amplitude, wavelength, field, phase_deg}"),
        "noise_amplitude": Key(float, 0.0, "relative amplitude of uniform random noise on h", check=non_negative),
        "noise_seed": Key(int, 0, "seed of the noise generator"),
    },
    "heap": {
        "center": Key(float, doc="summit position (m)"),
        "height": Key(float, doc="summit thickness (m)", check=positive),
        "flank_slope_deg": Key(float, doc="angle of both flanks relative to the bed (degrees)",
                               check=open_interval(0.0, 90.0)),
        "upslope_flank_deg": Key(float, -1.0, "angle of the upslope flank, if it differs (degrees)"),
    },
}

NUMERICS = {
    "order": Key(int, 2, "1 or 2", check=lambda v: None if v in (1, 2) else "must be 1 or 2"),
    "cfl": Key(float, 0.45, "Courant number", check=lambda v: None if 0 < v <= 0.5 else
               "must lie in (0, 0.5] (positivity needs CFL <= 1/2)"),
    "limiter": Key(str, "minmod", "MUSCL slope limiter at order 2", choices=("minmod", "van_leer", "mc")),
    "dry_thickness": Key(float, 1e-8, "thickness (m) below which the velocity is desingularised",
                         check=positive),
    "source_thickness": Key(str, "updated", "thickness gravity and friction act on in a stage: the updated one "
                            "(exact stopping and accurate wet/dry tips) or the stage start (consistent "
                            "second order in time for smooth flows)", choices=("updated", "stage_start")),
    "max_steps": Key(int, 100_000_000, "abort the run after this many time steps", check=positive),
}


def _threads(v):
    import numba

    top = numba.config.NUMBA_NUM_THREADS
    return None if 0 <= v <= top else f"must be 0 (numba's default) or a thread count from 1 to {top}"


NUMERICS_2D = NUMERICS | {
    "threads": Key(int, 0, "numba threads of the 2D kernels (rows in parallel; 0 = numba's default); results are "
                   "bit-for-bit the same for any count, and on a busy machine 1 can be faster", check=_threads),
}

MODEL = {
    "shape_factor": Key(float, 1.0, "momentum shape factor chi", check=closed_interval(1.0, 2.0)),
    "earth_pressure": Key((float, str), 1.0, 'K: a number or "savage_hutter" (active/passive)'),
    "internal_friction_deg": Key(float, 0.0, "internal friction angle phi (savage_hutter K)",
                                 check=closed_interval(0.0, 90.0)),
    "passive_fraction": Key(float, 0.05, "savage_hutter K: cells thinner than this fraction of the initial "
                            "peak thickness stay active", check=closed_interval(0.0, 1.0)),
    "curvature": Key(bool, True, "curvature term in the normal stress (curved chutes)"),
}

TIME = {"t_end": Key(float, doc="end time (s)", check=positive)}

OUTPUT = {
    "path": Key(str, "", "NetCDF file to write, .nc or .nc4 (relative to the working directory)",
                check=netcdf_path),
    "every": Key(float, 0.0, "seconds between frames", check=non_negative),
    "times": Key(list, [], "explicit frame times (s)"),
    "plots": Key(list, [], 'PNG plots: "profiles", "xt", "erosion" (with [erosion])'),
    "precision": Key(str, "double", "float precision of the fields", choices=("double", "single")),
}
PLOTS = ("profiles", "xt", "erosion")

INFLOW = {
    "thickness": Key(float, -1.0, "imposed thickness (m)"),
    "velocity": Key(float, -1.0, "imposed speed into the domain (m/s)"),
    "flux": Key(float, -1.0, "imposed flux into the domain per unit width (m^2/s)"),
    "file": Key(str, "", "CSV time series with columns t,h,u or t,q"),
}
BOUNDARY_NAMES = ("wall", "outflow", "periodic")

SECTIONS = ("scene", "domain", "initial", "friction", "model", "numerics", "boundary", "time", "output",
            "topography", "release", "material", "order_parameter", "erosion")

# ---- 2D (dimension = 2) ----------------------------------------------------------------------
EDGES_2D = ("west", "east", "south", "north")
MATERIAL = {"density": Key(float, 1600.0, "bulk density rho (kg/m^3) for pressure_max = rho |V|^2", check=positive)}
TIME_2D = TIME | {
    "rest_fraction": Key(float, 0.01, "stop once the kinetic energy has fallen to this fraction of its peak "
                         "(0: only at exact rest; a negative value never stops early)", check=lambda v: None if v < 1 else
                         "must be < 1"),
}
OUTPUT_2D = {k: v for k, v in OUTPUT.items() if k != "plots"} | {
    "plots": Key(list, [], 'PNG plots: "maps" (peak thickness, deposit and peak speed over a hillshade), '
                 '"erosion" (with [erosion])'),
    "arrival_threshold": Key(float, 0.01, "thickness (m) whose first crossing gives arrival_time", check=positive),
}
PLOTS_2D = ("maps", "erosion")
ONLY_1D = ("domain", "initial")
ONLY_2D = ("topography", "release", "material")


class Config(dict):
    """A validated config: a dict of sections. `base_dir` resolves relative file names."""

    base_dir: Path = Path(".")

    def path(self, name: str) -> Path:
        p = Path(name)
        return p if p.is_absolute() else self.base_dir / p

    def to_toml(self) -> str:
        return dumps_toml({k: v for k, v in self.items()})


# ---------------------------------------------------------------------------------------------
def load_config(source: str | Path | dict, overrides: Iterable[str] = (), base_dir: str | Path | None = None) -> Config:
    """Read and validate a config (CONTRACT.md); raises ConfigError naming the key path.

    Relative file names resolve against the config file's folder, or `base_dir` (default: the working
    directory) for a dict.
    """
    if isinstance(source, dict):
        raw = _deep_copy(source)
        base = Path(base_dir) if base_dir is not None else Path.cwd()
    else:
        path = Path(source)
        raw = read_toml(path)
        base = path.resolve().parent
    for item in overrides:
        _apply_override(raw, item)
    cfg = validate(raw)
    cfg.base_dir = base
    _check_files(cfg)
    return cfg


def _deep_copy(value):
    if isinstance(value, dict):
        return {k: _deep_copy(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_deep_copy(v) for v in value]
    return value


def _apply_override(raw: dict, item: str) -> None:
    if "=" not in item:
        raise ConfigError(item, "an override must read SECTION.KEY=VALUE")
    key, text = item.split("=", 1)
    key = key.strip()
    parts = key.split(".")
    if len(parts) < 2 or not all(parts):
        raise ConfigError(key, "an override must read SECTION.KEY=VALUE")
    try:
        value = tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        value = text.strip()
    node = raw
    for part in parts[:-1]:
        node = node.setdefault(part, {})
        if not isinstance(node, dict):
            raise ConfigError(key, f"{part} is not a table")
    node[parts[-1]] = value


def validate(raw: dict) -> Config:
    if not isinstance(raw, dict):
        raise ConfigError("config", "must be a table")
    for section in raw:
        if section not in SECTIONS:
            raise ConfigError(section, "unknown section; allowed: " + ", ".join(SECTIONS))
    cfg = Config()
    cfg["scene"] = validate_table("scene", raw.get("scene", {}), SCENE)
    if cfg["scene"]["equations"] != "saint_venant":
        return _validate_reduced_model(raw, cfg)
    if "order_parameter" in raw:
        raise ConfigError("order_parameter", 'only used with scene.equations = "order_parameter"')
    if cfg["scene"]["dimension"] == 2:
        cfg = _validate_2d(raw, cfg)
    else:
        cfg = _validate_1d(raw, cfg)
    if "erosion" in raw:
        from .models.erosion_coupled import validate_erosion

        cfg["erosion"] = validate_erosion(raw["erosion"])
    elif "erosion" in cfg["output"]["plots"]:
        raise ConfigError(f"output.plots[{cfg['output']['plots'].index('erosion')}]",
                          '"erosion" maps the bed change of a scene with an [erosion] section')
    return cfg


def _validate_reduced_model(raw: dict, cfg: Config) -> Config:
    """A reduced-model scene ([scene] equations = "order_parameter" or "two_layer_kinematic"): the sections
    its model takes (`config_keys(dimension)` of models/order_parameter_scene.py or models/erosion_scene.py),
    plus [scene], [time] and [output]; the model's own from_config checks the cross-key rules."""
    equations, dimension = cfg["scene"]["equations"], cfg["scene"]["dimension"]
    if equations == "order_parameter":
        from .models import order_parameter_scene as scene_module
    else:
        from .models import erosion_scene as scene_module
    schemas = scene_module.config_keys(dimension)
    allowed = set(schemas) | {"scene", "time", "output"}
    for section in raw:
        if section not in allowed:
            raise ConfigError(section, f'not used with scene.equations = "{equations}"; sections used: '
                              + ", ".join(sorted(allowed)))
    # the model's own cross-key rules (e.g. keys of the other exchange law), so that `check` catches what
    # `run` would
    validate_section = getattr(scene_module, "validate_section", None)
    for name, schema in schemas.items():
        table = raw.get(name, {})
        if not isinstance(table, dict):
            raise ConfigError(name, "must be a table")
        cfg[name] = validate_section(raw, name, dimension) if validate_section else validate_table(name, table, schema)
    cfg["time"] = validate_table("time", raw.get("time", {}), TIME)
    plots = (("xt",) if dimension == 1 else ()) + (("erosion",) if equations == "two_layer_kinematic" else ())
    cfg["output"] = _validate_output(raw.get("output", {}), cfg["time"]["t_end"], OUTPUT, plots)
    return cfg


def _validate_1d(raw: dict, cfg: Config) -> Config:
    """A slope-aligned chute: [domain], [initial], [friction], [model], [numerics], [boundary], [time], [output]."""
    for section in ONLY_2D:
        if section in raw:
            raise ConfigError(section, "only used with scene.dimension = 2 (raster DEM)")
    cfg["domain"] = _validate_domain(raw.get("domain"))
    cfg["initial"] = _validate_initial(raw.get("initial"), cfg["domain"])
    if "friction" not in raw:
        raise ConfigError("friction", "missing section; give at least law = \"coulomb\" and its keys")
    cfg["friction"] = friction.build(raw["friction"]).table
    cfg["model"] = _validate_model(raw.get("model", {}))
    cfg["numerics"] = validate_table("numerics", raw.get("numerics", {}), NUMERICS)
    cfg["boundary"] = _validate_boundary(raw.get("boundary", {}))
    cfg["time"] = validate_table("time", raw.get("time", {}), TIME)
    cfg["output"] = _validate_output(raw.get("output", {}), cfg["time"]["t_end"])
    return cfg


def _validate_2d(raw: dict, cfg: Config) -> Config:
    """A raster scene: [topography] and [release] (checked by the topography package when the scene is
    built), [material], per-edge [boundary], and the shared friction, model, numerics, time and output."""
    for section in ONLY_1D:
        if section in raw:
            raise ConfigError(section, "not used with scene.dimension = 2; give [topography] and [release]")
    if cfg["scene"]["equations"] != "saint_venant":
        raise ConfigError("scene.equations", 'only "saint_venant" is available in 2D')
    for section in ("topography", "release"):
        if section not in raw:
            raise ConfigError(section, "missing section; dimension = 2 needs [topography] (dem or scene) and [release]")
        if not isinstance(raw[section], dict):
            raise ConfigError(section, "must be a table")
        cfg[section] = _deep_copy(raw[section])
    if "friction" not in raw:
        raise ConfigError("friction", "missing section; give at least law = \"coulomb\" and its keys")
    cfg["friction"] = friction.build(raw["friction"]).table
    if cfg["friction"]["law"] == "order_parameter":
        raise ConfigError("friction.law", '"order_parameter" is 1D only (the 2D Saint-Venant solver carries no A '
                          'field); allowed in 2D: coulomb, pouliquen, voellmy, mu_i')
    if cfg["friction"].get("viscosity", False) is not False:
        raise ConfigError("friction.viscosity", "not available in 2D (use false)")
    model = dict(raw.get("model", {})) if isinstance(raw.get("model", {}), dict) else raw.get("model")
    force = model.pop("curvature_force", False) if isinstance(model, dict) else False
    if not isinstance(force, bool):
        raise ConfigError("model.curvature_force", f"got {force!r}; must be true or false")
    from .core.raster2d import SLOPE_BREAKS

    slope_break = model.pop("slope_break", "keep_speed") if isinstance(model, dict) else "keep_speed"
    if slope_break not in SLOPE_BREAKS:
        raise ConfigError("model.slope_break", f"got {slope_break!r}; allowed: " + ", ".join(map(repr, SLOPE_BREAKS)))
    cfg["model"] = _validate_model(model)
    cfg["model"]["curvature_force"] = force
    cfg["model"]["slope_break"] = slope_break
    if cfg["model"]["earth_pressure"] == "savage_hutter":
        raise ConfigError("model.earth_pressure", "2D takes a number K; the active/passive switch is 1D only")
    cfg["numerics"] = validate_table("numerics", raw.get("numerics", {}), NUMERICS_2D)
    cfg["material"] = validate_table("material", raw.get("material", {}), MATERIAL)
    cfg["boundary"] = _validate_boundary(raw.get("boundary", {}), EDGES_2D)
    cfg["time"] = validate_table("time", raw.get("time", {}), TIME_2D)
    cfg["output"] = _validate_output(raw.get("output", {}), cfg["time"]["t_end"], OUTPUT_2D, PLOTS_2D)
    return cfg


def _restricted(path: str, table: dict, schema: dict, used: set[str], context: str) -> dict:
    """Validate `table` and reject keys of `schema` that are not in `used`."""
    for key in table:
        if key in schema and key not in used:
            raise ConfigError(f"{path}.{key}", f"not used with {context}; keys used: " + ", ".join(sorted(used)))
    checked = validate_table(path, table, {k: v for k, v in schema.items() if k in used})
    return checked


def _validate_domain(table) -> dict:
    if table is None:
        raise ConfigError("domain", "missing section; needs x_min, x_max, cells and slope_deg")
    if not isinstance(table, dict):
        raise ConfigError("domain", "must be a table")
    profile = table.get("profile", "constant")
    if profile not in PROFILES:
        raise ConfigError("domain.profile", f"got {profile!r}; allowed: " + ", ".join(PROFILES))
    dom = _restricted("domain", table, DOMAIN, DOMAIN_BASE | PROFILE_KEYS[profile], f'profile = "{profile}"')
    if dom["x_max"] <= dom["x_min"]:
        raise ConfigError("domain.x_max", f"got {dom['x_max']!r}; must be greater than x_min = {dom['x_min']!r}")
    if profile == "file" and not dom["profile_file"]:
        raise ConfigError("domain.profile_file", 'missing; profile = "file" needs a CSV with columns x, theta_deg')
    if dom["bed_offset"]:
        bed = dom["bed_offset"]
        shape = bed.get("shape", "bump")
        if not isinstance(shape, str) or shape not in BED_OFFSET_KEYS:
            raise ConfigError("domain.bed_offset.shape", f"got {shape!r}; allowed: bump, step, file")
        dom["bed_offset"] = _restricted("domain.bed_offset", bed, BED_OFFSET, BED_OFFSET_KEYS[shape] | {"shape"},
                                        f'shape = "{shape}"')
    return dom


def _validate_initial(table, domain) -> dict:
    if table is None:
        raise ConfigError("initial", 'missing section; give shape = "box" | "parabolic_cap" | "uniform" | "heap", or file')
    if not isinstance(table, dict):
        raise ConfigError("initial", "must be a table")
    if "file" in table:
        if "shape" in table:
            raise ConfigError("initial.shape", "give either shape or file, not both")
        return validate_table("initial", table, {"file": Key(str, doc="NetCDF file with h [, u] on the cell centres")})
    shape = table.get("shape")
    if shape is None:
        raise ConfigError("initial.shape", "missing; allowed: " + ", ".join(f'"{s}"' for s in SHAPES) + ", or give file")
    if not isinstance(shape, str) or shape not in SHAPES:
        raise ConfigError("initial.shape", f"got {shape!r}; allowed: " + ", ".join(f'"{s}"' for s in SHAPES))
    schema = {"shape": Key(str, doc="initial shape")} | SHAPES[shape]
    out = validate_table("initial", table, schema)
    if shape == "box" and out["x_end"] <= out["x_start"]:
        raise ConfigError("initial.x_end", f"got {out['x_end']!r}; must be greater than x_start = {out['x_start']!r}")
    if shape == "uniform" and out["perturbation"]:
        out["perturbation"] = validate_table("initial.perturbation", out["perturbation"], PERTURBATION)
    return out


def _validate_model(table) -> dict:
    out = validate_table("model", table, MODEL)
    k = out["earth_pressure"]
    if isinstance(k, str):
        if k != "savage_hutter":
            raise ConfigError("model.earth_pressure", f'got {k!r}; allowed: a number > 0 or "savage_hutter"')
        if not (isinstance(table, dict) and "internal_friction_deg" in table):
            raise ConfigError("model.internal_friction_deg", 'missing; earth_pressure = "savage_hutter" needs it')
    elif k <= 0:
        raise ConfigError("model.earth_pressure", f"got {k!r}; must be > 0")
    elif isinstance(table, dict) and "internal_friction_deg" in table:
        raise ConfigError("model.internal_friction_deg", 'only used with earth_pressure = "savage_hutter"')
    else:
        del out["internal_friction_deg"]
    if k != "savage_hutter":
        if isinstance(table, dict) and "passive_fraction" in table:
            raise ConfigError("model.passive_fraction", 'only used with earth_pressure = "savage_hutter"')
        del out["passive_fraction"]
    return out


def _validate_boundary(table, sides=("left", "right")) -> dict:
    if not isinstance(table, dict):
        raise ConfigError("boundary", "must be a table")
    out = {}
    for side in table:
        if side not in sides:
            raise ConfigError(f"boundary.{side}", "unknown key; allowed here: " + ", ".join(sides))
    for side in sides:
        value = table.get(side, "outflow")
        path = f"boundary.{side}"
        if isinstance(value, str):
            if value not in BOUNDARY_NAMES:
                raise ConfigError(path, f"got {value!r}; allowed: " + ", ".join(f'"{b}"' for b in BOUNDARY_NAMES)
                                  + ", or { inflow = {...} }")
            out[side] = value
            continue
        if not isinstance(value, dict) or set(value) != {"inflow"} or not isinstance(value["inflow"], dict):
            raise ConfigError(path, 'must be "wall", "outflow", "periodic" or { inflow = { ... } }')
        inflow = validate_table(f"{path}.inflow", value["inflow"], INFLOW)
        # (a list: the keys of a set come out in an order that differs between processes, and the config echoed
        # into the NetCDF file with them)
        given = [k for k in ("thickness", "velocity", "flux", "file") if k in value["inflow"]]
        if set(given) not in ({"thickness", "velocity"}, {"flux"}, {"file"}):
            raise ConfigError(f"{path}.inflow", "give thickness and velocity, or flux, or file")
        for key in ("thickness", "velocity", "flux"):
            if key in given and inflow[key] < 0:
                raise ConfigError(f"{path}.inflow.{key}", f"got {inflow[key]!r}; must be >= 0 (counted into the domain)")
        out[side] = {"inflow": {k: inflow[k] for k in given}}
    for pair in zip(sides[0::2], sides[1::2]):
        periodic = [out[s] == "periodic" for s in pair]
        if any(periodic) and not all(periodic):
            raise ConfigError(f"boundary.{pair[1] if periodic[0] else pair[0]}", 'periodic must be set on both sides')
        for s in pair:
            if len(sides) == 4 and isinstance(out[s], dict) and "file" in out[s]["inflow"]:
                raise ConfigError(f"boundary.{s}.inflow.file", "2D inflows take thickness and velocity, or flux")
    return out


def _validate_output(table, t_end: float, schema=None, plots=None) -> dict:
    schema = OUTPUT if schema is None else schema
    plots = PLOTS if plots is None else plots
    out = validate_table("output", table, schema)
    for i, t in enumerate(out["times"]):
        if isinstance(t, bool) or not isinstance(t, (int, float)) or not (0 <= t <= t_end):
            raise ConfigError(f"output.times[{i}]", f"got {t!r}; must be a number in [0, t_end = {t_end:g}]")
    if out["times"] and isinstance(table, dict) and "every" in table:
        raise ConfigError("output.every", "give every or times, not both")
    out["times"] = sorted(float(t) for t in out["times"])
    for i, name in enumerate(out["plots"]):
        if name not in plots:
            raise ConfigError(f"output.plots[{i}]", f"got {name!r}; allowed: "
                              + (", ".join(f'"{p}"' for p in plots) or "none (this scene type has no plots)"))
    return out


def _check_files(cfg: Config) -> None:
    files = []
    if cfg["scene"]["dimension"] == 2 or cfg["scene"]["equations"] != "saint_venant":
        return  # the topography package (2D) or the model's from_config (reduced models) checks their files
    if "file" in cfg["initial"]:
        files.append(("initial.file", cfg["initial"]["file"]))
    if cfg["domain"]["profile"] == "file":
        files.append(("domain.profile_file", cfg["domain"]["profile_file"]))
    if cfg["domain"]["bed_offset"].get("shape") == "file":
        files.append(("domain.bed_offset.file", cfg["domain"]["bed_offset"]["file"]))
    for side in ("left", "right"):
        value = cfg["boundary"][side]
        if isinstance(value, dict) and "file" in value["inflow"]:
            files.append((f"boundary.{side}.inflow.file", value["inflow"]["file"]))
    for key, name in files:
        if not name:
            raise ConfigError(key, "missing file name")
        if not cfg.path(name).is_file():
            raise ConfigError(key, f"file not found: {cfg.path(name)}")


# ---------------------------------------------------------------------------------------------
def dumps_toml(data: dict) -> str:
    """A small TOML writer for the config tables (strings, numbers, booleans, arrays, tables)."""
    lines: list[str] = []
    for section, table in data.items():
        lines.append(f"[{section}]")
        for key, value in table.items():
            lines.append(f"{key} = {_toml_value(value)}")
        lines.append("")
    return "\n".join(lines)


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{k} = {_toml_value(v)}" for k, v in value.items()) + " }"
    raise TypeError(f"cannot write {value!r} as TOML")
