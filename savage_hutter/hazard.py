"""Hazard products of a run or an ensemble: runout along a path, the runout (alpha) angle, exceedance
probabilities, GeoTIFF export of peak fields and a PNG summary (docs/hazard.md).

Definitions (SI units; horizontal distances are map distances):

- affected cell: a cell whose peak thickness `h_max` exceeds the runout threshold (m, strictly greater);
- release top: the released cell (h > 0 in the first frame) with the highest bed elevation;
- path: a polyline in map coordinates (the run's CRS). Every cell is projected onto its nearest point
  of the path, which gives its chainage s (m from the first vertex, along the path). Cells beyond the
  ends project onto the end vertices, so the path should reach past the deposit;
- runout end: the affected cell with the largest chainage; the runout length is s_end - s_top, the
  horizontal distance along the path from the release top to the runout end;
- alpha angle: tan(alpha) = (z_top - z_end) / (s_end - s_top), with z the bed elevation of the two cells
  (the "energy line" or Fahrboeschung of avalanche practice);
- without a path (2D), the runout end is the affected cell farthest (map distance) from the release top
  and the horizontal distance is that straight-line distance;
- 1D runs (a chute along x, the arclength along the bed): the horizontal coordinate X and elevation Z of
  every cell follow from the chute's inclination profile theta(x) in the run's own config
  (dX = cos(theta) dx, dZ = -sin(theta) dx); the release top is the most upslope released cell and the
  runout end the most downslope affected cell;
- exceedance probability of a field f at threshold t: P = (number of members with f > t) / members.

GeoTIFFs are written north-up with the transform of the cell-centre coordinates (cell edges at
x - dx/2, y + dx/2) and the CRS of the NetCDF's grid mapping (`crs` variable: `crs_wkt`/`spatial_ref`,
else the global attribute `crs`). Non-finite values are written as the nodata value NaN.
"""
from __future__ import annotations

import json
import math
import tomllib
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from .schema import ConfigError

RUNOUT_THRESHOLD = 0.01  # m: default peak thickness that marks a cell as affected


# ---------------------------------------------------------------------------------------------- paths
def read_polyline(source, key: str = "path") -> np.ndarray:
    """Vertices (n, 2) of a polyline, in map coordinates (m).

    `source` is a sequence of [x, y] pairs, or a file: GeoJSON (.geojson/.json: a LineString, the first
    part of a MultiLineString, or the first such geometry of a Feature/FeatureCollection), a shapefile
    (.shp, polyline; its first shape and first part) or a CSV (.csv) with columns x and y. Raises
    ConfigError(key, ...) for a missing or unreadable file, fewer than two vertices, or repeated vertices.
    """
    if isinstance(source, (list, tuple, np.ndarray)):
        points = _as_points(source, key)
    else:
        path = Path(source)
        if not path.is_file():
            raise ConfigError(key, f"{path}: file not found (a .geojson, .shp or .csv polyline)")
        suffix = path.suffix.lower()
        if suffix in (".geojson", ".json"):
            points = _geojson_line(path, key)
        elif suffix == ".shp":
            points = _shapefile_line(path, key)
        elif suffix == ".csv":
            points = _csv_line(path, key)
        else:
            raise ConfigError(key, f"{path}: unknown format {suffix!r}; use .geojson, .shp or .csv (columns x, y)")
    if points.shape[0] < 2:
        raise ConfigError(key, f"a path needs at least two vertices, got {points.shape[0]}")
    if np.any(np.hypot(*np.diff(points, axis=0).T) == 0):
        raise ConfigError(key, "the path repeats a vertex (zero-length segment)")
    return points


def _as_points(values, key) -> np.ndarray:
    try:
        points = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(key, "must be a list of [x, y] pairs (m)") from None
    if points.ndim != 2 or points.shape[1] != 2 or not np.all(np.isfinite(points)):
        raise ConfigError(key, "must be a list of [x, y] pairs of finite numbers (m)")
    return points


def _geojson_line(path: Path, key) -> np.ndarray:
    try:
        data = json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ConfigError(key, f"{path}: not valid GeoJSON ({exc})") from None

    def geometries(obj):
        kind = obj.get("type") if isinstance(obj, dict) else None
        if kind == "FeatureCollection":
            for feature in obj.get("features", []):
                yield from geometries(feature)
        elif kind == "Feature":
            yield from geometries(obj.get("geometry") or {})
        elif kind in ("LineString", "MultiLineString"):
            yield obj

    for geom in geometries(data):
        coords = geom["coordinates"] if geom["type"] == "LineString" else geom["coordinates"][0]
        return _as_points([c[:2] for c in coords], key)
    raise ConfigError(key, f"{path}: no LineString or MultiLineString in the file")


