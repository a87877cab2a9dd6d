"""Config validation details: defaults, overrides, law keys, round trip of the stored config."""
from __future__ import annotations

import os
import tomllib
from pathlib import Path

import pytest

from savage_hutter.config import load_config
from savage_hutter.schema import ConfigError
from conftest import BASE, merged


def test_defaults_and_roundtrip():
    cfg = load_config(BASE)
    assert cfg["numerics"]["cfl"] == 0.45 and cfg["numerics"]["limiter"] == "minmod"
    assert cfg["model"] == {"shape_factor": 1.0, "earth_pressure": 1.0, "curvature": True}
    again = load_config(tomllib.loads(cfg.to_toml()))
    assert dict(again) == dict(cfg)


@pytest.mark.parametrize("sections, key", [
    ({"friction": {"law": "coulomb", "delta_deg": 20.0, "mu": 0.3}}, "friction.mu"),
    ({"friction": {"law": "coulomb"}}, "friction.delta_deg"),
    ({"domain": {"radius": 5.0}}, "domain.radius"),
    ({"domain": {"x_max": -70.0}}, "domain.x_max"),
    ({"initial": {"shape": "box", "x_start": 0.0, "x_end": -1.0, "thickness": 1.0}}, "initial.x_end"),
    ({"initial": {"shape": "cone"}}, "initial.shape"),
    ({"boundary": {"left": "periodic"}}, "boundary.right"),
    ({"boundary": {"left": {"inflow": {"thickness": 1.0}}}}, "boundary.left.inflow"),
    ({"boundary": {"left": "open"}}, "boundary.left"),
    ({"output": {"times": [1.0, 9.0]}}, "output.times[1]"),
    ({"output": {"plots": ["map"]}}, "output.plots[0]"),
    ({"model": {"earth_pressure": "savage_hutter"}}, "model.internal_friction_deg"),
    ({"model": {"internal_friction_deg": 30.0}}, "model.internal_friction_deg"),
    ({"numerics": {"cfl": 0.9}}, "numerics.cfl"),
    ({"numerics": {"threads": 2}}, "numerics.threads"),  # 2D only: the 1D kernels are serial
    ({"time": {"t_end": float("nan")}}, "time.t_end"),
])
def test_errors_name_the_key(sections, key):
    with pytest.raises(ConfigError) as err:
        load_config(merged(BASE, **sections))
    assert err.value.key == key


def test_overrides_parse_as_toml_and_fall_back_to_strings():
    cfg = load_config(BASE, ["domain.cells=100", "numerics.limiter=mc", 'scene.name="x y"', "output.times=[1, 2]"])
    assert cfg["domain"]["cells"] == 100 and cfg["numerics"]["limiter"] == "mc"
    assert cfg["scene"]["name"] == "x y" and cfg["output"]["times"] == [1.0, 2.0]
    with pytest.raises(ConfigError):
        load_config(BASE, ["cells=3"])


def test_bool_is_not_a_number():
    with pytest.raises(ConfigError) as err:
        load_config(merged(BASE, domain={"cells": True}))
    assert err.value.key == "domain.cells"


def test_2d_threads_key():
    raw = {"scene": {"dimension": 2}, "topography": {"scene": "flat"}, "release": {"shape": "none"},
           "friction": {"law": "coulomb", "delta_deg": 20.0}, "time": {"t_end": 1.0}}
    assert load_config(raw)["numerics"]["threads"] == 0
    assert load_config(dict(raw, numerics={"threads": 1}))["numerics"]["threads"] == 1
    with pytest.raises(ConfigError) as err:
        load_config(dict(raw, numerics={"threads": 10_000}))
    assert err.value.key == "numerics.threads"


def test_inflow_keys_come_out_in_one_order_whatever_the_process():
    """The validated inflow table lists its keys in a fixed order, not in a set's, whose order changes with the
    process's string hashing (PYTHONHASHSEED): the config echoed into the NetCDF file is then the same in every
    run."""
    import subprocess
    import sys

    probe = ("from savage_hutter.config import load_config; from conftest import BASE, merged; "
             "print(list(load_config(merged(BASE, boundary={'left': {'inflow': {'velocity': 1.0, 'thickness': 0.1}},"
             " 'right': 'outflow'}))['boundary']['left']['inflow']))")
    tests_dir = Path(__file__).resolve().parent
    path = os.pathsep.join([str(tests_dir.parent), os.environ.get("PYTHONPATH", "")])
    orders = {subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True,
                             cwd=str(tests_dir), env={**os.environ, "PYTHONHASHSEED": str(seed), "PYTHONPATH": path}
                             ).stdout.strip() for seed in range(6)}
    assert orders == {"['thickness', 'velocity']"}
