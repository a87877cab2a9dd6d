"""2D runs through the config, `savage_hutter.run` and `savage-hutter run`: CF output on (time, y, x), peak
fields, grid_mapping, the stop at rest, maps (issue 5, "Output")."""
from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

import savage_hutter
from savage_hutter.config import load_config
from savage_hutter.schema import ConfigError


def scene(**changes):
    cfg = {
        "scene": {"name": "2D test", "dimension": 2},
        "topography": {"scene": "tilted_plane", "slope_deg": 35.0, "azimuth_deg": 30.0, "dx": 2.0,
                       "length": 120.0, "width": 100.0, "runout_start": 10.0},
        "release": {"shape": "paraboloid", "center": [-30.0, -15.0], "radius": 12.0, "height": 3.0, "metric": "bed"},
        "friction": {"law": "coulomb", "delta_deg": 25.0},
        "boundary": {"west": "wall", "east": "wall", "south": "wall", "north": "wall"},
        "time": {"t_end": 40.0},
        "output": {"every": 5.0},
    }
    for section, table in changes.items():
        cfg.setdefault(section, {}).update(table)
    return cfg


@pytest.fixture(scope="module")
def dataset():
    return savage_hutter.run(scene())


def test_2d_run_output(dataset):
    ds = dataset
    assert ds.attrs["status"] == "ok"
    assert ds["h"].dims == ("time", "y", "x")
    for name in ("h", "u", "v", "b", "h_max", "speed_max", "pressure_max", "arrival_time", "deposit", "volume"):
        assert name in ds and ds[name].attrs["units"] and ds[name].attrs["long_name"]
    assert ds["b"].dims == ("y", "x")
    h = ds["h"].values
    assert np.all(h >= 0) and np.all(np.isfinite(h))
    volume = ds["volume"].values
    assert np.all(np.abs(volume - volume[0]) <= 1e-12 * volume[0])  # walls
    assert np.allclose(ds["pressure_max"].values, 1600.0 * ds["speed_max"].values ** 2)
    assert np.array_equal(ds["deposit"].values, h[-1])
    arrival = ds["arrival_time"].values
    assert np.isnan(arrival).any() and np.nanmax(arrival) > 0
    assert np.all(ds["h_max"].values >= h.max(axis=0) - 1e-15)


def test_2d_run_stops_at_rest(dataset):
    ds = dataset
    assert ds.attrs["stopped_at_rest"] == 1
    assert ds.attrs["end_time_s"] < 40.0
    assert ds["time"].values[-1] == pytest.approx(ds.attrs["end_time_s"])
    ke = ds["kinetic_energy"].values
    assert ke.max() <= ds.attrs["kinetic_energy_peak"]  # the peak is taken over every step
    assert ke[-1] <= 0.01 * ds.attrs["kinetic_energy_peak"]
    assert ke[-1] == pytest.approx(ds.attrs["kinetic_energy_peak"] * 0.01, rel=0.5)


def test_grid_mapping_and_plots(tmp_path):
    cfg = scene(topography={"crs": "EPSG:31287"}, time={"t_end": 2.0}, output={"plots": ["maps"]})
    target = tmp_path / "run.nc"
    ds = savage_hutter.run(cfg, output=target)
    assert target.is_file() and (tmp_path / "run_maps.png").is_file()
    assert ds["h"].attrs["grid_mapping"] == "crs"
    assert "31287" in str(ds["crs"].attrs.get("crs_wkt", "")) or ds["crs"].attrs.get("epsg_code")


def test_cli_run_and_check(tmp_path):
    text = """
[scene]
dimension = 2
[topography]
scene = "cone"
slope_deg = 20.0
radius = 20.0
dx = 1.0
length = 50.0
width = 50.0
[release]
shape = "circle"
center = [0.0, 0.0]
radius = 4.0
thickness = 1.0
[friction]
law = "coulomb"
delta_deg = 15.0
[time]
t_end = 1.0
"""
    path = tmp_path / "cone.toml"
    path.write_text(text)
    out = tmp_path / "cone.nc"
    run = subprocess.run([sys.executable, "-m", "savage_hutter", "run", str(path), "--output", str(out), "--quiet"],
                         capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    assert out.is_file()
    check = subprocess.run([sys.executable, "-m", "savage_hutter", "check", str(path)], capture_output=True, text=True)
    assert check.returncode == 0, check.stderr
    path.write_text(text + "\n[domain]\nx_min = 0.0\n")
    bad = subprocess.run([sys.executable, "-m", "savage_hutter", "check", str(path)], capture_output=True, text=True)
    assert bad.returncode == 2 and bad.stderr.startswith("error: domain:")


def test_config_keys_by_dimension():
    with pytest.raises(ConfigError) as err:
        load_config(scene(boundary={"left": "wall"}))
    assert err.value.key == "boundary.left"
    with pytest.raises(ConfigError) as err:
        load_config(scene(model={"earth_pressure": "savage_hutter", "internal_friction_deg": 35.0}))
    assert err.value.key == "model.earth_pressure"
    one_d = {"domain": {"x_min": 0.0, "x_max": 1.0, "cells": 4}, "initial": {"shape": "uniform", "thickness": 0.1},
             "friction": {"law": "coulomb", "delta_deg": 20.0}, "time": {"t_end": 1.0},
             "material": {"density": 2000.0}}
    with pytest.raises(ConfigError) as err:
        load_config(one_d)
    assert err.value.key == "material"
    cfg = load_config(scene(material={"density": 2000.0}, time={"rest_fraction": 0.001}))
    assert cfg["material"]["density"] == 2000.0 and cfg["time"]["rest_fraction"] == 0.001
    assert load_config(scene())["output"]["arrival_threshold"] == 0.01
    assert load_config(scene())["model"]["slope_break"] == "keep_speed"
    assert load_config(scene(model={"slope_break": "map_velocity"}))["model"]["slope_break"] == "map_velocity"
    with pytest.raises(ConfigError) as err:
        load_config(scene(model={"slope_break": "rotate"}))
    assert err.value.key == "model.slope_break" and "'map_velocity', 'keep_speed'" in err.value.message
    with pytest.raises(ConfigError) as err:
        load_config({**{k: v for k, v in one_d.items() if k != "material"}, "model": {"slope_break": "keep_speed"}})
    assert err.value.key == "model.slope_break"  # 2D only
