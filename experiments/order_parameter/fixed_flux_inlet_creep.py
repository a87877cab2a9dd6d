"""Fixed-flux inlet (issue 6, must-show 3), second look: the inlet condition and the steady creep state.

    python experiments/order_parameter/fixed_flux_inlet_creep.py

Prints the numbers of docs/order_parameter.md, "Fixed flux: second look". About 4 minutes. Parameters
(h0, δ0, β, α) = (3, 1.2, 0.25, 0.025) (the lecture's avalanche slide with the numerics slide's mobility),
δ clipped to [0.5, 1.8], seed 1e-6, dt_max = 0.2, outflow downhill.

1. Inlet and resolution: h(x) and A(x) at t = 600 after switching on J0 = 0.02 (L = 40), for the old default
   inlet (J0 into the first cell, ∂A/∂x = 0; inlet_A = "zero_gradient") and for the lecture's literal condition
   J = αAh³ = J0 on the inlet face (A_face = min(J0/(α h0³), cap); inlet_A = "flux", now the default, cap 2/√3),
   dx = 0.5 … 0.0625. (Recorded with inlet_A = ("flux", 1.5); the cap never acts in these runs, A_face < 0.07,
   so the numbers are the same bit for bit.)
2. The steady creep state: a short chute (L = 20, 30, dx = 0.25, literal inlet) fed at small J0 ends (t = 120/J0) in a
   steady uniform layer with outflow = J0, Λ < 0 (a linearly stable solid) and A on the unstable middle
   branch A−(h, δ0); the printed L* = π/(2√(a A−)) is the length beyond which that state is unstable.
3. Longer chutes (L = 100, dx = 0.25, literal inlet): avalanches, with the event statistics of
   fixed_flux_creep.py (onsets of max_x A through 10 % of its largest value) and the onset position against
   L*(J0).
"""
from __future__ import annotations

import math
import warnings

import numpy as np

from savage_hutter.models.order_parameter import OrderParameter1D, a_coef, branch_amplitudes, h_c

P = dict(h0=3.0, delta0=1.2, beta=0.25, alpha=0.025)
LITERAL = "flux"  # the default: A_face = min(J0/(alpha h0^3), 2/sqrt(3))
OLD = "zero_gradient"  # dA/dx = 0, the default before


def chute(J0, L, dx, inlet_A=LITERAL, **kw):
    p = {**P, **kw}
    return OrderParameter1D(h=p["h0"], A=0.0, dx=dx, cells=int(round(L / dx)), delta0=p["delta0"], beta=p["beta"],
                            alpha=p["alpha"], left={"flux": J0}, right="outflow", dt_max=0.2,
                            delta_range=(0.5, 1.8), seed=1e-6, inlet_A=inlet_A)


def lam_local(s):
    """Λ = δ − 1 − π²/(4h²) with δ = δ0 − β h_x exactly as the kernel evaluates it (central, one-sided at the ends)."""
    h = s.h
    hx = np.empty_like(h)
    hx[1:-1] = (h[2:] - h[:-2]) / (2 * s.dx)
    hx[0] = (h[1] - h[0]) / s.dx
    hx[-1] = (h[-1] - h[-2]) / s.dx
    d = np.clip(s.delta0 - s.beta * hx, s.dlo, s.dhi)
    return d, d - 1.0 - math.pi ** 2 / (4.0 * np.maximum(h, 1e-6) ** 2)


def creep_state(J0, L, dx=0.25):
    """Run to t = 120/J0; return the state diagnostics (outflow rate over the last sixth, Λ, A/A−, J, h)."""
    s = chute(J0, L, dx)
    s.advance(100.0 / J0)
    o1 = s.mass_out
    s.advance(120.0 / J0)
    d, lm = lam_local(s)
    am = np.array([branch_amplitudes(d[i], s.h[i])[1] for i in range(s.h.size)])
    J = s.alpha * s.A * s.h ** 3
    A_minus = float(np.nanmean(am))
    return dict(out_rate=(s.mass_out - o1) / (20.0 / J0), lam_max=float(lm.max()), ratio=(np.nanmin(s.A / am),
                np.nanmax(s.A / am)), J=(J.min(), J.max()), h=(s.h.min(), s.h.max()), A_max=float(s.A.max()),
                L_star=math.pi / (2.0 * math.sqrt(a_coef(s.delta0) * A_minus)) if A_minus > 0 else math.nan)


