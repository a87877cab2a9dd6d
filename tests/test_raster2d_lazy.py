"""The lazy construction of grids.raster2d.Raster2D (core.geometry2d): the geometry is computed only on a
growing rectangle around the flow, bit-identical to the eager numpy construction it replaced (the numpy bed
metric, padding and face coefficients over the whole grid, kept here as the reference), and never outside
the rectangle."""
import numpy as np
import pytest

from savage_hutter.core import boundary1d as bc
from savage_hutter.core import raster2d as k2d
from savage_hutter.grids.raster2d import Raster2D

NG = k2d.NG
DX = 2.0


def _bed_metrics(z, dx, dy, open_mask, periodic_x=False, periodic_y=False):
    """The eager numpy bed metric of the construction before the lazy geometry (core.raster2d.bed_metrics)."""
    z = np.asarray(z, dtype=float)
    ok = np.asarray(open_mask, dtype=bool)
    ny, nx = z.shape
    zp = np.zeros((ny + 2, nx + 2))
    op = np.zeros((ny + 2, nx + 2), dtype=bool)
    zp[1:-1, 1:-1] = np.where(ok, z, 0.0)
    op[1:-1, 1:-1] = ok
    c = zp[1:-1, 1:-1]
    zw, ze, zs, zn = zp[1:-1, :-2], zp[1:-1, 2:], zp[:-2, 1:-1], zp[2:, 1:-1]
    ow, oe, os_, on = op[1:-1, :-2], op[1:-1, 2:], op[:-2, 1:-1], op[2:, 1:-1]

    def slope(z_minus, z_plus, o_minus, o_plus, h):
        both = o_minus & o_plus
        s = np.zeros_like(c)
        s = np.where(both, (z_plus - z_minus) / (2 * h), s)
        s = np.where(o_plus & ~o_minus, (z_plus - c) / h, s)
        s = np.where(o_minus & ~o_plus, (c - z_minus) / h, s)
        return s, both

    sx, both_x = slope(zw, ze, ow, oe, dx)
    sy, both_y = slope(zs, zn, os_, on, dy)
    hxx = np.where(both_x, ((ze + zw) - 2 * c) / dx ** 2, 0.0)
    hyy = np.where(both_y, ((zn + zs) - 2 * c) / dy ** 2, 0.0)
    corners = op[2:, 2:] & op[:-2, :-2] & op[2:, :-2] & op[:-2, 2:]
    hxy = np.where(corners, ((zp[2:, 2:] + zp[:-2, :-2]) - (zp[2:, :-2] + zp[:-2, 2:])) / (4 * dx * dy), 0.0)
    fields = [sx, sy, hxx, hxy, hyy]
    for arr in fields:
        if periodic_x and nx > 2:
            arr[:, 0] = arr[:, 1]
            arr[:, -1] = arr[:, -2]
        if periodic_y and ny > 2:
            arr[0, :] = arr[1, :]
            arr[-1, :] = arr[-2, :]
        arr[~ok] = 0.0
    cos = 1.0 / np.sqrt(1.0 + (sx ** 2 + sy ** 2))
    return {"sx": sx, "sy": sy, "c": cos, "hxx": hxx, "hxy": hxy, "hyy": hyy}


def _pad_static(values, codes):
    mode_x = "wrap" if codes[0] == bc.BC_PERIODIC else "edge"
    mode_y = "wrap" if codes[2] == bc.BC_PERIODIC else "edge"
    out = np.pad(values, ((0, 0), (NG, NG)), mode=mode_x)
    return np.pad(out, ((NG, NG), (0, 0)), mode=mode_y)


def _face_geometry(geo, par):
    """The static face and cell coefficients as core.raster2d.face_geometry computed them (plain loops over
    the same per-face function)."""
    _, ny, nx = geo.shape
    kg = par[k2d.P_K] * par[k2d.P_G]
    sx, sy, cc, open_ = geo[k2d.GEO_SX], geo[k2d.GEO_SY], geo[k2d.GEO_C], geo[k2d.GEO_OPEN]
    for plane in (k2d.GEO_FXK, k2d.GEO_FXP, k2d.GEO_FYK, k2d.GEO_FYP):
        geo[plane] = 0.0
    geo[k2d.GEO_KX] = (1.0 - cc * cc * sx * sx) * kg * cc * cc
    geo[k2d.GEO_KY] = (1.0 - cc * cc * sy * sy) * kg * cc * cc
    face = k2d._face_coefficients.py_func
    for j in range(ny):
        for i in range(nx):
            if i + 1 < nx:
                geo[k2d.GEO_FXK, j, i], geo[k2d.GEO_FXP, j, i] = face(
                    open_[j, i], open_[j, i + 1], sx[j, i], sy[j, i], sx[j, i + 1], sy[j, i + 1], kg)
            if j + 1 < ny:
                geo[k2d.GEO_FYK, j, i], geo[k2d.GEO_FYP, j, i] = face(
                    open_[j, i], open_[j + 1, i], sy[j, i], sx[j, i], sy[j + 1, i], sx[j + 1, i], kg)