def _shapefile_line(path: Path, key) -> np.ndarray:
    import shapefile  # pyshp

    try:
        reader = shapefile.Reader(str(path))
        shapes = reader.shapes()
    except Exception as exc:  # noqa: BLE001 - pyshp raises several kinds; report one line
        raise ConfigError(key, f"{path}: cannot read the shapefile ({exc})") from None
    for shp in shapes:
        if shp.points:
            end = shp.parts[1] if len(shp.parts) > 1 else len(shp.points)
            return _as_points([p[:2] for p in shp.points[:end]], key)
    raise ConfigError(key, f"{path}: the shapefile holds no polyline")


def _csv_line(path: Path, key) -> np.ndarray:
    import csv

    with path.open(newline="") as handle:
        rows = list(csv.DictReader(handle))
    if not rows or not {"x", "y"} <= set(rows[0]):
        raise ConfigError(key, f"{path}: needs a header with columns x and y")
    try:
        return _as_points([[float(r["x"]), float(r["y"])] for r in rows], key)
    except ValueError:
        raise ConfigError(key, f"{path}: non-numeric x or y value") from None


def chainage(points: np.ndarray, polyline: np.ndarray, chunk: int = 4096) -> tuple[np.ndarray, np.ndarray]:
    """(s, d) of each point (n, 2): s the chainage (m along the polyline from its first vertex) of the
    nearest point of the polyline, d the distance to it (m)."""
    points = np.atleast_2d(np.asarray(points, dtype=float))
    a = polyline[:-1]
    seg = polyline[1:] - a
    length2 = np.sum(seg ** 2, axis=1)
    start = np.concatenate(([0.0], np.cumsum(np.sqrt(length2))))[:-1]
    s = np.empty(points.shape[0])
    d = np.empty(points.shape[0])
    for k in range(0, points.shape[0], chunk):
        p = points[k:k + chunk, None, :]                      # (n, 1, 2)
        t = np.clip(np.sum((p - a) * seg, axis=2) / length2, 0.0, 1.0)  # (n, segments)
        near = a + t[..., None] * seg
        dist = np.hypot(*(p - near).transpose(2, 0, 1))
        best = np.argmin(dist, axis=1)
        rows = np.arange(best.size)
        s[k:k + chunk] = start[best] + t[rows, best] * np.sqrt(length2[best])
        d[k:k + chunk] = dist[rows, best]
    return s, d


def path_length(polyline: np.ndarray) -> float:
    """Total map length of the polyline (m)."""
    return float(np.sum(np.hypot(*np.diff(polyline, axis=0).T)))


# --------------------------------------------------------------------------------------------- runout
@dataclass
class Runout:
    """Runout of one run. Lengths in m (horizontal), angle in degrees; NaN where nothing was affected."""

    runout_length: float      # horizontal distance from the release top to the runout end (along the path)
    alpha_deg: float          # runout (alpha) angle: atan((z_top - z_end) / runout_length)
    tan_alpha: float
    z_top: float              # bed elevation of the release top (m)
    z_end: float              # bed elevation of the runout end (m)
    s_top: float              # chainage of the release top (m; 2D with a path, else 0)
    s_end: float              # chainage of the runout end (m)
    top_xy: tuple             # map position of the release top (2D; 1D: (X, Z) on the chute profile)
    end_xy: tuple
    threshold: float          # h_max threshold (m)
    beyond_path: bool         # the runout end projects onto an end vertex of the path (path too short)

    def as_dict(self) -> dict:
        return asdict(self)


def runout(ds, path=None, threshold: float = RUNOUT_THRESHOLD, field: str = "h_max") -> Runout:
    """Runout length and alpha angle of a run's dataset (1D or 2D); see the module docstring."""
    if field not in ds:
        raise ConfigError("hazard.field", f"the dataset has no variable {field!r}")
    check_scene(ds)
    if "x" in ds.dims and "y" in ds.dims:
        return _runout_2d(ds, path, threshold, field)
    return _runout_1d(ds, threshold, field)


def check_scene(ds) -> None:
    """Raise ConfigError unless `ds` is a Saint-Venant run (1D or 2D, with or without [erosion]): a reduced
    model (order parameter, two-layer kinematic) stores no bed geometry for the runout and alpha angle."""
    text = ds.attrs.get("config")
    equations = tomllib.loads(text).get("scene", {}).get("equations", "saint_venant") if text else "saint_venant"
    if equations != "saint_venant":
        raise ConfigError("scene.equations", f"got {equations!r} (the run's config); the runout and alpha angle "
                          'need a "saint_venant" run (1D or 2D, with or without [erosion])')


