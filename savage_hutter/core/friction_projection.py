"""Implicit friction step: exact stopping, no creep and no reversal, for any friction law.

Over a (sub)step of length tau the momentum per unit width obeys

    q_new = q_tilde - tau * tau_b(h, |q_new| / h_state) * sign(q_new)

where q_tilde holds the momentum plus all driving terms of the step (flux divergence, gravity and bed
slope, evaluated with the same updated thickness, physics.md section 1) and tau_b = basal stress / rho.
Friction never reverses the motion, so sign(q_new) = sign(q_tilde) and |q_new| = s solves

    s + tau * tau_b(h, s / h_state) = |q_tilde|,    0 <= s <= |q_tilde|.

If |q_tilde| <= tau * tau_b(h, 0) the material stops: s = 0 (the Coulomb projection of Bouchut 2004,
"Nonlinear stability of finite volume methods for hyperbolic conservation laws", and
Mangeney-Castelnau et al. 2003, JGR 108(B11):2527). For material that was at rest at the start of the
step the threshold is the law's static stress instead. Material that was moving stops only if no root
0 < s <= |q_tilde| exists: with a speed-weakening law the residual can be >= 0 at s = 0 and still change
sign above it, and then the motion continues (the root found is the upper one, bracketed by probing
s = |q_tilde| 2^-k downwards). For laws whose stress does not fall with speed this changes nothing.
The root is found by the Illinois variant of regula falsi, which is exact in one iteration for laws
(such as Coulomb) whose stress does not depend on the speed.
"""
from __future__ import annotations

from numba import njit

from ..friction.dispatch import basal_stress, static_stress


@njit(cache=True, error_model="numpy")
def project_momentum(law, params, q_tilde, tau, h_force, h_state, g_normal, was_at_rest):
    """Momentum after the implicit friction step (see module docstring). Not inlined: one compiled root finder
    serves every call site (the 2D kernel calls it only for laws other than Coulomb)."""
    if q_tilde == 0.0:
        return 0.0
    if h_force <= 0.0:
        return q_tilde  # no mass in this stage, so no friction force; the caller zeroes q where h = 0
    target = abs(q_tilde)
    if was_at_rest:
        if target <= tau * static_stress(law, params, h_force, g_normal):
            return 0.0
    f_low = tau * basal_stress(law, params, h_force, 0.0, g_normal) - target
    inv_h = 1.0 / h_state if h_state > 0.0 else 0.0
    low = 0.0
    if f_low >= 0.0:
        if was_at_rest:
            return 0.0
        # Moving material keeps moving if some 0 < s <= |q_tilde| solves the equation. With a speed-weakening
        # law (the intermediate regime of Pouliquen-Forterre, whose mu rises to mu_start only as Fr -> 0) the
        # residual can be >= 0 at s = 0 and negative above it; stopping there would stop a decelerating flow
        # an O(dt) too early. Probe s = |q_tilde| 2^-k from the top for a sign change.
        s_probe = target
        found = False
        for _ in range(60):
            s_probe *= 0.5
            f_probe = s_probe + tau * basal_stress(law, params, h_force, s_probe * inv_h, g_normal) - target
            if f_probe < 0.0:
                found = True
                break
        if not found:
            return 0.0
        low = s_probe
        f_low = f_probe
    f_high = tau * basal_stress(law, params, h_force, target * inv_h, g_normal)
    if f_high <= 0.0:
        s = target
    else:
        high = target
        side = 0
        s = target
        for _ in range(60):
            s = (low * f_high - high * f_low) / (f_high - f_low)
            f_mid = s + tau * basal_stress(law, params, h_force, s * inv_h, g_normal) - target
            if abs(f_mid) <= 1e-14 * target:
                break
            if f_mid > 0.0:
                high = s
                f_high = f_mid
                if side == 1:
                    f_low *= 0.5
                side = 1
            else:
                low = s
                f_low = f_mid
                if side == -1:
                    f_high *= 0.5
                side = -1
            if high - low <= 1e-15 * target:
                break
    if q_tilde < 0.0:
        return -s
    return s