def eager_geometry(run):
    """The geometry planes as the eager construction computed them (numpy over the whole grid)."""
    codes = run.ipar[k2d.I_BCW:k2d.I_BCN + 1]
    cells = _bed_metrics(run.z, run.dx, run.dy, run.open_cells, codes[0] == bc.BC_PERIODIC,
                         codes[2] == bc.BC_PERIODIC)
    geo = np.zeros_like(run.geo)
    for plane, name in ((k2d.GEO_SX, "sx"), (k2d.GEO_SY, "sy"), (k2d.GEO_C, "c"), (k2d.GEO_HXX, "hxx"),
                        (k2d.GEO_HXY, "hxy"), (k2d.GEO_HYY, "hyy")):
        geo[plane] = _pad_static(cells[name], codes)
    geo[k2d.GEO_OPEN] = _pad_static(run.open_cells.astype(float), codes)
    if codes[0] == bc.BC_WALL:
        geo[k2d.GEO_OPEN, :, :NG] = 0.0
    if codes[1] == bc.BC_WALL:
        geo[k2d.GEO_OPEN, :, -NG:] = 0.0
    if codes[2] == bc.BC_WALL:
        geo[k2d.GEO_OPEN, :NG, :] = 0.0
    if codes[3] == bc.BC_WALL:
        geo[k2d.GEO_OPEN, -NG:, :] = 0.0
    _face_geometry(geo, run.par)
    return geo


def dem(ny=100, nx=200):
    """A rough, curved slope falling to +x, with closed blocks and a non-finite cell."""
    rng = np.random.default_rng(7)
    X, Y = np.meshgrid(np.arange(nx) * DX, np.arange(ny) * DX)
    z = -0.45 * X + 4.0 * np.sin(X / 11.0) * np.cos(Y / 9.0) + 0.02 * (Y - 100.0) ** 2 / 10 \
        + 0.05 * rng.standard_normal((ny, nx))
    closed = np.zeros((ny, nx), dtype=bool)
    closed[45:49, 30:33] = True  # an obstacle in the path
    closed[10, 80] = True
    z[50, 20] = np.nan
    return z, closed


def release(shape, j0=44, i0=8, n=10):
    h = np.zeros(shape)
    jj, ii = np.mgrid[0:n, 0:n]
    h[j0:j0 + n, i0:i0 + n] = 1.0 + 0.5 * np.cos(np.pi * (jj - n / 2) / n) * np.cos(np.pi * (ii - n / 2) / n)
    return h


BOUNDARIES = {
    "outflow": None,
    "wall": {"west": "wall", "east": "wall", "south": "wall", "north": "wall"},
    "periodic": {"west": "periodic", "east": "periodic", "south": "periodic", "north": "periodic"},
    "mixed": {"west": "wall", "east": "outflow", "south": "periodic", "north": "periodic"},
}


@pytest.mark.parametrize("name", sorted(BOUNDARIES))
def test_whole_geometry_matches_eager(name):
    z, closed = dem()
    run = Raster2D.from_arrays(z, DX, closed=closed, boundary=BOUNDARIES[name], earth_pressure=0.8)
    run.ensure_geometry()
    ref = eager_geometry(run)
    assert np.array_equal(run.geo, ref)
    assert tuple(run.geo_box) == (0, run.m.shape[0], 0, run.m.shape[1])
    assert run.geo_count[0] == run.m.size  # every cell once


def _run_pair(order, boundary=None, fill=np.nan, **kw):
    z, closed = dem()
    h = release(z.shape)
    lazy = Raster2D.from_arrays(z, DX, thickness=h, closed=closed, order=order, boundary=boundary,
                                friction_law={"law": "coulomb", "delta_deg": 16.0}, _fill_uncomputed=fill, **kw)
    ref = Raster2D.from_arrays(z, DX, thickness=h, closed=closed, order=order, boundary=boundary,
                               friction_law={"law": "coulomb", "delta_deg": 16.0}, **kw)
    ref.ensure_geometry()
    assert np.array_equal(ref.geo, eager_geometry(ref))
    ref.geo[...] = eager_geometry(ref)  # the eagerly computed geometry, over the whole grid
    return lazy, ref


