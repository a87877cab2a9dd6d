"""Shared helpers for the tests: build a 1D chute from a small config dict; the 2D kernels compiled in the
background while the tests without them run (below)."""
from __future__ import annotations

import copy
import subprocess
import sys
from pathlib import Path

import pytest

from savage_hutter.config import load_config
from savage_hutter.grids.chute1d import Chute

BASE = {
    "domain": {"x_min": -60.0, "x_max": 80.0, "cells": 560, "slope_deg": 30.0},
    "initial": {"shape": "box", "x_start": -1000.0, "x_end": 0.0, "thickness": 1.0},
    "friction": {"law": "coulomb", "delta_deg": 20.0},
    "numerics": {"order": 2},
    "time": {"t_end": 5.0},
}


def merged(base: dict, **sections) -> dict:
    cfg = copy.deepcopy(base)
    for name, table in sections.items():
        if table is None:
            cfg.pop(name, None)
        elif name in ("initial", "friction"):
            cfg[name] = dict(table)
        else:
            cfg.setdefault(name, {}).update(table)
    return cfg


def make_chute(base: dict = BASE, **sections) -> Chute:
    return Chute.from_config(load_config(merged(base, **sections)))


@pytest.fixture
def chute_factory():
    return make_chute


# ------------------------------------------------------------------------------------------------------------
# The 2D kernels compile in the background while the tests without them run (issue 8: CI compiles every numba
# kernel cold, and the 2D kernels take 2-3 minutes of one core). When a session collects tests of both kinds,
# the files below (which run no 2D kernel) go first, and a background process compiles the kernels of a 2D
# Saint-Venant run at orders 1 and 2 into the numba cache meanwhile; the first test of any other file waits
# for it. Results do not depend on this: a kernel the process has not cached yet is compiled by the test that
# needs it, as without it.
NO_2D_KERNELS = {"test_config.py", "test_core_cap.py", "test_core_conservation.py", "test_core_curved.py",
                 "test_core_dam_break.py", "test_core_rest.py", "test_dispersion.py", "test_friction_laws.py",
                 "test_friction_order_parameter.py", "test_inputs.py", "test_stability.py", "test_viscosity.py",
                 "test_core_paths.py"}
COMPILE_2D = """
import numpy as np
from savage_hutter.grids.raster2d import Raster2D
x = np.arange(30) - 14.5
X, Y = np.meshgrid(x, x)
for order in (1, 2):
    run = Raster2D.from_arrays(-0.5 * X, 1.0, thickness=np.where(X ** 2 + Y ** 2 < 25, 1.0, 0.0),
                               boundary={e: "outflow" for e in ("west", "east", "south", "north")}, order=order,
                               limiter="minmod", friction_law={"law": "coulomb", "delta_deg": 20.0})
    run.advance(1e9, 3)
"""
_compile_2d = None


def _needs_2d(item) -> bool:
    return Path(str(item.fspath)).name not in NO_2D_KERNELS


def pytest_collection_modifyitems(session, config, items):
    global _compile_2d
    if not any(_needs_2d(item) for item in items) or all(_needs_2d(item) for item in items):
        return
    items.sort(key=_needs_2d)  # (stable: the order within each kind is kept)
    _compile_2d = subprocess.Popen([sys.executable, "-c", COMPILE_2D], cwd=str(config.rootpath),
                                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def pytest_runtest_setup(item):
    global _compile_2d
    if _compile_2d is not None and _needs_2d(item):
        try:
            _compile_2d.wait(timeout=900)
        except subprocess.TimeoutExpired:
            _compile_2d.kill()
            _compile_2d.wait()
        _compile_2d = None


def pytest_unconfigure(config):
    if _compile_2d is not None and _compile_2d.poll() is None:
        _compile_2d.kill()
        _compile_2d.wait()
