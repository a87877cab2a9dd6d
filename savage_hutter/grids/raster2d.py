"""The 2D raster driver: arrays from a DEM (or a landlab RasterModelGrid), stepping through core.raster2d.

`Raster2D.from_arrays(z, dx, ...)` takes the bed elevation z[j, i] (rows south to north, as
landlab's `grid.shape` ordering of nodes), the bed-normal release thickness and optional map-view
velocities, builds the bed metric (lazily, core.geometry2d) and the padded state, and
`advance(t_stop, max_steps)` runs the fused kernel. `Raster2D.from_grid(grid, ...)` reads
`topographic__elevation` and the closed nodes of a RasterModelGrid (one finite-volume cell per node).

Peak fields are kept over every accepted step: h_max, speed_max (the bed-tangent speed |V|, counted
where h exceeds `arrival_threshold`: the speeds of unresolved films at a flow's edge are left out),
pressure_max = rho speed_max^2 (rho = `density`, kg/m^3) and arrival_time (the first time h exceeds
`arrival_threshold`; NaN where it never did). `rest_fraction` stops a run once the kinetic energy has
fallen to that fraction of its peak (negative: never). No file output here.

Cost proportional to the flow, not to the DEM: the state, geometry, work and peak planes are allocated as
lazily mapped zero pages (np.zeros) and written only where the flow can reach so far. The bed geometry
(slopes, cos, Hessian, open flags, the static face coefficients) is computed by core.geometry2d on a
"geometry-valid" rectangle `geo_box` (padded indices) that always holds the computed box plus the cells
the kernels read around it: `advance` runs the core kernel in chunks of at most CHUNK_STEPS steps and
extends the rectangle by HALO cells per step of the chunk before each (the box grows by at most HALO cells
per step), with the same results as one call and as the eager construction (tests/test_raster2d_lazy.py).
Whole-grid readers of the geometry (`cos_theta`, `ensure_geometry()`) compute the rest on demand; outside
`geo_box` the `geo` planes are still zero, so read `geo` directly only after `ensure_geometry()`.
"""
from __future__ import annotations

import math
from contextlib import contextmanager
from dataclasses import dataclass, field

import numba
import numpy as np

from .. import friction
from ..core import boundary1d as bc
from ..core import geometry2d as g2d
from ..core import raster2d as k2d
from ..core.reconstruction import LIMITERS

EDGES = ("west", "east", "south", "north")
# a release whose bounding box (plus the halo) covers less than this fraction of the grid gets its big planes in
# small pages (`_page_size`)
SMALL_PAGES_BELOW = 0.25


def small_pages(release_cells: int, grid_cells: int) -> bool:
    """Whether a run's big planes are mapped in 4 kB pages rather than transparent huge pages: a release whose
    box covers less than SMALL_PAGES_BELOW of the grid. numpy advises the kernel to back arrays of 4 MB or more
    with 2 MB huge pages, so the first write to a plane maps 2 MB (128 rows of a 2004-wide plane) where the box
    needs a few kB; a 50 x 50 release on a 2000 x 2000 DEM touched 218 MB of the planes in 10 s of flow with huge
    pages, 58 MB without, and its advance took 20-30 % less time (BENCHMARKS.md, session 16). A release over most
    of the grid writes every plane anyway, and its first step is faster in huge pages (1000 x 1000 from rest:
    26.9-27.1 against 22.5-23.0 M cell-updates/s)."""
    return release_cells < SMALL_PAGES_BELOW * grid_cells


try:
    from numpy._core import multiarray as _multiarray
except ImportError:  # numpy < 2
    from numpy.core import multiarray as _multiarray
_SET_HUGEPAGE = getattr(_multiarray, "_set_madvise_hugepage", None)  # numpy's private switch; None if it has none


@contextmanager
def _page_size(small: bool):
    """Allocate numpy arrays inside the block without (small) or with numpy's huge-page advice (its process-wide
    setting, restored after; a no-op where this numpy has no such setting)."""
    if _SET_HUGEPAGE is None:
        yield
        return
    previous = _SET_HUGEPAGE(not small)
    try:
        yield
    finally:
        _SET_HUGEPAGE(previous)


