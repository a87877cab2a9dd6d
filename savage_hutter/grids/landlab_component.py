"""A landlab component for granular flow on a RasterModelGrid: a thin adapter over core.raster2d.

Every grid node is one finite-volume cell (spacing dx, dy); closed nodes are walls. The component keeps
a `grids.raster2d.Raster2D` (the same driver and kernels the command line uses), copies the grid's
fields into it when they changed since the last step, sub-cycles at the CFL limit up to dt, and writes
the fields back.
"""
from __future__ import annotations

import numpy as np
from landlab import Component

from .raster2d import Raster2D


class SavageHutterFlow(Component):
    """Depth-averaged (Savage-Hutter) granular flow over the grid's topography.

    The thickness is normal to the bed and the velocities are the map-view components of the
    bed-tangent velocity (see savage_hutter.core.raster2d for the equations). `run_one_step(dt)`
    advances by dt, in as many CFL-limited sub-steps as it needs.

    Parameters
    ----------
    grid : RasterModelGrid
    friction : dict
        A [friction] table, e.g. {"law": "coulomb", "delta_deg": 20.0} (the default).
    order, limiter, cfl : numerics (2, "minmod", 0.45).
    boundary : dict
        Per edge ("west", "east", "south", "north"): "wall", "outflow" (default) or "periodic".
        Closed nodes are always walls.
    density : float
        Bulk density (kg/m^3) for the peak pressure rho |V|^2.
    **options
        Further keywords of Raster2D.from_arrays (shape_factor, earth_pressure, curvature,
        curvature_force, slope_break, dry_thickness, source_thickness, arrival_threshold).

    Examples
    --------
    >>> import numpy as np
    >>> from landlab import RasterModelGrid
    >>> from savage_hutter.grids.landlab_component import SavageHutterFlow
    >>> grid = RasterModelGrid((20, 40), xy_spacing=1.0)
    >>> z = grid.add_field("topographic__elevation", -0.6 * grid.x_of_node, at="node")
    >>> h = grid.add_zeros("granular__thickness", at="node")
    >>> h[np.hypot(grid.x_of_node - 8.0, grid.y_of_node - 9.5) < 4.0] = 1.0
    >>> walls = dict.fromkeys(("west", "east", "south", "north"), "wall")
    >>> flow = SavageHutterFlow(grid, friction={"law": "coulomb", "delta_deg": 20.0}, boundary=walls)
    >>> volume = flow.volume
    >>> for _ in range(4):
    ...     flow.run_one_step(0.5)
    >>> sorted(name for name in grid.at_node if name.startswith("granular__"))
    ['granular__speed_max', 'granular__thickness', 'granular__thickness_max', 'granular__velocity_x', 'granular__velocity_y']
    >>> bool(grid.at_node["granular__velocity_x"].max() > 1.0)
    True
    >>> bool(abs(flow.volume - volume) < 1e-12 * volume), flow.time
    (True, 2.0)
    """

    _name = "SavageHutterFlow"
    _unit_agnostic = False
    _cite_as = ""
    _info = {
        "topographic__elevation": {
            "dtype": float, "intent": "in", "optional": False, "units": "m", "mapping": "node",
            "doc": "Land surface topographic elevation (the bed under the flow)",
        },
        "granular__thickness": {
            "dtype": float, "intent": "inout", "optional": False, "units": "m", "mapping": "node",
            "doc": "Thickness of the granular layer measured normal to the bed",
        },
        "granular__velocity_x": {
            "dtype": float, "intent": "out", "optional": False, "units": "m/s", "mapping": "node",
            "doc": "x component (map view) of the depth-averaged bed-tangent velocity",
        },
        "granular__velocity_y": {
            "dtype": float, "intent": "out", "optional": False, "units": "m/s", "mapping": "node",
            "doc": "y component (map view) of the depth-averaged bed-tangent velocity",
        },
        "granular__thickness_max": {
            "dtype": float, "intent": "out", "optional": False, "units": "m", "mapping": "node",
            "doc": "Largest bed-normal thickness since the component was created",
        },
        "granular__speed_max": {
            "dtype": float, "intent": "out", "optional": False, "units": "m/s", "mapping": "node",
            "doc": "Largest speed along the bed since the component was created",
        },
    }

    def __init__(self, grid, friction=None, order=2, limiter="minmod", cfl=0.45, boundary=None,
                 density=1600.0, **options):
        super().__init__(grid)
        self.initialize_output_fields()
        self._solver = Raster2D.from_grid(grid, thickness="granular__thickness",
                                          friction_law=friction or {"law": "coulomb", "delta_deg": 20.0},
                                          order=order, limiter=limiter, cfl=cfl, boundary=boundary,
                                          density=density, **options)
        self._written = None
        self._write_fields()

    # ---- state --------------------------------------------------------------------------------
    @property
    def solver(self) -> Raster2D:
        """The underlying Raster2D run (state, peaks, budget)."""
        return self._solver

    @property
    def time(self) -> float:
        return self._solver.time

    @property
    def volume(self) -> float:
        """Flowing volume sum h dx dy / cos(theta) (m^3)."""
        return self._solver.volume()

    def _fields(self):
        at = self._grid.at_node
        return at["granular__thickness"], at["granular__velocity_x"], at["granular__velocity_y"]

    def _write_fields(self):
        s = self._solver
        h, u, v = self._fields()
        h[:] = s.thickness.ravel()
        u[:] = s.velocity_x.ravel()
        v[:] = s.velocity_y.ravel()
        self._grid.at_node["granular__thickness_max"][:] = s.h_max.ravel()
        self._grid.at_node["granular__speed_max"][:] = s.speed_max.ravel()
        self._written = tuple(f.copy() for f in (h, u, v))

    def _read_fields(self):
        """Push user edits of the fields into the solver (untouched fields are not round-tripped)."""
        fields = self._fields()
        if self._written is not None and all(np.array_equal(a, b) for a, b in zip(fields, self._written)):
            return
        h, u, v = fields
        self._solver.set_state(h, u, v)
        self._solver.at_rest = False

    def run_one_step(self, dt):
        """Advance the flow by dt (s), sub-cycling at the CFL limit."""
        if dt < 0:
            raise ValueError("dt must be >= 0")
        self._read_fields()
        status = self._solver.advance(self._solver.time + float(dt))
        if status not in (0,):
            raise RuntimeError(f"SavageHutterFlow: the solver stopped with status {status} at t = {self.time:g} s")
        self._write_fields()