def _same(a, b):
    assert a.time == b.time and a.steps == b.steps
    for name in ("m", "px", "py", "budget", "energy"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    for plane in (k2d.PK_HMAX, k2d.PK_VMAX):
        assert np.array_equal(a.peaks[plane], b.peaks[plane])
    for prop in ("thickness", "velocity_x", "velocity_y", "speed", "h_max", "speed_max", "pressure_max"):
        assert np.array_equal(getattr(a, prop), getattr(b, prop)), prop
    assert np.array_equal(a.arrival_time, b.arrival_time, equal_nan=True)
    assert a.volume() == b.volume() and a.kinetic_energy() == b.kinetic_energy()


def _never_computed_outside(run):
    """The planes outside the geometry-valid rectangle still hold the fill (NaN): never computed nor read
    into the state (which would be NaN too)."""
    v = run.geo_box
    mask = np.ones(run.m.shape, dtype=bool)
    mask[v[0]:v[1], v[2]:v[3]] = False
    assert mask.any(), "the valid rectangle covers the whole grid"
    assert np.all(np.isnan(run.geo[:, mask]))
    nyp, nxp = run.m.shape
    inside = run.geo[:, v[0]:v[1], v[2]:v[3]]
    assert not np.isnan(inside[:k2d.GEO_FXK]).any() and not np.isnan(inside[k2d.GEO_KX:]).any()
    # a face is computed once both its cells are (or it lies past the grid's last row / column)
    fx = inside[[k2d.GEO_FXK, k2d.GEO_FXP]]
    fy = inside[[k2d.GEO_FYK, k2d.GEO_FYP]]
    assert not np.isnan(fx[:, :, :-1]).any() and np.isnan(fx[:, :, -1]).all() != (v[3] == nxp)
    assert not np.isnan(fy[:, :-1, :]).any() and np.isnan(fy[:, -1, :]).all() != (v[1] == nyp)
    assert run.geo_count[0] == (v[1] - v[0]) * (v[3] - v[2])
    assert np.isfinite(run.m).all() and np.isfinite(run.px).all() and np.isfinite(run.py).all()


@pytest.mark.parametrize("order", [1, 2])
def test_lazy_run_bit_identical_to_eager(order):
    lazy, ref = _run_pair(order)
    n0 = int(lazy.geo_count[0])
    assert n0 < lazy.m.size // 4  # the construction computed the release's neighbourhood only
    for t in (1.0, 2.5, 4.0):
        assert lazy.advance(t) == ref.advance(t) == k2d.STATUS_OK
        _same(lazy, ref)
    assert lazy.geo_count[0] > n0  # it grew with the flow ...
    _never_computed_outside(lazy)  # ... and nothing outside it was computed
    assert lazy.thickness[:, 150:].max() == 0.0  # the flow did not reach there
    # the chunking of advance does not change the results, nor do small max_steps
    lazy.CHUNK_STEPS = 3
    for _ in range(5):
        lazy.advance(5.0, 7)
        ref.advance(5.0, 7)
        _same(lazy, ref)
    _never_computed_outside(lazy)
    # whole-grid readers compute the rest on demand, the same values
    assert np.array_equal(lazy.cos_theta, ref.cos_theta)
    assert np.array_equal(lazy.geo, ref.geo)


@pytest.mark.parametrize("name", ["periodic", "mixed", "inflow"])
def test_lazy_edges(name):
    boundary = BOUNDARIES.get(name) or {"west": {"inflow": {"thickness": 0.5, "velocity": 2.0}}}
    lazy, ref = _run_pair(2, boundary)
    for t in (1.5, 3.0):
        assert lazy.advance(t) == ref.advance(t)
        _same(lazy, ref)
    # a box touching a periodic edge spans the whole direction, and so does the geometry; an inflow edge
    # needs the geometry of all its rows (fill_ghosts), not beyond the flow's reach downslope
    v = lazy.geo_box
    if name == "inflow":
        assert v[0] == 0 and v[1] == lazy.m.shape[0] and v[2] == 0 and v[3] < lazy.m.shape[1]
    if v[3] - v[2] < lazy.m.shape[1] or v[1] - v[0] < lazy.m.shape[0]:
        _never_computed_outside(lazy)


def test_full_box_and_set_state():
    lazy, ref = _run_pair(2, full_box=True)
    assert lazy.geo_count[0] == lazy.m.size  # the whole grid is computed every step: all of it is needed
    lazy.advance(0.5)
    ref.advance(0.5)
    _same(lazy, ref)
    z, closed = dem()
    h = release(z.shape, j0=12, i0=100, n=6)
    for run in (lazy, ref):
        run.set_state(h, 0.5 * (h > 0), None)
    _same(lazy, ref)
    lazy.advance(1.0)
    ref.advance(1.0)
    _same(lazy, ref)


def test_set_state_extends_and_arrival_sentinel():
    z, closed = dem()
    run = Raster2D.from_arrays(z, DX, closed=closed, _fill_uncomputed=np.nan)
    assert run.geo_count[0] == 0  # nothing to flow: nothing computed
    assert np.all(np.isnan(run.arrival_time)) and run.thickness.max() == 0.0 and run.kinetic_energy() == 0.0
    h = release(z.shape)
    run.set_state(h)
    ref = Raster2D.from_arrays(z, DX, closed=closed)
    ref.set_state(h)
    ref.geo[...] = eager_geometry(ref)
    _same(run, ref)
    run.advance(1.0)
    ref.advance(1.0)
    _same(run, ref)
    _never_computed_outside(run)
    # arrivals at t = 0 are kept (stored -0.0) when peaks are copied into a run whose rectangle is smaller
    # (as models/erosion_coupled.py rebuilds), and cells outside read as never reached
    fresh = Raster2D.from_arrays(z, DX, closed=closed, thickness=release(z.shape))
    new = Raster2D.from_arrays(z, DX, closed=closed)
    new.peaks[...] = fresh.peaks
    new.set_state(release(z.shape, j0=12, i0=100, n=6))
    new.ensure_geometry()
    assert np.array_equal(new.arrival_time, fresh.arrival_time, equal_nan=True)
    assert np.nanmax(fresh.arrival_time) == 0.0 and np.isnan(fresh.arrival_time).sum() > 0


def test_release_validation():
    z, closed = dem()
    h = release(z.shape)
    h[40, 12] = -1.0
    with pytest.raises(ValueError, match="finite and >= 0"):
        Raster2D.from_arrays(z, DX, thickness=h, closed=closed)
    h[40, 12] = np.nan
    with pytest.raises(ValueError, match="finite and >= 0"):
        Raster2D.from_arrays(z, DX, thickness=h, closed=closed)
    h[40, 12] = 0.0
    h[46, 31] = -5.0  # a closed cell: ignored, as before
    Raster2D.from_arrays(z, DX, thickness=h, closed=closed)


def test_small_release_maps_its_planes_in_small_pages():
    """A release on a small part of a large grid gets its planes in 4 kB pages (`small_pages`): the resident set
    grows by the box's rows, not by the 2 MB huge pages numpy advises for big arrays (170 rows of a 1504-wide plane
    each). Where the kernel backs advised arrays with huge pages (transparent_hugepage 'madvise' or 'always'), the
    first step with them grows the resident set by some 36 planes x 2 MB more; this test fails then (on a kernel
    without huge pages it cannot tell the two apart)."""
    from pathlib import Path

    from savage_hutter.grids.raster2d import SMALL_PAGES_BELOW, small_pages

    assert small_pages(10, 100) and not small_pages(int(SMALL_PAGES_BELOW * 100), 100)

    def rss():
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) * 1024
        pytest.skip("no /proc/self/status")

    law = {"law": "coulomb", "delta_deg": 20.0}
    outflow = {edge: "outflow" for edge in ("west", "east", "south", "north")}
    slope = -np.tan(np.radians(25.0))
    small = np.tile(slope * np.arange(40, dtype=float), (40, 1))
    Raster2D.from_arrays(small, 1.0, thickness=np.where(small < -5.0, 1.0, 0.0), boundary=outflow, order=1,
                         friction_law=law).advance(1e9, 2)  # the kernels compiled or loaded before the count
    n = 1500
    z = np.tile(slope * np.arange(n, dtype=float), (n, 1))
    h = np.zeros((n, n))
    h[700:720, 100:120] = 1.0
    before = rss()
    run = Raster2D.from_arrays(z, 1.0, thickness=h, boundary=outflow, order=1, friction_law=law)
    run.advance(1e9, 1)
    grown = rss() - before
    print(f"resident set grown by {grown / 1e6:.1f} MB")
    # the bed's copy (18 MB) and some 40 rows of 36 planes in small pages (~12 kB a plane row), against a 2 MB
    # huge page in each of the 36 planes (72 MB more) with numpy's advice
    assert grown < 50e6, grown
