"""The order-parameter config scene (models/order_parameter_scene.py): built from a dict, run, checked."""
from __future__ import annotations

import numpy as np
import pytest

from savage_hutter.core.chute1d import STATUS_OK, STATUS_STEP_LIMIT
from savage_hutter.models.order_parameter import branch_amplitudes, front_speed
from savage_hutter.models.order_parameter_scene import CONFIG_KEYS, OrderParameterScene, config_keys
from savage_hutter.schema import ConfigError, validate_table


def _cfg_1d(**over):
    cfg = {
        "scene": {"equations": "order_parameter", "dimension": 1},
        "order_parameter": {"delta0": 1.05, "beta": 0.0, "alpha": 0.0},
        "numerics": {"dt_max": 0.01},
        "domain": {"x_min": 0.0, "x_max": 200.0, "cells": 800},
        "initial": {"thickness": 5.0, "A": 0.0,
                    "perturbation": {"shape": "box", "x_start": 0.0, "x_end": 20.0,
                                     "A": branch_amplitudes(1.05, 5.0)[0]}},
        "boundary": {"left": "no_flux", "right": "no_flux"},
    }
    for k, v in over.items():
        cfg[k] = v
    return cfg


def _front(frame, x):
    return x[np.nonzero(frame["A"] > 0.5 * frame["A"].max())[0].max()]


def test_scene_1d_front_speed_from_a_dict():
    s = OrderParameterScene.from_config(_cfg_1d())
    assert s.dimension == 1 and s.x.shape == (800,) and s.time == 0.0
    assert s.advance(40.0) == STATUS_OK and s.time == 40.0
    x40 = _front(s.frame(), s.x)
    assert s.advance(100.0) == STATUS_OK
    c = (_front(s.frame(), s.x) - x40) / 60.0
    assert c == pytest.approx(front_speed(1.05, 5.0), rel=0.01)  # the lecture's front speed, via the scene
    f = s.frame()
    assert set(f) == {"h", "u", "A"} and np.all(f["u"] == 0.0)  # alpha = 0: no flux, h frozen
    assert s.volume() == pytest.approx(5.0 * 200.0, rel=1e-14)
    assert s.steps == 10000


def test_scene_1d_fed_chute_budget_peaks_and_step_limit():
    cfg = _cfg_1d(order_parameter={"delta0": 1.05, "beta": 1.0, "alpha": 0.05, "delta_range": [0.5, 1.8],
                                   "seed": 1e-6},
                  numerics={"dt_max": 0.2},
                  domain={"x_max": 60.0, "cells": 120},
                  initial={"thickness": 2.5},
                  boundary={"left": {"flux": 1.0}, "right": "outflow"})
    s = OrderParameterScene.from_config(cfg)
    v0 = s.volume()
    assert s.advance(300.0) == STATUS_OK
    f = s.frame()
    np.testing.assert_allclose(f["u"], 0.05 * f["A"] * f["h"] ** 2)
    assert s.mass_in == pytest.approx(300.0, rel=1e-12)
    assert s.volume() - s.mass_in + s.mass_out == pytest.approx(v0, rel=1e-12)
    p = s.peaks()
    assert np.all(p["h_max"] >= f["h"]) and np.all(p["speed_max"] >= f["u"]) and p["speed_max"].max() > 0
    assert s.advance(400.0, max_steps=3) == STATUS_STEP_LIMIT and s.time < 400.0


def test_scene_2d_point_perturbation_runs_with_v_zero():
    cfg = {
        "scene": {"dimension": 2},
        "order_parameter": {"delta0": 1.06, "beta": 0.25, "alpha": 0.05, "delta_range": [0.5, 1.8]},
        "numerics": {"dt_max": 0.1},
        "domain": {"x_max": 80.0, "cells": 80, "y_max": 40.0, "cells_y": 40},
        "initial": {"thickness": 5.5, "perturbation": {"shape": "disc", "center": [40.0, 20.0], "radius": 8.0,
                                                       "A": 1.2}},
        "boundary": {"west": "no_flux", "east": "outflow", "south": "periodic", "north": "periodic"},
    }
    s = OrderParameterScene.from_config(cfg)
    assert s.y.shape == (40,) and s.x.shape == (80,)
    v0 = s.volume()
    assert s.advance(20.0) == STATUS_OK
    f = s.frame()
    assert set(f) == {"h", "u", "v", "A"} and f["h"].shape == (40, 80) and np.all(f["v"] == 0.0)
    assert f["A"].max() > 0.5 and f["h"].min() >= 0.0
    assert s.volume() + s.mass_out == pytest.approx(v0, rel=1e-13)
    # symmetric across the slope about the disc centre
    np.testing.assert_allclose(f["A"][:20], f["A"][39:19:-1], atol=1e-9)


def test_scene_schema_and_errors():
    # the union schema accepts both dimensions' sections; the per-dimension one is exact
    validate_table("domain", {"x_max": 1.0, "cells": 4}, CONFIG_KEYS["domain"])
    with pytest.raises(ConfigError) as e:
        validate_table("domain", {"x_max": 1.0, "cells": 4, "cells_y": 3}, config_keys(1)["domain"])
    assert e.value.key == "domain.cells_y"
    bad = [
        (dict(boundary={"left": "periodic", "right": "outflow"}), "boundary.right"),
        (dict(boundary={"left": {"flux": -1.0}}), "boundary.left"),
        (dict(boundary={"left": "outflow"}), "boundary.left"),
        (dict(order_parameter={"beta": 1.0}), "order_parameter.delta0"),
        (dict(order_parameter={"delta0": 1.0, "alpha": -1.0}), "order_parameter.alpha"),
        (dict(initial={"A": 0.1}), "initial.thickness"),
        (dict(initial={"thickness": 1.0, "perturbation": {"shape": "disc", "center": [1.0, 2.0], "radius": 1.0,
                                                          "A": 1.0}}), "initial.perturbation.center"),
        (dict(domain={"x_min": 1.0, "x_max": 0.0, "cells": 4}), "domain.x_max"),
    ]
    for over, key in bad:
        with pytest.raises(ConfigError) as e:
            OrderParameterScene.from_config(_cfg_1d(**over))
        assert e.value.key == key, over


