"""CF-1.10 NetCDF output, streamed frame by frame and renamed into place (CONTRACT.md, "Output").

`FieldWriter` writes to a temporary file beside the target, appends one frame per call along the
unlimited `time` dimension (flushed to disk each time), and on `close(status)` writes the peak fields and
the global attributes, then renames the file into place. `chute_writer`, `raster_writer` and `model_writer`
lay out the variables of a 1D chute, a 2D raster and an optional-physics scene (order parameter, erosion). A target path therefore never holds a
half-written file: a run that fails or is interrupted still closes the writer, with
`status = "failed: ..."`, and keeps every frame written so far.
"""
from __future__ import annotations

import datetime as _dt
import os
import tempfile
from pathlib import Path

import numpy as np

from . import __version__

# name -> (long_name, units)
VARIABLES = {
    "h": ("flow thickness normal to the bed", "m"),
    "u": ("depth-averaged velocity along x (downslope)", "m s-1"),
    "b": ("bed offset normal to the chute", "m"),
    "h_max": ("maximum flow thickness over the run", "m"),
    "speed_max": ("maximum speed along the bed over the run", "m s-1"),
    "volume": ("flowing volume per unit width", "m2"),
    "A": ("order parameter (0 solid, 1 fully fluidised)", "1"),
    "static_thickness": ("thickness of the static erodible layer normal to the bed", "m"),
    "bed_change": ("change of the bed since the start, deposition positive (the erosion/deposition map)", "m"),
    "static_relief": ("static surface minus the initial plane of [initial]", "m"),
}



def _time_variable(nc, release_time: str) -> None:
    """The CF time coordinate: seconds since release_time, or since 1970-01-01 (CONTRACT.md)."""
    var = nc.createVariable("time", "f8", ("time",))
    origin = release_time.replace("T", " ") if release_time else "1970-01-01 00:00:00"
    var.units = f"seconds since {origin}"
    var.long_name = "time since release"
    var.standard_name = "time"
    var.calendar = "standard"
    var.axis = "T"


def _global_attributes(nc, attrs: dict) -> None:
    """The CF global attributes of a new file (status "running" until it is closed), then flush."""
    nc.Conventions = "CF-1.10"
    nc.source = f"savage_hutter {__version__}"
    now = _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
    nc.history = f"{now}: created by savage_hutter {__version__}"
    nc.status = "running"
    for key, value in attrs.items():
        setattr(nc, key, value)
    nc.sync()

# 2D (time, y, x): name -> (long_name, units)
VARIABLES_2D = {
    "h": ("flow thickness normal to the bed", "m"),
    "u": ("map-view x component of the bed-tangent depth-averaged velocity", "m s-1"),
    "v": ("map-view y component of the bed-tangent depth-averaged velocity", "m s-1"),
    "b": ("bed elevation", "m"),
    "h_max": ("maximum flow thickness over the run", "m"),
    "speed_max": ("maximum speed along the bed over the run", "m s-1"),
    "pressure_max": ("maximum dynamic pressure rho |V|^2 over the run", "Pa"),
    "arrival_time": ("time at which the thickness first exceeded the arrival threshold", "s"),
    "deposit": ("flow thickness normal to the bed at the end of the run", "m"),
    "volume": ("flowing volume, sum of h dx dy / cos(theta)", "m3"),
    "kinetic_energy": ("kinetic energy per unit density, sum of h |V|^2 / 2 dx dy / cos(theta)", "m5 s-2"),
}

# fields of optional-physics scenes, 1D and 2D
VARIABLES_EXTRA = {name: VARIABLES[name] for name in ("A", "static_thickness", "bed_change", "static_relief")}



# variables kept in float64 whatever the output precision
_DOUBLE = {"volume", "kinetic_energy", "b", "arrival_time"}