def _inflow_series(spec) -> tuple[np.ndarray, int]:
    inflow = spec["inflow"]
    if "flux" in inflow:
        return np.array([[0.0, float(inflow["flux"]), 0.0]]), bc.INFLOW_FLUX
    if "series" in inflow:  # rows (t, h, u)
        return np.asarray(inflow["series"], dtype=float), bc.INFLOW_STATE
    return np.array([[0.0, float(inflow["thickness"]), float(inflow["velocity"])]]), bc.INFLOW_STATE


def boundary_codes(boundary: dict | None):
    """Edge codes, inflow series (4, rows, 3) and modes from {west|east|south|north: spec}."""
    boundary = dict(boundary or {})
    unknown = set(boundary) - set(EDGES)
    if unknown:
        raise ValueError(f"unknown boundary edges {sorted(unknown)}; allowed: {EDGES}")
    codes, series, modes = [], [], []
    for edge in EDGES:
        spec = boundary.get(edge, "outflow")
        if isinstance(spec, dict):
            s, mode = _inflow_series(spec)
            codes.append(bc.BC_INFLOW)
            series.append(s)
            modes.append(mode)
        else:
            if spec not in bc.BOUNDARY_CODES or spec == "inflow":
                raise ValueError(f"boundary {edge}: got {spec!r}; allowed: wall, outflow, periodic or an inflow table")
            codes.append(bc.BOUNDARY_CODES[spec])
            series.append(np.zeros((1, 3)))
            modes.append(0)
    for a, b in ((0, 1), (2, 3)):
        if (codes[a] == bc.BC_PERIODIC) != (codes[b] == bc.BC_PERIODIC):
            raise ValueError(f"periodic must be set on both {EDGES[a]} and {EDGES[b]}")
    rows = max(s.shape[0] for s in series)
    padded = np.zeros((4, rows, 3))
    for e, s in enumerate(series):
        padded[e, :s.shape[0]] = s
        padded[e, s.shape[0]:] = s[-1]
    return np.array(codes, dtype=np.int64), padded, np.array(modes, dtype=np.int64)


