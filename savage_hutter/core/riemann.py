"""Approximate Riemann solvers for the depth-averaged granular equations.

A flux here is a pure function of the left and right states that returns the numerical flux
and the largest wave speed, in the manner of clawpack's Riemann solvers.  The system is

    h_t + (h u)_x = 0
    (h u)_t + (chi h u^2 + 1/2 k h^2)_x = ...,     k = K g cos(theta)

with the characteristic speeds  chi u +- a,  a = sqrt(chi (chi - 1) u^2 + k h)  (physics.md, section 1).

HLL (Harten, Lax & van Leer 1983) with the wave-speed estimates of Davis (1988) and, next to a dry
state, the exact dry-front speed u -+ 2a of the Ritter rarefaction (Toro 2001, "Shock-capturing methods for
free-surface shallow flows", section 10.6).  With these speeds the first-order update is positive under
CFL <= 1/2 (Audusse et al. 2004, SIAM J. Sci. Comput. 25:2050).
"""
from __future__ import annotations

import math

from numba import njit


@njit(inline="always", cache=True, error_model="numpy")
def hll_wave_speeds(h_left, u_left, h_right, u_right, pressure_coef, chi):
    """(s_left, s_right): the Davis estimates of HLL's slowest and fastest waves, or the exact dry-front speeds
    u -+ 2a where one side is dry (h <= 0); a = sqrt(chi (chi - 1) u^2 + k h) (module docstring)."""
    a_left = math.sqrt(max(chi * (chi - 1.0) * u_left * u_left + pressure_coef * h_left, 0.0))
    a_right = math.sqrt(max(chi * (chi - 1.0) * u_right * u_right + pressure_coef * h_right, 0.0))
    if h_left <= 0.0:
        return chi * u_right - 2.0 * a_right, chi * u_right + a_right
    if h_right <= 0.0:
        return chi * u_left - a_left, chi * u_left + 2.0 * a_left
    return min(chi * u_left - a_left, chi * u_right - a_right), max(chi * u_left + a_left, chi * u_right + a_right)


@njit(inline="always", cache=True, error_model="numpy")
def hll_flux(h_left, u_left, h_right, u_right, pressure_coef, shape_factor):
    """HLL flux of (h, h u) between two states.

    Parameters are the bed-normal thickness h (m) and the velocity u (m/s) on each side,
    pressure_coef = K g cos(theta) (m/s^2) and the momentum shape factor chi.

    Returns (flux_mass, flux_momentum, max_wave_speed).
    """
    if h_left <= 0.0 and h_right <= 0.0:
        return 0.0, 0.0, 0.0
    chi = shape_factor
    s_left, s_right = hll_wave_speeds(h_left, u_left, h_right, u_right, pressure_coef, chi)
    q_left = h_left * u_left
    q_right = h_right * u_right
    f_left = chi * q_left * u_left + 0.5 * pressure_coef * h_left * h_left
    f_right = chi * q_right * u_right + 0.5 * pressure_coef * h_right * h_right
    speed = max(abs(s_left), abs(s_right))
    if s_left >= 0.0:
        return q_left, f_left, speed
    if s_right <= 0.0:
        return q_right, f_right, speed
    inv = 1.0 / (s_right - s_left)
    flux_mass = (s_right * q_left - s_left * q_right + s_left * s_right * (h_right - h_left)) * inv
    flux_momentum = (s_right * f_left - s_left * f_right + s_left * s_right * (q_right - q_left)) * inv
    return flux_mass, flux_momentum, speed


@njit(inline="always", cache=True, error_model="numpy")
def hll_flux_of_speeds(h_left, u_left, h_right, u_right, pressure_coef, chi, s_left, s_right):
    """`hll_flux` given its wave speeds (s_left, s_right) = `hll_wave_speeds(...)`, written without branches:
    every case is evaluated and the one hll_flux's branches take is selected, with the same arithmetic, so the
    result is bit for bit hll_flux's (the values of the cases not taken, divisions by zero included, are
    discarded). A loop of it over faces vectorises (SIMD). Returns (flux_mass, flux_momentum, max_wave_speed)."""
    q_left = h_left * u_left
    q_right = h_right * u_right
    f_left = chi * q_left * u_left + 0.5 * pressure_coef * h_left * h_left
    f_right = chi * q_right * u_right + 0.5 * pressure_coef * h_right * h_right
    speed = max(abs(s_left), abs(s_right))
    inv = 1.0 / (s_right - s_left)
    fm_star = (s_right * q_left - s_left * q_right + s_left * s_right * (h_right - h_left)) * inv
    fn_star = (s_right * f_left - s_left * f_right + s_left * s_right * (q_right - q_left)) * inv
    fm = q_left if s_left >= 0.0 else (q_right if s_right <= 0.0 else fm_star)
    fn = f_left if s_left >= 0.0 else (f_right if s_right <= 0.0 else fn_star)
    if h_left <= 0.0 and h_right <= 0.0:
        fm = 0.0
        fn = 0.0
        speed = 0.0
    return fm, fn, speed


@njit(inline="always", cache=True, error_model="numpy")
def largest_speed(values, a, b):
    """The largest of 0 and values[a..b-1], NaN ignored, bit for bit what the sequential `v = max(v, values[k])` from
    v = 0 gives (max(v, x) keeps v unless x > v; the values are >= +0 wave speeds, whose largest is one value
    whichever order finds it), with four independent maxima: the sequential one waits for each compare, and a
    reduction inside a loop of fluxes stops that loop from vectorising."""
    m0 = 0.0
    m1 = 0.0
    m2 = 0.0
    m3 = 0.0
    a4 = a + ((b - a) // 4) * 4 if b > a else a
    for k in range(a, a4, 4):
        m0 = max(m0, values[k])
        m1 = max(m1, values[k + 1])
        m2 = max(m2, values[k + 2])
        m3 = max(m3, values[k + 3])
    for k in range(a4, b):
        m0 = max(m0, values[k])
    return max(max(m0, m1), max(m2, m3))