def temporary_beside(path: Path) -> Path:
    """An empty temporary file `.NAME.XXXX.part` in the directory of `path` (created if missing), for a write
    that is renamed into place when complete. An OSError names `path`, the file the user asked for, not the
    temporary one."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part", dir=path.parent)
    except OSError as exc:
        blocker = next((p for p in path.parents if p.exists()), None)
        reason = f"{blocker} is not a directory" if blocker is not None and not blocker.is_dir() else exc.strerror
        raise type(exc)(exc.errno, f"cannot write there ({reason})", str(path)) from None
    os.close(fd)
    return Path(tmp)


class FieldWriter:
    """Stream frames of any scene into a NetCDF4 file (see the module docstring).

    `coords` maps a dimension name ("x", "y") to (values, attributes); `frame_vars`, `fixed_vars` and
    `peak_vars` map a variable name to its dimensions: written every frame (with "time" first), once now
    (`fixed_values`), or once at `close`. `info` gives each variable's (long_name, units)."""

    def __init__(self, path, coords: dict, frame_vars: dict, fixed_vars: dict, peak_vars: dict, info: dict,
                 attrs: dict, precision: str = "double", release_time: str = "", grid_mapping: dict | None = None,
                 fixed_values: dict | None = None, compress: bool = False, fill_nan=("arrival_time",)):
        import netCDF4

        self.path = Path(path)
        self.tmp = temporary_beside(self.path)
        self.dtype = "f8" if precision == "double" else "f4"
        self.nc = nc = netCDF4.Dataset(self.tmp, "w", format="NETCDF4")
        nc.createDimension("time", None)
        for name, (values, _) in coords.items():
            nc.createDimension(name, len(values))
        _time_variable(nc, release_time)
        for name, (values, var_attrs) in coords.items():
            var = nc.createVariable(name, "f8", (name,))
            for key, value in var_attrs.items():
                setattr(var, key, value)
            var[:] = values
        mapping_name = None
        if grid_mapping:
            mapping_name = "crs"
            var = nc.createVariable("crs", "i4", ())
            for key, value in grid_mapping.items():
                if isinstance(value, (list, tuple)):
                    value = np.asarray(value)
                if isinstance(value, bool):
                    value = int(value)
                setattr(var, key, value)
        self.frame_vars = dict(frame_vars)
        for name, dims in {**frame_vars, **fixed_vars, **peak_vars}.items():
            kind = "f8" if name in _DOUBLE else self.dtype
            fill = np.nan if name in fill_nan else None
            extra = {"zlib": True, "complevel": 1} if compress and len(dims) >= 2 else {}
            var = nc.createVariable(name, kind, dims, fill_value=fill, **extra)
            var.long_name, var.units = info[name]
            if mapping_name and len([d for d in dims if d != "time"]) >= 2:
                var.grid_mapping = mapping_name
        for name, values in (fixed_values or {}).items():
            nc[name][:] = values
        _global_attributes(nc, attrs)
        self.frames = 0

    def write_frame(self, time: float, **fields) -> None:
        """Append one frame: every frame variable must be given."""
        k = self.frames
        self.nc["time"][k] = time
        for name in self.frame_vars:
            self.nc[name][k] = fields[name]
        self.frames += 1
        self.nc.sync()

    def close(self, status: str, peaks: dict, extra: dict) -> Path:
        """Write the peak fields, the status and the run attributes, then rename the file into place."""
        for name, values in peaks.items():
            self.nc[name][:] = values
        self.nc.status = status
        for key, value in extra.items():
            setattr(self.nc, key, value)
        self.nc.close()
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(self.tmp, 0o666 & ~umask)
        os.replace(self.tmp, self.path)
        return self.path

    def abandon(self) -> None:
        """Remove the temporary file (used only when the writer itself failed)."""
        try:
            self.nc.close()
        except Exception:  # noqa: BLE001 - already closed or broken; the file is removed either way
            pass
        self.tmp.unlink(missing_ok=True)


_X_1D = {"units": "m", "long_name": "distance along the chute, downslope positive (cell centres)", "axis": "X"}


def chute_writer(path, x, bed, attrs: dict, precision: str = "double", release_time: str = "",
                 extra_fields=()) -> FieldWriter:
    """The 1D chute layout: h, u (time, x), b (x), volume (time), h_max and speed_max (x), plus the frame
    fields `extra_fields` (e.g. "A" of the order-parameter friction law)."""
    frames = {"h": ("time", "x"), "u": ("time", "x"), **{name: ("time", "x") for name in extra_fields},
              "volume": ("time",)}
    return FieldWriter(path, {"x": (x, _X_1D)}, frames, {"b": ("x",)}, {"h_max": ("x",), "speed_max": ("x",)},
                       VARIABLES, attrs, precision, release_time, fixed_values={"b": bed})


def _map_coords(x, y, projected: bool) -> dict:
    coords = {}
    for name, values, axis in (("y", y, "Y"), ("x", x, "X")):
        var_attrs = {"units": "m", "axis": axis, "long_name": f"{name} of the cell centres (map view)"}
        if projected:
            var_attrs["standard_name"] = f"projection_{name}_coordinate"
        coords[name] = (values, var_attrs)
    return coords


def raster_writer(path, x, y, bed, attrs: dict, precision: str = "double", release_time: str = "",
                  grid_mapping: dict | None = None, arrival_threshold: float = 0.01) -> FieldWriter:
    """The 2D raster layout: h, u, v on (time, y, x), b (y, x), volume and kinetic energy (time), the peak fields
    h_max, speed_max, pressure_max, arrival_time and deposit (y, x), and the CF grid_mapping when the CRS is known."""
    field = ("time", "y", "x")
    peaks = {name: ("y", "x") for name in ("h_max", "speed_max", "pressure_max", "arrival_time", "deposit")}
    writer = FieldWriter(path, _map_coords(x, y, bool(grid_mapping)),
                         {"h": field, "u": field, "v": field, "volume": ("time",), "kinetic_energy": ("time",)},
                         {"b": ("y", "x")}, peaks, VARIABLES_2D, attrs, precision, release_time, grid_mapping,
                         fixed_values={"b": bed}, compress=True)
    writer.nc["arrival_time"].threshold_m = float(arrival_threshold)
    return writer


def model_writer(path, x, y, frame: dict, info: dict, attrs: dict, precision: str = "double",
                 release_time: str = "", peaks=("h_max", "speed_max"), grid_mapping: dict | None = None
                 ) -> FieldWriter:
    """An optional-physics scene (order parameter, erosion): every field of the scene's first `frame` on
    (time, [y,] x), volume (time) and the peak fields `peaks`; `info` overrides the (long_name, units) of a
    variable; `grid_mapping`: the CF CRS of a DEM (2D)."""
    spatial = ("x",) if y is None else ("y", "x")
    coords = {"x": (x, _X_1D)} if y is None else _map_coords(x, y, bool(grid_mapping))
    table = {**(VARIABLES if y is None else VARIABLES_2D), **VARIABLES_EXTRA, **info}
    frame_vars = {name: ("time",) + spatial for name in frame}
    frame_vars["volume"] = ("time",)
    return FieldWriter(path, coords, frame_vars, {}, {name: spatial for name in peaks}, table, attrs,
                       precision, release_time, grid_mapping, compress=y is not None)
