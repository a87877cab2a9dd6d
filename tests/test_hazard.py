"""Issue 10, must-shows 4 and 5: the runout (alpha) angle against the energy line, and GeoTIFF export;
plus the path geometry, exceedance probabilities and the `savage-hutter hazard` command.

Energy line. For a rigid block sliding with Coulomb friction mu = tan(delta) from rest to rest, the
friction work mu g cos(theta) ds = mu g dX (dX horizontal) over the whole path equals the drop g dZ, so
tan(alpha) = dZ/dX = mu exactly for the centre of mass, on any profile, as long as nothing else takes
energy. What shifts it in the solver (each effect measured below):
- the front runs farther than the centre of mass (the pile spreads under its pressure gradient), and the
  alpha angle of `hazard.runout` is taken from the release top to the front: tan(alpha_front) < tan(alpha_cm);
- the normal stress on a concave bend carries the centripetal term kappa u^2 ([model] curvature = true),
  so friction takes the fraction 1 - exp(-2 mu dtheta) of the kinetic energy over a bend of dtheta;
- the 2D terrain-following model carries the map-view velocity through a slope break (docs/solver2d.md),
  which drops the fraction 1 - cos^2(theta) of the kinetic energy there.
A block that loses the fraction 1 - f of its kinetic energy at the foot of a plane at theta stops after
the flat distance f s (tan(theta) - mu)/mu (s the horizontal length it slid on the plane), so
tan(alpha_block) = tan(theta) / (1 + f (tan(theta) - mu) / mu).
"""
from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import savage_hutter
from savage_hutter import hazard
from savage_hutter.schema import ConfigError

ROOT = Path(__file__).resolve().parents[1]
THETA, DELTA = 30.0, 20.0
MU = math.tan(math.radians(DELTA))


def block_tan_alpha(theta_deg: float, mu: float, kept: float) -> float:
    """tan(alpha) of a block that keeps the fraction `kept` of its kinetic energy at the slope foot."""
    t = math.tan(math.radians(theta_deg))
    return t / (1.0 + kept * (t - mu) / mu)


def centre_of_mass_tan_alpha(X, Z, h0, h1, weight0=1.0, weight1=1.0) -> float:
    m0, m1 = h0 * weight0, h1 * weight1
    x0, z0 = np.sum(X * m0) / m0.sum(), np.sum(Z * m0) / m0.sum()
    x1, z1 = np.sum(X * m1) / m1.sum(), np.sum(Z * m1) / m1.sum()
    return (z0 - z1) / (x1 - x0)


def chute_1d(curvature: bool) -> dict:
    return {"domain": {"x_min": -10.0, "x_max": 200.0, "cells": 1050, "profile": "slope_to_flat", "slope_deg": THETA,
                       "transition_start": 100.0, "radius": 5.0, "final_slope_deg": 0.0},
            "initial": {"shape": "box", "x_start": -10.0, "x_end": 0.0, "thickness": 1.0},
            "friction": {"law": "coulomb", "delta_deg": DELTA}, "model": {"curvature": curvature},
            "boundary": {"left": "wall", "right": "outflow"}, "time": {"t_end": 40.0}}


def test_alpha_angle_of_the_1d_chute_is_the_energy_line():
    """1D slope-aligned chute, 30 deg bending (R = 5 m) onto the flat, Coulomb 20 deg, 0.2 m cells.
    Without the curvature term: tan(alpha_cm) = mu to 1 % (measured +0.31 %), the front 0-6 % below it
    (measured -3.9 %). With it: the block estimate with kept = exp(-2 mu pi/6) to 2 % (measured +0.6 %)."""
    flat = savage_hutter.run(chute_1d(curvature=False))
    X, Z = hazard.chute_profile(flat)
    cm = centre_of_mass_tan_alpha(X, Z, flat["h"].values[0], flat["h"].values[-1])
    front = hazard.runout(flat, threshold=0.01)
    print(f"1D, no curvature: tan(alpha_cm)/mu - 1 = {cm / MU - 1:+.4f}, front {front.tan_alpha / MU - 1:+.4f}")
    assert np.all(flat["u"].values[-1] == 0)  # at rest
    assert abs(cm / MU - 1) < 0.01
    assert 0.94 * MU < front.tan_alpha < MU
    assert front.alpha_deg == pytest.approx(math.degrees(math.atan(front.tan_alpha)))
    bend = savage_hutter.run(chute_1d(curvature=True))
    X, Z = hazard.chute_profile(bend)
    cm_bend = centre_of_mass_tan_alpha(X, Z, bend["h"].values[0], bend["h"].values[-1])
    expected = block_tan_alpha(THETA, MU, math.exp(-2 * MU * math.radians(THETA)))
    print(f"1D, curvature: tan(alpha_cm) = {cm_bend:.4f}, block estimate {expected:.4f} ({cm_bend / expected - 1:+.4f})")
    assert cm_bend / expected - 1 == pytest.approx(0, abs=0.02)