def events(J0, L, dx=0.25, n_periods=16, dM_guess=30.0):
    s = chute(J0, L, dx)
    ts = np.arange(1.0, n_periods * dM_guess / J0 + 2000.0)
    Am, xA = np.empty(ts.size), np.empty(ts.size)
    for i, tt in enumerate(ts):
        s.advance(tt)
        k = int(np.argmax(s.A))
        Am[i], xA[i] = s.A[k], s.x[k]
    half = ts.size // 2
    on = Am[half:] > 0.1 * Am[half:].max()
    up = np.flatnonzero(on[1:] & ~on[:-1]) + 1
    iv = np.diff(ts[half:][up])[-4:]
    return dict(T=iv.mean() if iv.size else math.nan, sd=iv.std() if iv.size else math.nan, A_peak=Am[half:].max(),
                x_on=xA[half:][up[-3:]] if up.size else np.array([]))


def main():
    warnings.simplefilter("ignore", RuntimeWarning)
    print("h_c(1.2) =", round(h_c(1.2), 4), " A+ at (1.2, 3.5):", round(branch_amplitudes(1.2, 3.5)[0], 3))
    print("1. inlet condition and resolution, J0 = 0.02, t = 600, L = 40")
    for inlet, name in ((OLD, "dA/dx = 0 (old default)"), (LITERAL, "A_face = J0/(alpha h^3)")):
        for dx in (0.5, 0.25, 0.125, 0.0625):
            s = chute(0.02, 40.0, dx, inlet_A=inlet)
            s.advance(600.0)
            xs = (0.0, 1.0, 2.0, 4.0, 8.0)
            print(f"  {name:24s} dx={dx:<6} h[0]={s.h[0]:6.2f}  h(x=0,1,2,4,8)={np.round(np.interp(xs, s.x, s.h), 3)}"
                  f"  A(x=0,1,2)={np.round(np.interp(xs[:3], s.x, s.A), 4)}", flush=True)
    print("2. steady creep at small J0 (literal inlet, dx = 0.25)")
    for L, J0 in ((20.0, 0.005), (20.0, 0.0025), (30.0, 0.0025), (30.0, 0.00125)):
        r = creep_state(J0, L)
        print(f"  L={L:.0f} J0={J0}: outflow/J0={r['out_rate'] / J0:.4f}, h={r['h'][0]:.4f}-{r['h'][1]:.4f}, "
              f"max Lambda={r['lam_max']:+.5f}, A/A- = {r['ratio'][0]:.3f}-{r['ratio'][1]:.3f}, "
              f"J/J0 = {r['J'][0] / J0:.3f}-{r['J'][1] / J0:.3f}, A_max={r['A_max']:.4f}, L*={r['L_star']:.1f}", flush=True)
    print("3. avalanches (literal inlet, dx = 0.25)")
    for L, Js in ((30.0, (0.007, 0.005, 0.0035)), (100.0, (0.04, 0.02, 0.01, 0.005))):
        for J0 in Js:
            r = events(J0, L)
            A_m = J0 / (P["alpha"] * h_c(1.2) ** 3)
            print(f"  L={L:.0f} J0={J0}: T={r['T']:.1f} +- {r['sd']:.1f}, dM={J0 * r['T']:.2f}, A_peak={r['A_peak']:.3f}, "
                  f"onset x={np.round(r['x_on'], 1)}, L*(J0/(alpha h_c^3))="
                  f"{math.pi / (2 * math.sqrt(a_coef(1.2) * A_m)):.1f}", flush=True)


if __name__ == "__main__":
    main()