@dataclass
class Raster2D:
    """State and parameters of a 2D raster run; arrays are padded with NG ghost cells per side."""

    x: np.ndarray
    y: np.ndarray
    dx: float
    dy: float
    z: np.ndarray
    open_cells: np.ndarray
    m: np.ndarray
    px: np.ndarray
    py: np.ndarray
    geo: np.ndarray
    work: np.ndarray
    peaks: np.ndarray
    box: np.ndarray
    par: np.ndarray
    ipar: np.ndarray
    law: friction.FrictionLaw
    series: np.ndarray
    modes: np.ndarray
    density: float = 1600.0
    time: float = 0.0
    steps: int = 0
    budget: np.ndarray = field(default_factory=lambda: np.zeros(4))
    energy: np.ndarray = field(default_factory=lambda: np.zeros(2))
    speed_rows: np.ndarray = field(default=None)
    row_stats: np.ndarray = field(default=None)
    at_rest: bool = False
    threads: int | None = None
    # the lazy geometry (core.geometry2d): the geometry-valid rectangle [j0, j1, i0, i1] of padded cells, the
    # counts of cells and faces computed so far, and the scalars of the bed metric
    geo_box: np.ndarray = field(default=None)
    geo_count: np.ndarray = field(default=None)
    bed_scalars: np.ndarray = field(default=None)

    # steps per call of the core kernel: the box grows by at most HALO cells per step (the wet cells of a step
    # lie inside the previous box), so the geometry is extended by HALO x CHUNK_STEPS + READ_MARGIN cells
    # around the box before each call (READ_MARGIN: the cells around the box the kernels read, 2, plus spare)
    CHUNK_STEPS = 16
    READ_MARGIN = 4
    SLACK = 16

    @contextmanager
    def _threads(self):
        """Run the parallel kernels on `threads` numba threads (None: numba's default), then restore."""
        if self.threads is None:
            yield
            return
        import numba

        previous = numba.get_num_threads()
        numba.set_num_threads(self.threads)
        try:
            yield
        finally:
            numba.set_num_threads(previous)

    # ---- construction ------------------------------------------------------------------
    @classmethod
    def from_arrays(cls, z, dx, dy=None, thickness=None, velocity_x=None, velocity_y=None, closed=None,
                    boundary=None, friction_law=None, order=2, limiter="minmod", cfl=0.45, dry_thickness=1e-8,
                    source_thickness="updated", shape_factor=1.0, earth_pressure=1.0, curvature=True,
                    curvature_force=False, slope_break="keep_speed",
                    density=1600.0, arrival_threshold=0.01, rest_fraction=-1.0, x0=0.0, y0=0.0,
                    gravity=k2d.G, threads=None, full_box=False, lazy_geometry=True,
                    _fill_uncomputed=None, _pipe_rows=k2d.PIPE_ROWS, _common_paths=True) -> "Raster2D":
        """Build a run from node arrays (shape (rows, cols), rows south to north).

        thickness: bed-normal release thickness (m); velocity_x/_y: map-view components of the
        bed-tangent velocity (m/s); closed: True where a cell is closed (a wall); boundary: per edge
        "wall" | "outflow" | "periodic" | {"inflow": {thickness, velocity} | {flux}}; friction_law: a
        friction.FrictionLaw or a [friction] table (default Coulomb 20 degrees); threads: the number of numba
        threads of the parallel kernels (None: numba's default, NUMBA_NUM_THREADS); full_box: compute the
        whole grid every step instead of the wet bounding box plus a halo (same results, for tests);
        lazy_geometry: compute the bed geometry only where the flow can reach so far (the default; False
        computes it over the whole grid at once, same results); slope_break: "keep_speed" (the default) keeps the
        bed-tangent speed of the momentum that inflowing mass carries into a cell of another slope,
        "map_velocity" carries its map-view velocity unchanged, the earlier default (core/raster2d._turn_inflow).
        _fill_uncomputed: for tests, the value of the
        geometry planes that were never computed (None: the zero pages of np.zeros); _pipe_rows: for tests,
        the rows per chunk of core/raster2d.hold_and_update (at least 4; same results for any value);
        _common_paths: for tests, False sends every cell of the still flags and the update to the general per-cell
        code instead of the branch-free row functions (same results).

        The bed z is copied (unless it is a read-only float array without closed or non-finite cells, which
        is kept by reference), and the state, geometry and peak planes are lazily mapped zero pages: the
        construction writes only the release's bounding box and the geometry around it."""
        threads = check_threads(threads)
        z_in = np.asarray(z, dtype=float)
        if z_in.ndim != 2:
            raise ValueError("z must be a 2D array (rows, cols)")
        ny, nx = z_in.shape
        dy = dx if dy is None else dy
        # no full-size temporaries beyond the bed copy and the open mask (fresh memory is costly to touch)
        closed = np.zeros(z_in.shape, dtype=bool) if closed is None else np.asarray(closed, dtype=bool)
        open_cells = np.empty(z_in.shape, dtype=bool)
        n_open = g2d.open_mask(z_in, closed, open_cells)
        if n_open < z_in.size:
            z = np.where(open_cells, z_in, 0.0)
        elif z_in.flags.writeable or not z_in.flags.c_contiguous:
            z = np.array(z_in, dtype=float, order="C")  # a snapshot: the geometry is computed from it lazily
        else:
            z = z_in  # read-only: nobody can change it under the lazy geometry
        if friction_law is None:
            friction_law = {"law": "coulomb", "delta_deg": 20.0}
        law = friction_law if isinstance(friction_law, friction.FrictionLaw) else friction.build(dict(friction_law))
        if law.table.get("viscosity", False) not in (False, 0, 0.0):
            raise ValueError("viscosity is not implemented in 2D")
        codes, series, modes = boundary_codes(boundary)
        if isinstance(earth_pressure, str):
            raise ValueError("2D takes a constant earth_pressure K (the active/passive switch is 1D only)")
        ng = k2d.NG
        shape = (ny + 2 * ng, nx + 2 * ng)
        par = np.zeros(k2d.PAR_ROWS)
        par[k2d.P_DX] = dx
        par[k2d.P_DY] = dy
        par[k2d.P_CFL] = cfl
        par[k2d.P_DRY] = dry_thickness
        par[k2d.P_LEVEL] = 1.0 if source_thickness == "updated" else 0.0
        par[k2d.P_CHI] = shape_factor
        par[k2d.P_K] = float(earth_pressure)
        par[k2d.P_G] = gravity
        # 0: no curvature; 1: U^T H U in the normal stress of the friction; 2: also in the constraint force
        par[k2d.P_CURV] = (2.0 if curvature_force else 1.0) if curvature else 0.0
        par[k2d.P_ARRIVE] = arrival_threshold
        par[k2d.P_REST] = rest_fraction
        if slope_break not in k2d.SLOPE_BREAKS:
            raise ValueError(f"slope_break: got {slope_break!r}; allowed: " + ", ".join(map(repr, k2d.SLOPE_BREAKS)))
        par[k2d.P_TURN] = float(k2d.SLOPE_BREAKS.index(slope_break))
        ipar = np.zeros(k2d.INT_ROWS, dtype=np.int64)
        ipar[k2d.I_ORDER] = int(order)
        ipar[k2d.I_LIMITER] = LIMITERS[limiter] if isinstance(limiter, str) else int(limiter)
        ipar[k2d.I_LAW] = law.law_id
        ipar[k2d.I_BCW:k2d.I_BCN + 1] = codes
        ipar[k2d.I_FULL_BOX] = 1 if full_box else 0
        if isinstance(_pipe_rows, bool) or not isinstance(_pipe_rows, (int, np.integer)) or _pipe_rows < 4:
            raise ValueError(f"_pipe_rows: got {_pipe_rows!r}; allowed: an integer >= 4")
        ipar[k2d.I_PIPE_ROWS] = _pipe_rows
        if not isinstance(_common_paths, bool):
            raise ValueError(f"_common_paths: got {_common_paths!r}; allowed: True or False")
        ipar[k2d.I_COMMON_PATHS] = 1 if _common_paths else 0
        # the scalars of the bed metric, evaluated as the former eager bed metric did, and K g
        sc = np.zeros(g2d.SCALARS)
        sc[g2d.S_TWO_DX], sc[g2d.S_TWO_DY] = 2 * dx, 2 * dy
        sc[g2d.S_DX], sc[g2d.S_DY] = dx, dy
        sc[g2d.S_DX2], sc[g2d.S_DY2] = dx ** 2, dy ** 2
        sc[g2d.S_FOUR_DXDY] = 4 * dx * dy
        sc[g2d.S_KG] = par[k2d.P_K] * par[k2d.P_G]
        # the release's bounding box
        if thickness is None:
            rj0, rj1, ri0, ri1 = 0, 0, 0, 0
        else:
            h_in = np.asarray(thickness, dtype=float)
            if h_in.shape != z.shape:
                h_in = np.broadcast_to(h_in, z.shape)
            rj0, rj1, ri0, ri1, bad = g2d.nonzero_box(np.ascontiguousarray(h_in), open_cells)
            if bad:
                raise ValueError("thickness must be finite and >= 0")
        # big planes as lazily mapped zero pages: only the cells the flow can reach are ever written; in small
        # pages where the release covers a small part of the grid (`small_pages`), unless the whole grid is
        # written anyway (the eager geometry, or a box that is the whole grid: inflow or periodic edges, full_box)
        halo = 2 * k2d.HALO
        release_cells = (max(rj1 - rj0, 0) + halo) * (max(ri1 - ri0, 0) + halo) if rj1 > rj0 else 0
        whole = (full_box or not lazy_geometry
                 or any(ipar[k2d.I_BCW + e] in (k2d.BC_INFLOW, k2d.BC_PERIODIC) for e in range(4)))
        with _page_size(not whole and small_pages(release_cells, ny * nx)):
            if _fill_uncomputed is None:
                geo = np.zeros((k2d.GEO_ROWS,) + shape)
            else:
                geo = np.full((k2d.GEO_ROWS,) + shape, float(_fill_uncomputed))
            m = np.zeros(shape)
            px = np.zeros(shape)
            py = np.zeros(shape)
            peaks = np.zeros((k2d.PEAK_ROWS,) + shape)
            work = np.zeros((k2d.WORK_ROWS,) + shape)
        run = cls(x=x0 + dx * np.arange(nx), y=y0 + dy * np.arange(ny), dx=float(dx), dy=float(dy), z=z,
                  open_cells=open_cells, m=m, px=px, py=py, geo=geo,
                  work=work, peaks=peaks, box=np.zeros(4, dtype=np.int64),
                  par=par, ipar=ipar, law=law, series=np.ascontiguousarray(series), modes=modes,
                  density=float(density), threads=threads)
        run.geo_box = np.zeros(4, dtype=np.int64)
        run.geo_count = np.zeros(2, dtype=np.int64)
        run.bed_scalars = sc
        run.speed_rows = np.zeros((2, shape[0]))
        run.row_stats = np.zeros((3, shape[0]))
        if not lazy_geometry:
            run.ensure_geometry()
        # the release, written only on its bounding box
        if rj1 > rj0:
            k2d._clip_box(rj0 + ng, rj1 - 1 + ng, ri0 + ng, ri1 - 1 + ng, run.box, ipar, shape[0], shape[1])
        else:
            k2d._clip_box(shape[0], -1, shape[1], -1, run.box, ipar, shape[0], shape[1])
        run._ensure(0, release=(rj0 + ng, rj1 + ng, ri0 + ng, ri1 + ng))
        if rj1 > rj0:
            cell = (slice(rj0, rj1), slice(ri0, ri1))
            pad = (slice(rj0 + ng, rj1 + ng), slice(ri0 + ng, ri1 + ng))
            h0 = np.where(open_cells[cell], h_in[cell], 0.0)
            u0 = np.zeros(h0.shape) if velocity_x is None else \
                np.broadcast_to(np.asarray(velocity_x, float), z.shape)[cell] * (h0 > 0)
            v0 = np.zeros(h0.shape) if velocity_y is None else \
                np.broadcast_to(np.asarray(velocity_y, float), z.shape)[cell] * (h0 > 0)
            cos = geo[k2d.GEO_C][pad]
            m[pad] = h0 / cos
            px[pad] = m[pad] * u0
            py[pad] = m[pad] * v0
            peaks[k2d.PK_HMAX][pad] = h0
            speed0 = np.sqrt(u0 ** 2 + v0 ** 2 + (geo[k2d.GEO_SX][pad] * u0 + geo[k2d.GEO_SY][pad] * v0) ** 2)
            peaks[k2d.PK_VMAX][pad] = np.where(h0 > arrival_threshold, speed0, 0.0)
            # an arrival at t = 0 is stored as -0.0: the lazy sentinel fill (core.geometry2d) leaves it alone
            peaks[k2d.PK_ARRIVAL][pad] = np.where(h0 > arrival_threshold, -0.0, -1.0)
        run.energy[:] = run.kinetic_energy()
        run.energy[1] = run.energy[0]
        return run

    @classmethod
    def from_grid(cls, grid, thickness=None, **kwargs) -> "Raster2D":
        """From a landlab RasterModelGrid: `topographic__elevation` at nodes, closed nodes as walls.

        `thickness` may be a node array or the name of a node field (bed-normal, m)."""
        from landlab import NodeStatus

        shape = grid.shape
        z = np.asarray(grid.at_node["topographic__elevation"], dtype=float).reshape(shape)
        closed = (grid.status_at_node == NodeStatus.CLOSED).reshape(shape)
        if isinstance(thickness, str):
            thickness = grid.at_node[thickness]
        if thickness is not None:
            thickness = np.asarray(thickness, dtype=float).reshape(shape)
        dx, dy = float(grid.dx), float(grid.dy)
        x0, y0 = float(grid.x_of_node[0]), float(grid.y_of_node[0])
        return cls.from_arrays(z, dx, dy, thickness=thickness, closed=closed, x0=x0, y0=y0, **kwargs)

    # ---- lazy geometry -------------------------------------------------------------------------
    def _ensure(self, extra: int, release=None) -> None:
        """Extend the geometry-valid rectangle to hold the box plus extra + READ_MARGIN cells (all rows next to
        an inflow edge west / east, all columns next to one south / north: fill_ghosts reads the edge
        geometry there), and the padded rectangle `release` (j0, j1, i0, i1)."""
        b = self.box
        nyp, nxp = self.m.shape
        need = None
        if b[1] > b[0] and b[3] > b[2]:
            r = int(extra) + self.READ_MARGIN
            need = [int(b[0]) - r, int(b[1]) + r, int(b[2]) - r, int(b[3]) + r]
            codes = self.ipar[k2d.I_BCW:k2d.I_BCN + 1]
            if codes[0] == bc.BC_INFLOW or codes[1] == bc.BC_INFLOW:
                need[0], need[1] = 0, nyp
            if codes[2] == bc.BC_INFLOW or codes[3] == bc.BC_INFLOW:
                need[2], need[3] = 0, nxp
        if release is not None and release[1] > release[0] and release[3] > release[2]:
            rel = [int(v) for v in release]
            need = rel if need is None else [min(need[0], rel[0]), max(need[1], rel[1]), min(need[2], rel[2]),
                                             max(need[3], rel[3])]
        if need is None:
            return
        need = [max(0, need[0]), min(nyp, need[1]), max(0, need[2]), min(nxp, need[3])]
        v = self.geo_box
        if v[0] <= need[0] and need[1] <= v[1] and v[2] <= need[2] and need[3] <= v[3] and v[1] > v[0]:
            return
        slack = self.SLACK
        target = np.array([need[0] - slack, need[1] + slack, need[2] - slack, need[3] + slack], dtype=np.int64)
        g2d.extend_geometry(self.z, self.open_cells, self.geo, self.peaks, self.bed_scalars,
                            self.ipar[k2d.I_BCW:k2d.I_BCN + 1].copy(), self.geo_box, target, self.geo_count)

    def ensure_geometry(self) -> None:
        """Compute the bed geometry over the whole grid (the lazy construction computes it only where the flow
        can reach so far); `cos_theta` and direct readers of `geo` call this."""
        nyp, nxp = self.m.shape
        g2d.extend_geometry(self.z, self.open_cells, self.geo, self.peaks, self.bed_scalars,
                            self.ipar[k2d.I_BCW:k2d.I_BCN + 1].copy(), self.geo_box,
                            np.array([0, nyp, 0, nxp], dtype=np.int64), self.geo_count)

    def _valid_interior(self):
        """(interior slice of the valid rectangle, the same in padded indices), or None when it is empty."""
        ng = k2d.NG
        ny, nx = self.z.shape
        v = self.geo_box
        j0, j1 = max(int(v[0]) - ng, 0), min(int(v[1]) - ng, ny)
        i0, i1 = max(int(v[2]) - ng, 0), min(int(v[3]) - ng, nx)
        if j1 <= j0 or i1 <= i0:
            return None
        return (slice(j0, j1), slice(i0, i1)), (slice(j0 + ng, j1 + ng), slice(i0 + ng, i1 + ng))

    # ---- views ----------------------------------------------------------------------------
    @property
    def interior(self):
        ng = k2d.NG
        return (slice(ng, -ng), slice(ng, -ng))

    @property
    def cos_theta(self) -> np.ndarray:
        """cos(theta) of every cell (computes the geometry of the whole grid on first use)."""
        self.ensure_geometry()
        return self.geo[k2d.GEO_C][self.interior]

    @property
    def thickness(self) -> np.ndarray:
        """Bed-normal thickness h (m)."""
        out = np.zeros(self.z.shape)
        valid = self._valid_interior()
        if valid is not None:  # outside the valid rectangle m = 0
            cell, pad = valid
            out[cell] = self.m[pad] * self.geo[k2d.GEO_C][pad]
        return out

    def _velocity(self, p):
        m = self.m[self.interior]
        p = p[self.interior]
        dry = self.par[k2d.P_DRY]
        with np.errstate(divide="ignore", invalid="ignore"):
            u = np.where(m >= dry, p / np.where(m > 0, m, 1.0), p * m / dry ** 2)
        return np.where(m > 0, u, 0.0)

    @property
    def velocity_x(self) -> np.ndarray:
        """Map-view x component of the bed-tangent velocity (m/s)."""
        return self._velocity(self.px)

    @property
    def velocity_y(self) -> np.ndarray:
        return self._velocity(self.py)

    @property
    def speed(self) -> np.ndarray:
        """Speed along the bed |V| = sqrt(U^T G U) (m/s)."""
        out = np.zeros(self.z.shape)
        valid = self._valid_interior()
        if valid is not None:  # outside the valid rectangle the flow is at rest
            cell, pad = valid
            u, v = self.velocity_x[cell], self.velocity_y[cell]
            sx = self.geo[k2d.GEO_SX][pad]
            sy = self.geo[k2d.GEO_SY][pad]
            out[cell] = np.sqrt(u * u + v * v + (sx * u + sy * v) ** 2)
        return out

    @property
    def h_max(self) -> np.ndarray:
        return self.peaks[k2d.PK_HMAX][self.interior]

    @property
    def speed_max(self) -> np.ndarray:
        return self.peaks[k2d.PK_VMAX][self.interior]

    @property
    def pressure_max(self) -> np.ndarray:
        """Peak of rho |V|^2 over the run (Pa); rho |V|^2 peaks where |V| does."""
        return self.density * self.speed_max ** 2

    @property
    def arrival_time(self) -> np.ndarray:
        """First time h exceeded the arrival threshold (s; NaN where it never did).

        In `peaks`, the arrival plane holds the time (> 0), -0.0 for an arrival at t = 0, and "not yet" as -1
        inside the geometry-valid rectangle and as +0.0 (the untouched zero page) outside it."""
        a = self.peaks[k2d.PK_ARRIVAL][self.interior]
        arrived = (a > 0) | ((a == 0) & np.signbit(a))
        return np.where(arrived, a + 0.0, np.nan)

    def volume(self) -> float:
        """Flowing volume sum h dx dy / cos(theta) (m^3)."""
        return float(np.sum(self.m[self.interior]) * self.dx * self.dy)

    def kinetic_energy(self) -> float:
        """sum 1/2 m |V|^2 dx dy (per unit density, m^5/s^2), over the computed box (which holds every wet
        cell)."""
        b = self.box
        if b[1] <= b[0] or b[3] <= b[2]:
            return 0.0
        box = (slice(int(b[0]), int(b[1])), slice(int(b[2]), int(b[3])))
        m = self.m[box]
        dry = self.par[k2d.P_DRY]
        with np.errstate(divide="ignore", invalid="ignore"):
            ux = np.where(m > 0, np.where(m >= dry, self.px[box] / np.where(m > 0, m, 1.0),
                                          self.px[box] * m / dry ** 2), 0.0)
            uy = np.where(m > 0, np.where(m >= dry, self.py[box] / np.where(m > 0, m, 1.0),
                                          self.py[box] * m / dry ** 2), 0.0)
        sx = self.geo[k2d.GEO_SX][box]
        sy = self.geo[k2d.GEO_SY][box]
        speed = np.sqrt(ux * ux + uy * uy + (sx * ux + sy * uy) ** 2)
        return float(0.5 * np.sum(m * speed ** 2) * self.dx * self.dy)

    def max_stable_dt(self) -> float:
        """The CFL step of the current state (used by the landlab component to report sub-steps)."""
        if self.box[1] <= self.box[0] or self.box[3] <= self.box[2]:
            return math.inf
        self._ensure(0)
        k2d.fill_ghosts(self.m, self.px, self.py, self.geo, self.ipar, self.par, self.series, self.modes, self.time,
                        self.box)
        ipar = self.ipar.copy()
        if ipar[k2d.I_ORDER] == 1:
            ipar[k2d.I_LIMITER] = 0
        spans = np.zeros((k2d.SPAN_ROWS, self.m.shape[0]), dtype=np.int64)
        spans[1::2] = self.m.shape[1]  # whole rows: the box alone decides
        with self._threads():
            smx, smy = k2d.compute_fluxes(self.m, self.px, self.py, self.geo, self.work, self.box, self.par, ipar,
                                          int(self.law.law_id), self.law.params, self.speed_rows, spans)
        rate = smx / self.dx + smy / self.dy
        return self.par[k2d.P_CFL] / rate if rate > 0 else math.inf

    # ---- stepping ---------------------------------------------------------------------------
    def set_state(self, thickness, velocity_x=None, velocity_y=None) -> None:
        """Replace the state (bed-normal thickness and map-view velocities on the node array). Writes the
        whole interior; the geometry is extended over the cells with a thickness."""
        ng = k2d.NG
        h = np.where(self.open_cells, np.asarray(thickness, float).reshape(self.z.shape), 0.0)
        u = np.zeros_like(h) if velocity_x is None else np.asarray(velocity_x, float).reshape(h.shape)
        v = np.zeros_like(h) if velocity_y is None else np.asarray(velocity_y, float).reshape(h.shape)
        j0, j1, i0, i1, _ = g2d.nonzero_box(h, self.open_cells)
        m = np.zeros_like(h)
        if j1 > j0:
            self._ensure(0, release=(j0 + ng, j1 + ng, i0 + ng, i1 + ng))
            cell = (slice(j0, j1), slice(i0, i1))
            m[cell] = h[cell] / self.geo[k2d.GEO_C][j0 + ng:j1 + ng, i0 + ng:i1 + ng]
        self.m[ng:-ng, ng:-ng] = m
        self.px[ng:-ng, ng:-ng] = np.where(h > 0, m * u, 0.0)
        self.py[ng:-ng, ng:-ng] = np.where(h > 0, m * v, 0.0)
        k2d.scan_box(self.m, self.box, self.ipar)

    def advance(self, t_stop: float, max_steps: int = 10 ** 9) -> int:
        """Advance towards t_stop by at most max_steps steps; returns the kernel status.

        The core kernel runs in chunks of at most CHUNK_STEPS steps, the geometry being extended around the
        box before each (the results do not depend on the chunking)."""
        if self.at_rest:
            return k2d.STATUS_AT_REST
        remaining = int(max_steps)
        while True:
            chunk = max(0, min(self.CHUNK_STEPS, remaining))
            self._ensure(k2d.HALO * chunk)
            with self._threads():
                self.ipar[k2d.I_THREADS] = numba.get_num_threads()
                time, steps, status, _ = k2d.advance(
                    self.m, self.px, self.py, self.geo, self.work, self.peaks, self.box, self.par, self.ipar,
                    int(self.law.law_id), self.law.params, self.series, self.modes, float(self.time),
                    float(t_stop), chunk, self.budget, self.energy, self.speed_rows, self.row_stats)
            self.time = time
            self.steps += steps
            remaining -= steps
            if status == k2d.STATUS_STEP_LIMIT and remaining > 0:
                continue
            break
        if status == k2d.STATUS_AT_REST:
            self.at_rest = True
        return status