def plane_to_flat(curvature: bool = True, slope_break: str = "keep_speed") -> dict:
    return {"scene": {"name": "plane to flat", "dimension": 2},
            "topography": {"scene": "inclined_plane", "slope_deg": THETA, "dx": 1.0, "length": 240.0, "width": 4.0,
                           "slope_length": 120.0},
            "release": {"shape": "box", "center": [25.0, 0.0], "size": [10.0, 100.0], "thickness": 1.0},
            "friction": {"law": "coulomb", "delta_deg": DELTA},
            "model": {"curvature": curvature, "slope_break": slope_break},
            "boundary": {"west": "wall", "east": "outflow", "south": "wall", "north": "wall"},
            "time": {"t_end": 200.0, "rest_fraction": 0.0}}


def _cm_2d(ds) -> float:
    x = ds["x"].values
    b = ds["b"].values
    X, Z = np.broadcast_to(x, b.shape), b
    cos = 1 / np.sqrt(1 + np.gradient(b, x, axis=1) ** 2)
    return centre_of_mass_tan_alpha(X, Z, ds["h"].values[0], ds["deposit"].values, 1 / cos, 1 / cos)


def test_alpha_angle_of_a_coulomb_run_on_a_plane_to_flat_path():
    """Must-show 4. 2D, a 30 deg plane with a sharp foot onto the flat, Coulomb 20 deg (mu = 0.364), 1 m
    cells, run to exact rest; alpha from `hazard.runout` along the centre line. This is the earlier default
    model, `slope_break = "map_velocity"` (the default now keeps the tangent speed: the next test).

    Tolerance: mu <= tan(alpha) <= tan(alpha_block) with kept = cos^2(30) exp(-2 mu pi/6) = 0.51, i.e.
    tan(alpha) within +22 % of mu on this path (the slope-break and bend losses above; the front runs out
    beyond the centre of mass). Measured: tan(alpha) = 1.175 mu (0.4277); the centre of mass agrees with the
    block estimate 0.444 to +0.8 %. Without the curvature term (kept = cos^2 = 0.75, block 0.401): the
    centre of mass +1.0 % from the block, the front tan(alpha) = 1.065 mu."""
    line = np.array([[0.0, 0.0], [240.0, 0.0]])
    ds = savage_hutter.run(plane_to_flat(slope_break="map_velocity"))
    assert ds.attrs["status"] == "ok" and ds.attrs["stopped_at_rest"] == 1
    result = hazard.runout(ds, line, threshold=0.01)
    kept = math.cos(math.radians(THETA)) ** 2 * math.exp(-2 * MU * math.radians(THETA))
    block = block_tan_alpha(THETA, MU, kept)
    cm = _cm_2d(ds)
    print(f"2D: tan(alpha) = {result.tan_alpha:.4f} = {result.tan_alpha / MU:.4f} mu (alpha {result.alpha_deg:.2f} deg, "
          f"runout {result.runout_length:.1f} m); centre of mass {cm:.4f}, block estimate {block:.4f}")
    assert MU < result.tan_alpha <= block
    assert cm / block - 1 == pytest.approx(0, abs=0.02)
    # the geometry of the result: top of the release box at x = 20 m (z = 100 tan 30), front on the flat
    assert result.top_xy[0] == 20.0 and result.z_top == pytest.approx(100.0 * math.tan(math.radians(THETA)))
    assert result.z_end == 0.0 and result.runout_length == pytest.approx(result.end_xy[0] - 20.0)
    assert not result.beyond_path
    flat = savage_hutter.run(plane_to_flat(curvature=False, slope_break="map_velocity"))
    cm_flat = _cm_2d(flat)
    block_flat = block_tan_alpha(THETA, MU, math.cos(math.radians(THETA)) ** 2)
    front_flat = hazard.runout(flat, line, threshold=0.01).tan_alpha
    print(f"2D without curvature: front {front_flat / MU:.4f} mu; centre of mass {cm_flat:.4f}, block {block_flat:.4f}")
    assert cm_flat / block_flat - 1 == pytest.approx(0, abs=0.02)
    assert MU < front_flat < block_flat