def test_scene_initial_file(tmp_path):
    import xarray as xr
    x = (np.arange(10) + 0.5) * 1.0
    xr.Dataset({"h": ("x", np.linspace(1, 2, 10)), "A": ("x", np.full(10, 0.2))}, coords={"x": x}).to_netcdf(
        tmp_path / "init.nc")
    cfg = _cfg_1d(initial={"file": str(tmp_path / "init.nc")}, domain={"x_max": 10.0, "cells": 10})
    s = OrderParameterScene.from_config(cfg)
    np.testing.assert_allclose(s.frame()["h"], np.linspace(1, 2, 10))
    np.testing.assert_allclose(s.frame()["A"], 0.2)
    with pytest.raises(ConfigError):
        OrderParameterScene.from_config(_cfg_1d(initial={"file": str(tmp_path / "init.nc")},
                                                domain={"x_max": 10.0, "cells": 11}))


def _fed_cfg(**op):
    return _cfg_1d(order_parameter={"delta0": 1.2, "beta": 0.25, "alpha": 0.025, "delta_range": [0.5, 1.8],
                                    "seed": 1e-6, **op},
                   numerics={"dt_max": 0.2}, domain={"x_max": 40.0, "cells": 80}, initial={"thickness": 3.0},
                   boundary={"left": {"flux": 0.02}, "right": "outflow"})


def test_scene_fixed_flux_inlet_A_default_is_the_literal_inlet_and_the_old_one_is_selectable():
    # [order_parameter] inlet_A: "flux" (default, A = J0/(alpha h0^3) on the inlet face, capped at 2/sqrt(3)),
    # "zero_gradient" (dA/dx = 0, the default before), or a number (A on the face); the scene runs what the
    # driver runs with the same inlet_A
    from savage_hutter.models.order_parameter import INLET_CAP, OrderParameter1D

    assert CONFIG_KEYS["order_parameter"]["inlet_A"].default == "flux"
    for inlet, expect in ((None, ("flux", INLET_CAP)), ("flux", ("flux", INLET_CAP)),
                          ("zero_gradient", "zero_gradient"), (0.5, 0.5), (1, 1.0)):
        cfg = _fed_cfg() if inlet is None else _fed_cfg(inlet_A=inlet)
        s = OrderParameterScene.from_config(cfg)
        assert s.model.inlet() == expect
        assert s.advance(100.0) == STATUS_OK
        ref = OrderParameter1D(h=3.0, A=0.0, dx=0.5, cells=80, delta0=1.2, beta=0.25, alpha=0.025, left={"flux": 0.02},
                               right="outflow", dt_max=0.2, delta_range=(0.5, 1.8), seed=1e-6,
                               **({} if inlet is None else {"inlet_A": inlet}))
        ref.advance(100.0)
        np.testing.assert_array_equal(s.frame()["h"], ref.h)


def test_scene_bad_inlet_A_is_a_config_error_naming_the_key():
    for bad, words in (("neumann", '"flux"'), (-1.0, ">= 0"), (True, "a string or a number")):
        with pytest.raises(ConfigError) as e:
            OrderParameterScene.from_config(_fed_cfg(inlet_A=bad))
        assert e.value.key == "order_parameter.inlet_A" and repr(bad) in str(e.value) and words in str(e.value)
    # keys a module does not use are errors: a non-default inlet_A needs a fixed-flux uphill end
    cfg = _cfg_1d(order_parameter={"delta0": 1.05, "inlet_A": "zero_gradient"})
    with pytest.raises(ConfigError) as e:
        OrderParameterScene.from_config(cfg)
    assert e.value.key == "order_parameter.inlet_A" and "flux = J0" in e.value.message
    OrderParameterScene.from_config(_cfg_1d(order_parameter={"delta0": 1.05, "inlet_A": "flux"}))  # the default


def test_scene_bad_inlet_A_via_the_cli_is_one_line(tmp_path):
    # load_config (so `savage-hutter check` and `run`) reports it as the project's one-line error, exit 2
    import os
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(root), os.environ.get("PYTHONPATH", "")]))
    toml = root / "experiments" / "order_parameter" / "front_1d.toml"
    cfg = tmp_path / "fed.toml"
    cfg.write_text(toml.read_text().replace('left = "no_flux"', "left = { flux = 0.5 }")
                   .replace("[order_parameter]\n", '[order_parameter]\ninlet_A = "ghost"\n'))
    r = subprocess.run([sys.executable, "-m", "savage_hutter", "check", str(cfg)], capture_output=True, text=True,
                       env=env)
    assert r.returncode == 2 and r.stderr.count("\n") == 1
    assert r.stderr.startswith("error: order_parameter.inlet_A: got 'ghost'; allowed: \"flux\"")
    assert '"zero_gradient"' in r.stderr and "a number >= 0" in r.stderr
    cfg.write_text(toml.read_text().replace("[order_parameter]\n", '[order_parameter]\ninlet_A = "zero_gradient"\n'))
    r = subprocess.run([sys.executable, "-m", "savage_hutter", "check", str(cfg)], capture_output=True, text=True,
                       env=env)
    assert r.returncode == 2 and r.stderr.startswith("error: order_parameter.inlet_A: got 'zero_gradient'; only used")