def _bed(ds) -> np.ndarray:
    """The (y, x) bed elevation b; a run whose bed evolves ([erosion]: b over time) gives its first frame."""
    b = ds["b"]
    return (b.isel(time=0) if "time" in b.dims else b).values


def _release_mask(ds) -> np.ndarray:
    h0 = ds["h"].isel(time=0).values
    return np.nan_to_num(h0) > 0.0


def _nan_runout(threshold, z_top=math.nan, top=(math.nan, math.nan), s_top=math.nan) -> Runout:
    return Runout(math.nan, math.nan, math.nan, z_top, math.nan, s_top, math.nan, top, (math.nan, math.nan),
                  threshold, False)


def _runout_2d(ds, path, threshold, field) -> Runout:
    x, y = ds["x"].values, ds["y"].values
    b = _bed(ds)
    X, Y = np.meshgrid(x, y)
    released = _release_mask(ds)
    if not released.any():
        raise ConfigError("hazard", "the run has no released cell (h = 0 everywhere in the first frame)")
    top = np.argmax(np.where(released, b, -np.inf))
    top_xy = (float(X.flat[top]), float(Y.flat[top]))
    z_top = float(b.flat[top])
    affected = np.nan_to_num(ds[field].values) > threshold
    if path is None:
        if not affected.any():
            return _nan_runout(threshold, z_top, top_xy, 0.0)
        dist = np.hypot(X - top_xy[0], Y - top_xy[1])
        end = np.argmax(np.where(affected, dist, -np.inf))
        s_top, s_end, beyond = 0.0, float(dist.flat[end]), False
    else:
        line = read_polyline(path, "hazard.path") if not isinstance(path, np.ndarray) else path
        s_top = float(chainage(np.array([top_xy]), line)[0][0])
        if not affected.any():
            return _nan_runout(threshold, z_top, top_xy, s_top)
        idx = np.flatnonzero(affected)
        s, _ = chainage(np.column_stack((X.flat[idx], Y.flat[idx])), line)
        k = int(np.argmax(s))
        end = idx[k]
        s_end = float(s[k])
        total = path_length(line)
        beyond = bool(s_end >= total * (1 - 1e-12))
    z_end = float(b.flat[end])
    length = s_end - s_top
    tan_alpha = (z_top - z_end) / length if length > 0 else math.nan
    return Runout(length, math.degrees(math.atan(tan_alpha)) if length > 0 else math.nan, tan_alpha, z_top, z_end,
                  s_top, s_end, top_xy, (float(X.flat[end]), float(Y.flat[end])), threshold, beyond)


def chute_profile(ds) -> tuple[np.ndarray, np.ndarray]:
    """(X, Z) of the cell centres of a 1D run: horizontal distance and elevation (m) from its config's
    inclination profile, X = Z = 0 at the upstream face; midpoint rule per cell."""
    from .config import load_config
    from topography.chute import chute_geometry

    cfg = load_config(tomllib.loads(ds.attrs["config"]))
    x = ds["x"].values
    dx = float(x[1] - x[0]) if x.size > 1 else 1.0
    faces = np.concatenate(([x[0] - dx / 2], x + dx / 2))
    geometry = chute_geometry(cfg["domain"], x, faces, cfg.base_dir)
    theta = geometry.theta_cells
    X_faces = np.concatenate(([0.0], np.cumsum(np.cos(theta) * dx)))
    Z_faces = np.concatenate(([0.0], -np.cumsum(np.sin(theta) * dx)))
    return X_faces[:-1] + 0.5 * np.cos(theta) * dx, Z_faces[:-1] - 0.5 * np.sin(theta) * dx


def _runout_1d(ds, threshold, field) -> Runout:
    X, Z = chute_profile(ds)
    x = ds["x"].values
    released = _release_mask(ds)
    if not released.any():
        raise ConfigError("hazard", "the run has no released cell (h = 0 everywhere in the first frame)")
    top = int(np.flatnonzero(released)[0])
    affected = np.nan_to_num(ds[field].values) > threshold
    if not affected.any():
        return _nan_runout(threshold, float(Z[top]), (float(X[top]), float(Z[top])), float(X[top]))
    end = int(np.flatnonzero(affected)[-1])
    length = float(X[end] - X[top])
    tan_alpha = (Z[top] - Z[end]) / length if length > 0 else math.nan
    return Runout(length, math.degrees(math.atan(tan_alpha)) if length > 0 else math.nan, float(tan_alpha),
                  float(Z[top]), float(Z[end]), float(X[top]), float(X[end]), (float(X[top]), float(Z[top])),
                  (float(X[end]), float(Z[end])), threshold, bool(end == x.size - 1))