def test_keep_speed_removes_the_2d_slope_break_loss():
    """`[model] slope_break = "keep_speed"` (the default): the momentum that mass carries into a cell of another slope keeps its
    bed-tangent speed. On the plane-to-flat path above the centre of mass then follows the block that loses
    only the bend's friction (kept = exp(-2 mu pi/6), as the 1D curved chute: 0.4148 there, block 0.4123), not
    the cos^2(theta) of the default model. Measured: centre of mass 0.4129 (+0.15 %), front tan(alpha) =
    1.087 mu (default 1.175 mu). Without the curvature term the centre of mass follows tan(alpha) = mu, as in
    1D."""
    line = np.array([[0.0, 0.0], [240.0, 0.0]])
    ds = savage_hutter.run(plane_to_flat(slope_break="keep_speed"))
    assert ds.attrs["status"] == "ok" and ds.attrs["stopped_at_rest"] == 1
    cm = _cm_2d(ds)
    block = block_tan_alpha(THETA, MU, math.exp(-2 * MU * math.radians(THETA)))
    front = hazard.runout(ds, line, threshold=0.01).tan_alpha
    print(f"2D keep_speed: centre of mass {cm:.4f}, block {block:.4f} ({cm / block - 1:+.4f}); front {front / MU:.4f} mu")
    assert cm / block - 1 == pytest.approx(0, abs=0.01)
    assert MU < front < 1.12 * MU
    flat = savage_hutter.run(plane_to_flat(curvature=False, slope_break="keep_speed"))
    cm_flat = _cm_2d(flat)
    print(f"2D keep_speed, no curvature: centre of mass {cm_flat / MU:.4f} mu")
    assert cm_flat / MU - 1 == pytest.approx(0, abs=0.02)
    volume = ds["volume"].values
    assert abs(volume[-1] - volume[0]) <= 1e-12 * volume[0]


def test_keep_speed_changes_nothing_on_a_plane():
    # the correction is zero between cells whose slopes agree to 1e-12: a dam break on a plane (whose cell
    # slopes, from the rounded z, differ by 1e-14) is bit for bit the "map_velocity" model's
    from savage_hutter.grids.raster2d import Raster2D

    x = np.arange(80) * 1.0
    X, Y = np.meshgrid(x, x[:30])
    z = -math.tan(math.radians(THETA)) * (X * math.cos(0.5) + Y * math.sin(0.5))
    h = np.where((X - 20) ** 2 + (Y - 15) ** 2 < 36, 1.0, 0.0)
    runs = [Raster2D.from_arrays(z, 1.0, thickness=h, order=2, slope_break=mode,
                                 boundary={e: "outflow" for e in ("west", "east", "south", "north")})
            for mode in ("map_velocity", "keep_speed")]
    for run in runs:
        assert run.advance(3.0) == 0
    assert np.array_equal(runs[0].thickness, runs[1].thickness) and np.array_equal(runs[0].speed, runs[1].speed)
    assert runs[0].speed.max() > 5.0


def synthetic_run(h_max, b=None, h0=None, dx=1.0):
    """A run-shaped Dataset on a (3, 5) grid for the geometry tests."""
    import xarray as xr

    ny, nx = h_max.shape
    b = np.zeros((ny, nx)) if b is None else b
    h0 = np.zeros((ny, nx)) if h0 is None else h0
    return xr.Dataset({"h": (("time", "y", "x"), np.stack([h0, h_max])), "b": (("y", "x"), b),
                       "h_max": (("y", "x"), h_max), "volume": ("time", [1.0, 1.0])},
                      coords={"time": [0.0, 1.0], "y": np.arange(ny) * dx, "x": np.arange(nx) * dx})


