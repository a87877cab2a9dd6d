"""Fixed-flux inlet (issue 6, must-show 3): why the avalanche period is not ∝ 1/J0 in this model.

    python experiments/order_parameter/fixed_flux_creep.py

Prints, for each run, the event period T (mean of the last 4 intervals between onsets of max_x A rising
through 10 % of its largest value over the second half of the run), its scatter, the mass per event
ΔM = J0 T, the peak amplitude A_peak (to compare with the flowing branch A+), the event duration (time
max_x A stays above that level; a stick-slip avalanche needs duration << T), the outflow period, and for
the avalanche runs where the avalanche nucleates (x of max A at the onset) and the chute mass just before.
About 5 minutes. Numbers quoted in docs/order_parameter.md ("Fixed flux: the diagnosis").

Two sets, (h0, δ0, β) = (3, 1.2, 0.25), L = 100, Δx = 0.5, dt_max = 0.2, δ clipped to [0.5, 1.8], inlet
∂A/∂x = 0 (inlet_A = "zero_gradient", the default when these numbers were recorded; the literal inlet, now the
default, is studied in fixed_flux_inlet_creep.py):
- α = 0.15 (the lecture's avalanche slide): A+ = 0.78 at h = 3, δ = 1.2;
- α = 0.025 (the lecture's numerics slide value of the mobility).
"""
from __future__ import annotations

import warnings

import numpy as np

from savage_hutter.models.order_parameter import OrderParameter1D, branch_amplitudes


def events(J0, alpha, seed=1e-6, t_end=None, h0=3.0, delta0=1.2, beta=0.25, L=100.0, dx=0.5):
    s = OrderParameter1D(h=h0, A=0.0, dx=dx, cells=int(round(L / dx)), delta0=delta0, beta=beta, alpha=alpha,
                         left={"flux": J0}, right="outflow", dt_max=0.2, delta_range=(0.5, 1.8), seed=seed,
                         inlet_A="zero_gradient")
    t_end = t_end or (12 * 14.0 / J0 + 1000.0 / J0 + 2000.0)
    ts = np.arange(1.0, t_end + 1.0)
    Am, xA, M, out = (np.empty(ts.size) for _ in range(4))
    for i, tt in enumerate(ts):
        s.advance(tt)
        k = int(np.argmax(s.A))
        Am[i], xA[i], M[i], out[i] = s.A[k], s.x[k], s.mass(), s.mass_out
    half = ts.size // 2
    on = Am[half:] > 0.1 * Am[half:].max()
    up = np.flatnonzero(on[1:] & ~on[:-1]) + 1
    dn = np.flatnonzero(~on[1:] & on[:-1]) + 1
    st = ts[half:][up]
    iv = np.diff(st)[-4:]
    dn = dn[dn > up[0]] if up.size else dn
    n = min(up.size, dn.size)
    dur = (ts[half:][dn[:n]] - ts[half:][up[:n]])[-3:].mean() if n else np.nan
    o = np.diff(out)[half:] > 0.05 * J0
    so = ts[1:][half:][1:][o[1:] & ~o[:-1]]
    return dict(J0=J0, T=iv.mean(), T_scatter=iv.std(), dM=J0 * iv.mean(), A_peak=Am[half:].max(), duration=dur,
                T_out=np.diff(so)[-4:].mean() if so.size > 4 else np.nan,
                x_onset=xA[half:][up[-3:]], M_before=M[half:][up[-3:] - 1])


def main():
    warnings.simplefilter("ignore", RuntimeWarning)  # J0 = 0.1, alpha = 0.15 has no event: NaN means
    print("A+ at (h, delta) = (3, 1.2):", round(branch_amplitudes(1.2, 3.0)[0], 3))
    for alpha, Js in ((0.15, (0.1, 0.05, 0.02, 0.01)), (0.025, (0.04, 0.02, 0.01, 0.005))):
        for J0 in Js:
            r = events(J0, alpha)
            print(f"alpha={alpha} J0={J0}: T={r['T']:.1f} +- {r['T_scatter']:.1f}, dM={r['dM']:.2f}, "
                  f"A_peak={r['A_peak']:.3f}, duration={r['duration']:.0f} ({r['duration'] / r['T']:.2f} T), "
                  f"T_out={r['T_out']:.1f}, onset x={np.round(r['x_onset'], 1)}, M before={np.round(r['M_before'], 1)}",
                  flush=True)
    # the lecture set's periods do not depend on the seed (the noise stand-in): no delayed-bifurcation effect
    for seed in (1e-3, 1e-12):
        for J0 in (0.05, 0.01):
            r = events(J0, 0.15, seed=seed)
            print(f"alpha=0.15 seed={seed} J0={J0}: T={r['T']:.1f}", flush=True)
    # towards J0 -> 0 with the lecture set: the events turn into weak, irregular creep pulses
    for J0 in (0.002, 0.001, 0.0005):
        r = events(J0, 0.15, t_end=150.0 / J0)
        print(f"alpha=0.15 J0={J0}: T={r['T']:.0f} +- {r['T_scatter']:.0f}, A_peak={r['A_peak']:.4f}, "
              f"T_out={r['T_out']:.0f}", flush=True)


if __name__ == "__main__":
    main()
