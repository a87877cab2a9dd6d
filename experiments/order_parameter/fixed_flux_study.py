"""Fixed-flux inlet (issue 6, must-show 3): the avalanche period against J0, and why it is not J0^-1.

    python experiments/order_parameter/fixed_flux_study.py

Writes fixed_flux_study.png beside this script and prints the measured periods (docs/order_parameter.md).
Two parameter sets (lecture units), J0 into the first cell, ∂A/∂x = 0 at the inlet (inlet_A = "zero_gradient",
the default when these numbers were recorded; the default is now the literal, grid-convergent inlet, see
docs/order_parameter.md, "Fixed flux: the inlet default"), outflow downhill, δ clipped to [0.5, 1.8], seed 1e-6,
dx = 0.5, dt_max = 0.2:

- "lecture": (h0, δ0, β, α) = (3, 1.2, 0.25, 0.15), the lecture's avalanche slide; h0 lies in the bistable
  band, L = 100. Period = release period: onsets of the flux α A h³ at x = 20 rising through 10 % of its
  largest value (second half of the run). Downstream the surges stop and are overrun, so the outflow period is
  a multiple of the release period that depends on L (shown for comparison).
- "thin": (2.5, 1.05, 1, 0.05), h0 below h_min(1.05) = 3.04, L = 400 (the lecture's length; on L = 60 the
  inlet wedge reaches the outlet at J0 <= 0.1). Period = outflow period (every avalanche leaves the chute).
  (J0 = 0.01 on L = 400, not run here, 7 minutes: T = 83100.)

The release period is defined only while the flow at x = 20 stops between releases (J0 <= 0.1 for the lecture
set); the exponent is fitted over the J0 where the period is defined.

In a periodic state J0 T = ΔM, the mass one avalanche releases; T ∝ 1/J0 needs ΔM independent of J0.
About 3 minutes.
"""
from __future__ import annotations

import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from savage_hutter.models.order_parameter import OrderParameter1D  # noqa: E402

HERE = pathlib.Path(__file__).parent
SETS = {
    "lecture": dict(h0=3.0, delta0=1.2, beta=0.25, alpha=0.15, L=100.0, J=(0.005, 0.01, 0.02, 0.05, 0.1, 0.2, 0.4)),
    "thin": dict(h0=2.5, delta0=1.05, beta=1.0, alpha=0.05, L=400.0, J=(0.05, 0.1, 0.2, 0.3, 0.45)),
}


def onsets(t, signal, level):
    on = signal > level
    return t[1:][on[1:] & ~on[:-1]]


def run(p, J0, dx=0.5):
    t_end = 14.0 / J0 * 14 + 1000.0 / J0 + 2000.0
    s = OrderParameter1D(h=p["h0"], A=0.0, dx=dx, cells=int(round(p["L"] / dx)), delta0=p["delta0"],
                         beta=p["beta"], alpha=p["alpha"], left={"flux": J0}, right="outflow", dt_max=0.2,
                         delta_range=(0.5, 1.8), seed=1e-6, inlet_A="zero_gradient")
    r = s.run(np.arange(1.0, t_end + 1.0))
    out = np.diff(r.mass_out)
    T_out = np.diff(onsets(r.t[1:], out, 0.05 * J0))[-4:].mean()
    k = int(20.0 / dx)
    flux = p["alpha"] * r.A[:, k] * r.h[:, k] ** 3
    half = flux.size // 2
    iv = np.diff(onsets(r.t[half:], flux[half:], 0.1 * flux[half:].max()))[-4:]
    T_rel = iv.mean() if iv.size == 4 else np.nan
    return T_rel, T_out, r


def main():
    fig, axs = plt.subplots(1, 4, figsize=(17, 3.8))
    table = {}
    for name, p in SETS.items():
        rows = []
        for J0 in p["J"]:
            T_rel, T_out, r = run(p, J0)
            rows.append((J0, T_rel, T_out))
            if name == "lecture" and J0 == 0.05:
                n = min(len(r.t), 1200)
                axs[0].imshow(r.h[-n:], aspect="auto", origin="lower", extent=(0, p["L"], r.t[-n], r.t[-1]),
                              cmap="jet")
                axs[0].set(xlabel="x (downhill)", ylabel="t", title="lecture set, J0 = 0.05: h(x, t)")
        rows = np.array(rows)
        T = rows[:, 1] if name == "lecture" else rows[:, 2]
        ok = np.isfinite(T)
        slope = np.polyfit(np.log(rows[ok, 0]), np.log(T[ok]), 1)[0]
        table[name] = dict(J0=rows[:, 0].tolist(), T_release=np.round(rows[:, 1], 1).tolist(),
                           T_outflow=np.round(rows[:, 2], 1).tolist(), dM=np.round(rows[:, 0] * T, 2).tolist(),
                           exponent=round(float(slope), 3))
        ax = axs[1] if name == "lecture" else axs[2]
        ax.loglog(rows[:, 0], T, "o-", label=f"{'release' if name == 'lecture' else 'outflow'} period, "
                  f"fit {slope:.2f}")
        if name == "lecture":
            ax.loglog(rows[:, 0], rows[:, 2], "x:", label="outflow period (L = 100)")
        ax.loglog(rows[:, 0], T[0] * (rows[:, 0] / rows[0, 0]) ** -1.0, "k--", label="∝ 1/J0")
        ax.set_ylim(0.5 * np.nanmin(np.r_[T, rows[:, 2]]), 2.0 * np.nanmax(np.r_[T, rows[:, 2]]))
        ax.set(xlabel="J0", ylabel="T", title=f"{name}: (h0, δ0, β, α) = ({p['h0']}, {p['delta0']}, {p['beta']}, "
               f"{p['alpha']})")
        ax.legend(fontsize=7)
        axs[3].loglog(rows[:, 0], rows[:, 0] * T, "s-", label=name)
    axs[3].set(xlabel="J0", ylabel="ΔM = J0 T", title="mass per avalanche (constant for T ∝ 1/J0)")
    axs[3].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(HERE / "fixed_flux_study.png", dpi=70)
    plt.close(fig)
    return table


if __name__ == "__main__":
    for k, v in main().items():
        print(k, v)