def test_chainage_and_runout_along_a_bent_path():
    # an L-shaped path: east along y = 0 for 4 m, then north for 2 m (total 6 m)
    line = np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 2.0]])
    s, d = hazard.chainage(np.array([[1.0, 0.5], [4.5, 1.0], [3.0, 2.0], [-1.0, 0.0], [5.0, 3.0]]), line)
    assert np.allclose(s, [1.0, 5.0, 6.0, 0.0, 6.0])
    assert np.allclose(d, [0.5, 0.5, 1.0, 1.0, math.hypot(1.0, 1.0)])
    b = np.array([[10.0, 8.0, 6.0, 4.0, 2.0]] * 3)
    h0 = np.zeros((3, 5))
    h0[0, 0] = h0[0, 1] = 1.0
    h_max = np.zeros((3, 5))
    h_max[0, :] = 0.5
    h_max[1, 4] = 0.2  # (x, y) = (4, 1): chainage 5
    result = hazard.runout(synthetic_run(h_max, b, h0), line, threshold=0.1)
    assert result.top_xy == (0.0, 0.0) and result.z_top == 10.0
    assert result.end_xy == (4.0, 1.0) and result.s_end == 5.0 and result.z_end == 2.0
    assert result.runout_length == 5.0 and result.tan_alpha == pytest.approx(8.0 / 5.0)
    assert not result.beyond_path
    h_max[2, 4] = 0.2  # reaches the end vertex (4, 2): the path is too short
    assert hazard.runout(synthetic_run(h_max, b, h0), line, threshold=0.1).beyond_path
    # nothing above the threshold: NaN runout
    assert math.isnan(hazard.runout(synthetic_run(h_max, b, h0), line, threshold=5.0).runout_length)


def test_polyline_files(tmp_path):
    coords = [[0.0, 0.0], [3.0, 4.0], [3.0, 10.0]]
    (tmp_path / "p.geojson").write_text(json.dumps({"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {}, "geometry": {"type": "Point", "coordinates": [0, 0]}},
        {"type": "Feature", "properties": {}, "geometry": {"type": "LineString", "coordinates": coords}}]}))
    (tmp_path / "p.csv").write_text("x,y\n0,0\n3,4\n3,10\n")
    import shapefile

    with shapefile.Writer(str(tmp_path / "p"), shapeType=shapefile.POLYLINE) as w:
        w.field("name", "C")
        w.line([coords])
        w.record("path")
    for name in ("p.geojson", "p.csv", "p.shp"):
        line = hazard.read_polyline(tmp_path / name)
        assert np.array_equal(line, coords) and hazard.path_length(line) == 11.0
    for bad in ([[0.0, 0.0]], [[0.0, 0.0], [0.0, 0.0]], tmp_path / "none.geojson", [[0.0, "a"]]):
        with pytest.raises(ConfigError) as err:
            hazard.read_polyline(bad, "hazard.path")
        assert err.value.key == "hazard.path"


def test_exceedance_probability_counts_strictly_greater():
    stack = np.array([[0.0, 0.1, 0.3, np.nan], [0.2, 0.1, 0.05, 1.0]])
    assert np.array_equal(hazard.exceedance_probability(stack, [0.1]), [[0.5, 0.0, 0.5, 0.5]])


def _geotiff_dem(tmp_path):
    """A 30 deg plane onto the flat as a GeoTIFF in EPSG:31287 at avaKot's lower-left corner (2 m cells)."""
    import topography
    from topography.terrain import make_grid

    grid = topography.inclined_plane(slope_deg=THETA, dx=2.0, length=80.0, width=20.0, slope_length=40.0)
    z = grid.at_node["topographic__elevation"].reshape(grid.shape)
    terrain = topography.Terrain.from_grid(make_grid(z, 2.0, (176975.937, 376240.335)), crs="EPSG:31287")
    topography.write_geotiff(tmp_path / "dem.tif", terrain)
    return terrain


