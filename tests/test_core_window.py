"""The 1D step computes only the window around the wet cells (core/chute1d._window; issue 8, dry cells cost
nothing), and that window gives the bits of the whole chute."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from conftest import make_chute
from savage_hutter.core import chute1d as kernels
from savage_hutter.core.boundary1d import NG


def _run_both(make, max_steps, t_stop=1e9):
    """The same chute stepped with the window and with every cell: (windowed, every cell, statuses)."""
    windowed, every = make(), make()
    kernels.set_every_cell(every.work, True)
    statuses = (windowed.advance(t_stop, max_steps), every.advance(t_stop, max_steps))
    return windowed, every, statuses


def _assert_same_bits(a, b):
    for name in ("h", "q", "h_max", "speed_max", "budget"):
        x, y = getattr(a, name), getattr(b, name)
        assert np.array_equal(x, y), name
        assert np.array_equal(np.signbit(x), np.signbit(y)), name
    assert a.time == b.time and a.steps == b.steps


boxes = st.lists(st.tuples(st.integers(0, 159), st.integers(1, 12), st.floats(1e-6, 3.0), st.floats(-8.0, 8.0)),
                 min_size=1, max_size=3)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(boxes=boxes, order=st.sampled_from([1, 2]), theta=st.floats(-40.0, 40.0), delta=st.floats(5.0, 40.0),
       left=st.sampled_from(["wall", "outflow"]), right=st.sampled_from(["wall", "outflow"]),
       bed=st.sampled_from([0.0, 0.3]), chunks=st.sampled_from([1, 7]))
def test_window_gives_the_bits_of_every_cell(boxes, order, theta, delta, left, right, bed, chunks):
    """Releases anywhere on a 160-cell chute (at its edges too), moving or at rest, walls and outflow edges, a bed
    bump, both orders, in one call or in chunks of 7 steps: state, peaks, budgets, time and step count bit for
    bit equal to the run that computes every cell."""
    cells = 160

    def make():
        chute = make_chute(domain={"x_min": 0.0, "x_max": cells * 0.1, "cells": cells, "slope_deg": theta,
                                   **({"bed_offset": {"shape": "bump", "center": 8.0, "width": 1.0,
                                                      "amplitude": bed}} if bed else {})},
                           initial={"shape": "box", "x_start": 0.0, "x_end": 0.1, "thickness": 1.0},
                           friction={"law": "coulomb", "delta_deg": delta}, numerics={"order": order},
                           boundary={"left": left, "right": right})
        chute.h[:] = 0.0
        chute.q[:] = 0.0
        for start, width, h, u in boxes:
            cells_ = slice(NG + start, NG + min(start + width, cells))
            chute.h[cells_] = h
            chute.q[cells_] = h * u
        chute.h_max[:] = chute.h
        chute.speed_max[:] = 0.0
        return chute

    windowed, every = make(), make()
    kernels.set_every_cell(every.work, True)
    for _ in range(120 // chunks):
        status = windowed.advance(1e9, chunks)
        assert every.advance(1e9, chunks) == status
        _assert_same_bits(windowed, every)
        if status != kernels.STATUS_STEP_LIMIT:
            break


@pytest.mark.parametrize("side", ["left", "right"])
@pytest.mark.parametrize("order", [1, 2])
def test_window_reaches_an_inflow_edge_before_its_inflow_starts(tmp_path, side, order):
    """An inflow series that is zero for the first 2 s, into a chute dry but for a small box in its middle: the
    window holds the inflow edge from the start (the ghosts of the second stage are those of t + dt), and the run
    gives the bits of every cell's."""
    series = tmp_path / "ramp.csv"
    series.write_text("t,q\n0,0\n2,0\n2.5,0.5\n6,0.5\n6.5,0\n10,0\n")
    boundary = {"left": "outflow", "right": "outflow", side: {"inflow": {"file": str(series)}}}

    def make():
        return make_chute(domain={"x_min": 0.0, "x_max": 40.0, "cells": 400, "slope_deg": 25.0},
                          initial={"shape": "box", "x_start": 19.0, "x_end": 21.0, "thickness": 0.5},
                          friction={"law": "coulomb", "delta_deg": 20.0}, numerics={"order": order},
                          boundary=boundary)

    windowed, every, statuses = _run_both(make, 10**6, t_stop=8.0)
    assert statuses == (kernels.STATUS_OK, kernels.STATUS_OK)
    assert windowed.budget[0 if side == "left" else 1] != 0.0  # mass crossed the inflow edge
    _assert_same_bits(windowed, every)


def test_window_is_the_wet_cells_and_a_halo():
    """The cells a step computes: the wet ones and WINDOW_HALO on each side, the whole interior near an edge, at an
    inflow edge, with periodic edges and the like (full), and 2 NG cells at the left when nothing is wet."""
    n = 1000 + 2 * NG
    halo = kernels.WINDOW_HALO
    assert kernels._window(500, 510, n, False, False, False) == (500 - halo, 511 + halo)
    assert kernels._window(3 * NG + halo - 1, 510, n, False, False, False) == (NG, 511 + halo)
    assert kernels._window(500, 510, n, False, True, False) == (NG, 511 + halo)
    assert kernels._window(500, 510, n, False, False, True) == (500 - halo, n - NG)
    assert kernels._window(500, 510, n, True, False, False) == (NG, n - NG)
    assert kernels._window(-1, -1, n, False, False, False) == (NG, 3 * NG)
    assert kernels._wet_extent(np.zeros(n), np.zeros(n), NG, n - NG) == (-1, -1)
    h = np.zeros(n)
    q = np.zeros(n)
    h[40] = 1e-300
    q[70] = -0.5  # a momentum without mass counts as wet
    assert kernels._wet_extent(h, q, NG, n - NG) == (40, 70)