# --------------------------------------------------------------------------------------- probabilities
def exceedance_probability(stack: np.ndarray, thresholds) -> np.ndarray:
    """P(field > t) per cell for each threshold t: stack has the member axis first, (members, ...); the
    result is (thresholds, ...). Non-finite member values count as not exceeding."""
    stack = np.nan_to_num(np.asarray(stack, dtype=float), nan=-np.inf)
    if stack.shape[0] == 0:
        raise ValueError("exceedance_probability needs at least one member")
    return np.stack([np.mean(stack > t, axis=0) for t in np.asarray(thresholds, dtype=float)])


# -------------------------------------------------------------------------------------------- GeoTIFF
def dataset_crs(ds):
    """The rasterio CRS of a dataset's grid mapping (`crs` variable, else the global `crs`), or None."""
    from rasterio.crs import CRS

    text = None
    if "crs" in ds.variables:
        attrs = ds["crs"].attrs
        text = attrs.get("crs_wkt") or attrs.get("spatial_ref") or attrs.get("epsg_code")
    if not text:
        text = ds.attrs.get("crs")
    return CRS.from_user_input(text) if text else None


def raster_transform(ds):
    """The north-up affine transform of a dataset's cell-centre coordinates x, y (square cells)."""
    from rasterio.transform import Affine

    x, y = ds["x"].values, ds["y"].values
    dx = float(x[1] - x[0]) if x.size > 1 else float(y[1] - y[0])
    return Affine(dx, 0.0, float(x[0]) - dx / 2, 0.0, -dx, float(y[-1]) + dx / 2)


def write_geotiff(ds, variable: str, path: str | Path, dtype: str = "float32") -> Path:
    """Write a (y, x) field, or one band per index of a (k, y, x) field, as a north-up GeoTIFF with the
    dataset's CRS and transform; NaN is the nodata value. Returns the path."""
    import rasterio

    if variable not in ds:
        raise ConfigError("hazard.geotiff", f"the dataset has no variable {variable!r}; it has "
                          + ", ".join(v for v in ds.data_vars if ds[v].dims[-2:] == ("y", "x")))
    da = ds[variable]
    if da.dims[-2:] != ("y", "x") or da.ndim not in (2, 3):
        raise ConfigError("hazard.geotiff", f"{variable} has dimensions {da.dims}; a GeoTIFF needs (y, x) or (k, y, x)")
    values = np.asarray(da.values, dtype=float)
    bands = values[None] if values.ndim == 2 else values
    bands = np.where(np.isfinite(bands), bands, np.nan)[:, ::-1, :]  # rows north to south
    path = Path(path)
    profile = {"driver": "GTiff", "height": bands.shape[1], "width": bands.shape[2], "count": bands.shape[0],
               "dtype": dtype, "crs": dataset_crs(ds), "transform": raster_transform(ds), "nodata": float("nan")}
    tmp = path.with_name(f".{path.name}.part")
    with rasterio.open(tmp, "w", **profile) as dst:
        dst.write(bands.astype(dtype))
        if values.ndim == 3:
            index = da.dims[0]
            labels = ds[index].values if index in ds.coords else range(bands.shape[0])
            for k, label in enumerate(labels, start=1):
                dst.set_band_description(k, f"{variable} {index}={label}")
        else:
            dst.set_band_description(1, variable)
        units = da.attrs.get("units")
        if units:
            dst.update_tags(units=str(units))
    tmp.replace(path)
    return path


def export_geotiffs(ds, nc_path: str | Path, variables) -> list[Path]:
    """GeoTIFFs beside the NetCDF file: <stem>_<variable>.tif for each variable."""
    nc_path = Path(nc_path)
    return [write_geotiff(ds, name, nc_path.with_name(f"{nc_path.stem}_{name}.tif")) for name in variables]