def check_threads(threads):
    """None (numba's default) or an int in [1, NUMBA_NUM_THREADS]; raises ValueError otherwise."""
    if threads is None:
        return None
    import numba

    if isinstance(threads, bool) or not isinstance(threads, (int, np.integer)):
        raise ValueError(f"threads must be an integer, got {threads!r}")
    limit = numba.config.NUMBA_NUM_THREADS
    if not 1 <= int(threads) <= limit:
        raise ValueError(f"threads must be in [1, {limit}] (NUMBA_NUM_THREADS), got {threads}")
    return int(threads)


def raster_options(cfg) -> dict:
    """The keyword arguments of `Raster2D.from_arrays` / `from_grid` that a validated dimension = 2 config
    sets: the friction law, [model], [numerics] (threads: 0 or absent means numba's default), [material]
    density, [output] arrival_threshold and the boundaries. Shared by `scene_from_config` and the 2D erosion
    scene (models/erosion_coupled.Coupled2D.from_config)."""
    num, model = cfg["numerics"], cfg["model"]
    return dict(friction_law=friction.build(cfg["friction"]), order=num["order"], limiter=num["limiter"],
                cfl=num["cfl"], dry_thickness=num["dry_thickness"], source_thickness=num["source_thickness"],
                shape_factor=model["shape_factor"], earth_pressure=float(model["earth_pressure"]),
                curvature=model["curvature"], curvature_force=model.get("curvature_force", False),
                slope_break=model.get("slope_break", "keep_speed"), density=cfg["material"]["density"],
                arrival_threshold=cfg["output"]["arrival_threshold"], boundary=cfg["boundary"],
                threads=num.get("threads") or None)


def scene_from_config(cfg, threads=None):
    """(Raster2D, Terrain) of a validated dimension = 2 config: the DEM or synthetic scene of [topography]
    and the bed-normal release of [release] (topography package), the friction law, model, numerics,
    boundaries, [material] density, [time] rest_fraction and [output] arrival_threshold. threads: numba
    threads of the kernels (None: `[numerics] threads`, where 0 or absent means numba's default)."""
    import topography

    terrain = topography.terrain_from_table(cfg["topography"], cfg.base_dir)
    thickness = topography.release_from_table(cfg["release"], terrain, cfg.base_dir)
    options = raster_options(cfg)
    if threads is not None:
        options["threads"] = threads
    run = Raster2D.from_grid(terrain.grid, thickness=np.asarray(thickness, dtype=float),
                             rest_fraction=cfg["time"]["rest_fraction"], **options)
    return run, terrain
