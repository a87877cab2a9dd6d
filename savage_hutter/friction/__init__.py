"""Basal friction laws: one module per law, and this registry.

Each law module defines `NAME`, its config `SCHEMA`, `pack(table) -> params`,
`static_coefficient(table, h)` and the numba kernels `basal_stress(params, h, speed, g_n)` and
`static_stress(params, h, g_n)` (both tau/rho in m^2/s^2). Optionally it defines `resolve(table, path)`
(presets, defaults and cross-key checks; returns the effective table) and `viscosity_formula(table, theta)`
(the Gray-Edwards nu(theta), which enables `viscosity = true`). `dispatch.py` maps the integer law id to the
kernels at run time. The laws and their keys are documented in docs/friction.md.

Every law takes the key `viscosity`: false (default; no viscous term), a number nu >= 0 in m^1.5/s, or, for
laws with a `viscosity_formula` (pouliquen, mu_i), true. The solver adds (nu h^(3/2) u_x)_x to the momentum
equation (core/chute1d.py, implicit).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import coulomb, dispatch, mu_i, order_parameter, pouliquen, voellmy
from ..schema import ConfigError, Key, validate_table


@dataclass(frozen=True)
class FrictionLaw:
    """A configured friction law: its name, kernel id, packed parameters and validated table."""

    name: str
    law_id: int
    params: np.ndarray
    table: dict

    @property
    def module(self):
        return LAWS[self.name][1]

    def static_coefficient(self, thickness: float) -> float:
        return self.module.static_coefficient(self.table, thickness)

    def viscosity_coefficients(self, theta_rad) -> np.ndarray:
        """nu (m^1.5/s) at the given bed angles (radians): 0 when viscosity = false."""
        theta = np.asarray(theta_rad, dtype=float)
        value = self.table.get("viscosity", False)
        if value is True:
            return np.asarray(self.module.viscosity_formula(self.table, theta), dtype=float) * np.ones_like(theta)
        if value is False:
            return np.zeros_like(theta)
        return np.full_like(theta, float(value))


# name -> (law id, module)
LAWS = {
    coulomb.NAME: (dispatch.COULOMB, coulomb),
    pouliquen.NAME: (dispatch.POULIQUEN, pouliquen),
    voellmy.NAME: (dispatch.VOELLMY, voellmy),
    mu_i.NAME: (dispatch.MU_I, mu_i),
    order_parameter.NAME: (dispatch.ORDER_PARAMETER, order_parameter),
}


def _viscosity_check(value):
    if value is True or value is False:
        return None
    return None if value >= 0 else "must be false, true or a number nu >= 0 (m^1.5/s)"


COMMON_SCHEMA = {
    "law": Key(str, doc="friction law", choices=tuple(LAWS)),
    "viscosity": Key((bool, float), False, "depth-averaged viscosity: false, true (Gray-Edwards formula) "
                     "or nu in m^1.5/s", check=_viscosity_check),
}


def build(table: dict, path: str = "friction") -> FrictionLaw:
    """Validate a [friction] table and return the configured law."""
    if not isinstance(table, dict):
        raise ConfigError(path, "must be a table")
    name = table.get("law")
    if name is None:
        raise ConfigError(f"{path}.law", "missing; allowed: " + ", ".join(f'"{n}"' for n in LAWS))
    if not isinstance(name, str) or name not in LAWS:
        raise ConfigError(f"{path}.law", f"got {name!r}; allowed: " + ", ".join(f'"{n}"' for n in LAWS))
    law_id, module = LAWS[name]
    schema = dict(COMMON_SCHEMA)
    schema.update(module.SCHEMA)
    checked = validate_table(path, table, schema)
    if hasattr(module, "resolve"):
        checked = module.resolve(checked, path)
    if checked["viscosity"] is True and not hasattr(module, "viscosity_formula"):
        with_formula = ", ".join(f'"{n}"' for n, (_, m) in LAWS.items() if hasattr(m, "viscosity_formula"))
        raise ConfigError(f"{path}.viscosity", f"true needs a law with the Gray-Edwards formula ({with_formula}); "
                          f'law = "{name}" takes false or a number nu in m^1.5/s')
    return FrictionLaw(name, law_id, np.ascontiguousarray(module.pack(checked), dtype=np.float64), checked)
