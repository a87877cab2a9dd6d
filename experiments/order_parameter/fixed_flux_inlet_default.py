"""Fixed-flux inlet (issue 6, must-show 3): the steady regime at large flux and where the transition lies, with
the default (literal) inlet and with the old ∂A/∂x = 0 inlet, at three resolutions.

    python experiments/order_parameter/fixed_flux_inlet_default.py [--quick]

Prints the table of docs/order_parameter.md, "Fixed flux: the inlet default". About 10 minutes (--quick: dx = 0.5
and 0.25 only, about 3 minutes). Inlets: inlet_A = "flux" (the default: A = min(J0/(α h0³), 2/√3) on the inlet
face, the lecture's J = α A h³ = J0) and "zero_gradient" (∂A/∂x = 0, the default before). δ clipped to [0.5, 1.8],
seed 1e-6, dt_max = 0.2, outflow downhill, A = 0 at t = 0. Sets (h0, δ0, β, α), L:

- lecture: (3, 1.2, 0.25, 0.15), L = 100 (the lecture's avalanche slide); fold flux α A+(h_min) h_min³ = 1.251;
- thin: (2.5, 1.05, 1, 0.05), L = 60, h0 below h_min(1.05) = 3.04; fold flux 0.756;
- slow: (3, 1.2, 0.25, 0.025), L = 100 (the "second look" set); fold flux 0.2085.

"steady" means the outflow over the last 1000 time units equals J0 to 1e-6 (relative, at every unit of time);
"events" counts the onsets of the outflow through 5 % of J0 over the whole run (the filling transient included;
1 = the first arrival only). The branch is that of the middle cell's A at the end (A+ or A− of the uniform
layer at δ0, or "-" for neither).
"""
from __future__ import annotations

import sys
import time

import numpy as np

from savage_hutter.models.order_parameter import OrderParameter1D, branch_amplitudes, h_min

SETS = {
    "lecture": dict(L=100.0, h0=3.0, delta0=1.2, beta=0.25, alpha=0.15, J=(0.575, 0.6, 0.65, 1.6), t_end=40000.0),
    "thin": dict(L=60.0, h0=2.5, delta0=1.05, beta=1.0, alpha=0.05, J=(0.7, 0.72, 0.8, 1.0), t_end=20000.0),
    "slow": dict(L=100.0, h0=3.0, delta0=1.2, beta=0.25, alpha=0.025, J=(0.205, 0.21), t_end=40000.0),
}


def fold_flux(p):
    hm = h_min(p["delta0"])
    return p["alpha"] * branch_amplitudes(p["delta0"], hm * (1 + 1e-12))[0] * hm ** 3


def run(p, inlet, dx, J0):
    s = OrderParameter1D(h=p["h0"], A=0.0, dx=dx, cells=int(round(p["L"] / dx)), delta0=p["delta0"], beta=p["beta"],
                         alpha=p["alpha"], left={"flux": J0}, right="outflow", dt_max=0.2, delta_range=(0.5, 1.8),
                         seed=1e-6, inlet_A=inlet)
    r = s.run(np.arange(1.0, p["t_end"] + 1.0))
    out = np.diff(r.mass_out)
    on = out > 0.05 * J0
    events = int(np.count_nonzero(on[1:] & ~on[:-1]))
    late = float(np.abs(out[-1000:] / J0 - 1.0).max())
    k = s.h.size // 2
    ap, am = branch_amplitudes(p["delta0"], s.h[k])
    branch = "A+" if abs(s.A[k] - ap) < 1e-3 * ap else "A-" if abs(s.A[k] - am) < 1e-3 * max(am, 1e-12) else "-"
    return dict(events=events, late=late, steady=late < 1e-6, h_mid=s.h[k], A_mid=s.A[k], branch=branch,
                h0=s.h[0], h_max=s.h.max())


def main():
    dxs = (0.5, 0.25) if "--quick" in sys.argv else (0.5, 0.25, 0.125)
    for name, p in SETS.items():
        print(f"{name}: (h0, delta0, beta, alpha) = ({p['h0']}, {p['delta0']}, {p['beta']}, {p['alpha']}), "
              f"L = {p['L']:.0f}, t_end = {p['t_end']:.0f}, fold flux {fold_flux(p):.4f}", flush=True)
        for inlet in ("flux", "zero_gradient"):
            for dx in dxs:
                for J0 in p["J"]:
                    t0 = time.time()
                    r = run(p, inlet, dx, J0)
                    print(f"  {inlet:13s} dx={dx:<6} J0={J0:<6} {'steady  ' if r['steady'] else 'unsteady'} "
                          f"late max|out/J0-1|={r['late']:.1e} events={r['events']:3d} h_mid={r['h_mid']:.4f} "
                          f"A_mid={r['A_mid']:.4f} ({r['branch']}) h[0]={r['h0']:.3f} max h={r['h_max']:.2f} "
                          f"[{time.time() - t0:.0f} s]", flush=True)


if __name__ == "__main__":
    main()
