"""Run-time dispatch from a law id to the law's kernels.

The solver kernels take the law as an integer and its parameters as a float array, so that one
compiled kernel serves every law (no specialisation per law). Adding a law means adding its module
and one branch in each function here, and registering it in `friction/__init__.py`.
"""
from __future__ import annotations

from numba import njit

from ..core.jit_options import NO_NRT
from . import coulomb, mu_i, order_parameter, pouliquen, voellmy

COULOMB = 0
POULIQUEN = 1
VOELLMY = 2
MU_I = 3
# per-cell state A (core/chute1d.py writes the cell's mu_b into params[0] before each call; 1D only)
ORDER_PARAMETER = 4


@njit(inline="always", cache=True, error_model="numpy")
def basal_stress(law, params, thickness, speed, g_normal):
    """tau_b / rho (m^2/s^2) of moving material, always >= 0 and opposed to the velocity.

    Coulomb is inlined at the call site; the other laws go through one compiled function
    (`_basal_stress_of_law`), so that a kernel with many call sites does not compile every law's code at each
    of them (the results are the same either way)."""
    if law == COULOMB:
        return coulomb.basal_stress(params, thickness, speed, g_normal)
    return _basal_stress_of_law(law, params, thickness, speed, g_normal)


@njit(inline="always", cache=True, error_model="numpy")
def static_stress(law, params, thickness, g_normal):
    """Largest tau / rho (m^2/s^2) the bed can hold at rest (the static threshold); Coulomb inlined, the other
    laws through `_static_stress_of_law` (see `basal_stress`)."""
    if law == COULOMB:
        return coulomb.static_stress(params, thickness, g_normal)
    return _static_stress_of_law(law, params, thickness, g_normal)


@njit(**NO_NRT)
def _basal_stress_of_law(law, params, thickness, speed, g_normal):
    """`basal_stress` of any law."""
    if law == POULIQUEN:
        return pouliquen.basal_stress(params, thickness, speed, g_normal)
    if law == VOELLMY:
        return voellmy.basal_stress(params, thickness, speed, g_normal)
    if law == MU_I:
        return mu_i.basal_stress(params, thickness, speed, g_normal)
    if law == ORDER_PARAMETER:
        return order_parameter.basal_stress(params, thickness, speed, g_normal)
    return coulomb.basal_stress(params, thickness, speed, g_normal)


@njit(**NO_NRT)
def _static_stress_of_law(law, params, thickness, g_normal):
    """`static_stress` of any law."""
    if law == POULIQUEN:
        return pouliquen.static_stress(params, thickness, g_normal)
    if law == VOELLMY:
        return voellmy.static_stress(params, thickness, g_normal)
    if law == MU_I:
        return mu_i.static_stress(params, thickness, g_normal)
    if law == ORDER_PARAMETER:
        return order_parameter.static_stress(params, thickness, g_normal)
    return coulomb.static_stress(params, thickness, g_normal)