# ------------------------------------------------------------------------------------------------ PNG
def summary_png(ds, png_path: str | Path, path=None, threshold: float = RUNOUT_THRESHOLD) -> Path:
    """A PNG summary. A run: peak thickness over a hillshade (2D) or the chute profile (1D), with the
    path, the release top, the runout end and the energy line. An ensemble summary (has
    `exceedance_probability`): one map per threshold and the median peak thickness."""
    from .plots import _figure, _hillshade

    plt = _figure()
    png_path = Path(png_path)
    line = None if path is None else (path if isinstance(path, np.ndarray) else read_polyline(path, "hazard.path"))
    if "exceedance_probability" in ds:
        _ensemble_png(plt, _hillshade, ds, png_path, line)
        return png_path
    result = runout(ds, line, threshold)
    if "y" not in ds.dims:
        X, Z = chute_profile(ds)
        fig, ax = plt.subplots(figsize=(8, 4), dpi=110)
        ax.plot(X, Z, color="0.3", lw=1.5, label="bed")
        ax.fill_between(X, Z, Z + ds["h_max"].values, color="tab:orange", alpha=0.6, label="peak thickness")
        if math.isfinite(result.runout_length):
            ax.plot([result.top_xy[0], result.end_xy[0]], [result.top_xy[1], result.end_xy[1]], "r--",
                    label=f"energy line, alpha = {result.alpha_deg:.2f} deg")
        ax.set_xlabel("horizontal distance (m)")
        ax.set_ylabel("elevation (m)")
        ax.legend(fontsize=8)
    else:
        x, y, b = ds["x"].values, ds["y"].values, _bed(ds)
        dx = float(x[1] - x[0])
        extent = (x[0] - dx / 2, x[-1] + dx / 2, y[0] - dx / 2, y[-1] + dx / 2)
        fig, ax = plt.subplots(figsize=(8, 6), dpi=110)
        ax.imshow(_hillshade(b, dx), origin="lower", extent=extent, cmap="gray", vmin=0, vmax=1)
        im = ax.imshow(np.ma.masked_less_equal(ds["h_max"].values, threshold), origin="lower", extent=extent,
                       cmap="viridis", alpha=0.85)
        fig.colorbar(im, ax=ax, shrink=0.8, label="peak thickness (m)")
        if line is not None:
            ax.plot(line[:, 0], line[:, 1], "w-", lw=1.2, label="path")
        ax.plot(*result.top_xy, "r^", label="release top")
        if math.isfinite(result.runout_length):
            ax.plot(*result.end_xy, "rv", label="runout end")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.legend(fontsize=8, loc="best")
    ax.set_title(f"{ds.attrs.get('title', '')}\nrunout {result.runout_length:.1f} m, alpha {result.alpha_deg:.2f} deg "
                 f"(h_max > {threshold:g} m)")
    fig.tight_layout()
    fig.savefig(png_path)
    plt.close(fig)
    return png_path


def _ensemble_png(plt, hillshade, ds, png_path, line):
    prob = ds["exceedance_probability"]
    thresholds = ds["threshold"].values[:3]
    median = None
    if "h_max_quantile" in ds and 0.5 in ds["quantile"].values:
        median = ds["h_max_quantile"].sel(quantile=0.5).values
    panels = len(thresholds) + (median is not None)
    if "y" not in ds.dims:
        fig, ax = plt.subplots(figsize=(8, 4), dpi=110)
        for t in thresholds:
            ax.plot(ds["x"].values, prob.sel(threshold=t).values, label=f"P(h_max > {t:g} m)")
        ax.set_xlabel("x along the chute (m)")
        ax.set_ylabel("probability")
        ax.legend(fontsize=8)
        ax.set_title(ds.attrs.get("title", ""))
    else:
        x, y = ds["x"].values, ds["y"].values
        dx = float(x[1] - x[0])
        extent = (x[0] - dx / 2, x[-1] + dx / 2, y[0] - dx / 2, y[-1] + dx / 2)
        shade = hillshade(ds["b"].values, dx) if "b" in ds else None
        fig, axes = plt.subplots(1, panels, figsize=(4.5 * panels, 4.5), dpi=110, squeeze=False)
        items = [(prob.sel(threshold=t).values, f"P(h_max > {t:g} m)", "magma_r", (0, 1)) for t in thresholds]
        if median is not None:
            items.append((median, "median h_max (m)", "viridis", (None, None)))
        for ax, (values, label, cmap, (lo, hi)) in zip(axes[0], items):
            if shade is not None:
                ax.imshow(shade, origin="lower", extent=extent, cmap="gray", vmin=0, vmax=1)
            im = ax.imshow(np.ma.masked_less_equal(values, 0), origin="lower", extent=extent, cmap=cmap,
                           vmin=lo, vmax=hi, alpha=0.85)
            fig.colorbar(im, ax=ax, shrink=0.8)
            if line is not None:
                ax.plot(line[:, 0], line[:, 1], "c-", lw=1.0)
            ax.set_title(label)
            ax.set_xlabel("x (m)")
        fig.suptitle(f"{ds.attrs.get('title', '')}: {int(ds.attrs.get('members_ok', 0))} members")
    fig.tight_layout()
    fig.savefig(png_path)
    plt.close(fig)