def test_geotiff_export_has_the_dem_crs_and_transform(tmp_path):
    """Must-show 5: a run on a GeoTIFF DEM; h_max, speed_max and arrival_time exported beside the NetCDF
    open in rasterio with the DEM's own CRS and transform, values north-up and NaN as nodata."""
    import rasterio

    _geotiff_dem(tmp_path)
    cfg = {"scene": {"name": "GeoTIFF DEM", "dimension": 2}, "topography": {"dem": str(tmp_path / "dem.tif")},
           "release": {"shape": "box", "center": [176975.937 + 10.0, 376240.335 + 10.0], "size": [8.0, 8.0],
                       "thickness": 1.0},
           "friction": {"law": "coulomb", "delta_deg": 22.0}, "time": {"t_end": 30.0}}
    nc = tmp_path / "run.nc"
    ds = savage_hutter.run(cfg, output=nc)
    written = hazard.export_geotiffs(ds, nc, ["h_max", "speed_max", "arrival_time"])
    assert [p.name for p in written] == ["run_h_max.tif", "run_speed_max.tif", "run_arrival_time.tif"]
    with rasterio.open(tmp_path / "dem.tif") as dem:
        dem_crs, dem_transform, dem_shape = dem.crs, dem.transform, dem.shape
    assert dem_crs.to_epsg() == 31287
    for path, name in zip(written, ("h_max", "speed_max", "arrival_time")):
        with rasterio.open(path) as tif:
            assert tif.crs == dem_crs and tif.transform == dem_transform and tif.shape == dem_shape
            values = tif.read(1)
            assert math.isnan(tif.nodata)
        expected = ds[name].values[::-1].astype("float32")
        assert np.array_equal(values, expected, equal_nan=True)
    assert np.isnan(values).any() and np.isfinite(values).any()  # arrival_time: NaN where never reached


@pytest.mark.skipif(not (ROOT.parent / "shared" / "data" / "avaframe" / "avaKot" / "Inputs" / "avaKot.asc").is_file(),
                    reason="shared avaKot data not present")
def test_geotiff_transform_of_the_avakot_grid(tmp_path):
    """The transform and CRS of an export on the avaKot grid (ESRI ASCII DEM, EPSG:31287 from the config)
    equal the DEM's own (topography.Terrain.transform), without running the 400 s scene: the run's
    dataset layout is the DEM's x, y and b."""
    import rasterio
    import topography
    import xarray as xr
    from rasterio.transform import Affine

    terrain = topography.load_dem(ROOT.parent / "shared" / "data" / "avaframe" / "avaKot" / "Inputs" / "avaKot.asc",
                                  crs="EPSG:31287")
    ds = xr.Dataset({"h_max": (("y", "x"), terrain.elevation.copy())}, coords={"x": terrain.x, "y": terrain.y},
                    attrs={"crs": terrain.crs})
    path = hazard.write_geotiff(ds, "h_max", tmp_path / "kot.tif", dtype="float64")
    with rasterio.open(path) as tif:
        assert tif.crs.to_epsg() == 31287
        assert tif.transform.almost_equals(Affine.from_gdal(*terrain.transform), precision=1e-6)
        assert np.array_equal(tif.read(1)[::-1], terrain.elevation)


def test_hazard_cli(tmp_path):
    _geotiff_dem(tmp_path)
    cfg = tmp_path / "run.toml"
    cfg.write_text(f"""
[scene]
dimension = 2
[topography]
dem = "dem.tif"
[release]
shape = "box"
center = [{176975.937 + 10.0}, {376240.335 + 10.0}]
size = [8.0, 8.0]
thickness = 1.0
[friction]
law = "coulomb"
delta_deg = 22.0
[time]
t_end = 30.0
[output]
path = "run.nc"
""")
    line = tmp_path / "line.geojson"
    y0 = 376240.335 + 10.0
    line.write_text(json.dumps({"type": "LineString", "coordinates": [[176975.937, y0], [176975.937 + 80.0, y0]]}))
    env = {"PYTHONPATH": str(ROOT)}
    import os

    env = dict(os.environ, **env)
    done = subprocess.run([sys.executable, "-m", "savage_hutter", "run", str(cfg), "--quiet"], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    done = subprocess.run([sys.executable, "-m", "savage_hutter", "hazard", "run.nc", "--path", "line.geojson",
                           "--geotiff", "h_max", "deposit", "--png", "--json"], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout.splitlines()[0])
    assert report["runout_length"] > 0 and 0 < report["alpha_deg"] < THETA
    for name in ("run_h_max.tif", "run_deposit.tif", "run_hazard.png"):
        assert (tmp_path / name).is_file()
    for args, key in ((["missing.nc"], "missing.nc"), (["run.nc", "--path", "nope.geojson"], "--path"),
                      (["run.nc", "--geotiff", "h_maximum"], "hazard.geotiff"), (["run.nc", "--threshold", "-1"],
                                                                                 "--threshold")):
        bad = subprocess.run([sys.executable, "-m", "savage_hutter", "hazard", *args], cwd=tmp_path, env=env,
                             capture_output=True, text=True, timeout=300)
        assert bad.returncode == 2 and bad.stderr.startswith(f"error: {key}:") and len(bad.stderr.splitlines()) == 1
