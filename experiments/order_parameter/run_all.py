"""Order-parameter (Aranson–Tsimring) experiments: writes PNGs next to this script.

    python experiments/order_parameter/run_all.py

1. phase_diagram.png: h_min(δ), h_c(δ) (formulas) and the boundaries located with the solver by bisection.
2. uphill_speed.png: 1D cross-sections (h0 = 5.5, β = 0.25, α = 0.05): uphill front speed against δ0.
3. avalanche_2d.png: 2D point perturbation at δ0 = 1.03 (downhill only) and 1.06 (also uphill): A and h − h0.
4. fixed_flux.png: a fed chute (δ0 = 1.05, β = 1, α = 0.05): space-time plot of h and period against J0
   (inlet ∂A/∂x = 0, inlet_A = "zero_gradient", as recorded; the default is now the literal inlet).
About two minutes on one core.
"""
from __future__ import annotations

import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from savage_hutter.models.order_parameter import OrderParameter1D, OrderParameter2D, h_c, h_min  # noqa: E402

HERE = pathlib.Path(__file__).parent
CLIP = (0.5, 1.8)


def bisect(pred, lo, hi, tol=1e-3):
    while hi - lo > tol * hi:
        mid = 0.5 * (lo + hi)
        hi, lo = (mid, lo) if pred(mid) else (hi, mid)
    return 0.5 * (lo + hi)


def phase_diagram():
    def flows(d, h):
        s = OrderParameter1D(h=h, A=1.5, dx=1.0, cells=8, delta0=d, left="periodic", right="periodic", dt_max=0.5)
        return s.advance(3000.0).A.mean() > 0.05

    def unstable(d, h):
        s = OrderParameter1D(h=h, A=1e-6, dx=1.0, cells=8, delta0=d, left="periodic", right="periodic", dt_max=0.5)
        return s.advance(200.0).A.mean() > 1e-6

    ds = np.linspace(1.01, 1.3, 12)
    hm = [bisect(lambda h: flows(d, h), 0.5, 60.0) for d in ds]
    hc = [bisect(lambda h: unstable(d, h), 0.5, 60.0) for d in ds]
    dd = np.linspace(1.005, 1.3, 200)
    fig, ax = plt.subplots(figsize=(5, 4))
    ax.plot(dd, [h_min(d) for d in dd], "C0-", label="h_min formula")
    ax.plot(dd, [h_c(d) for d in dd], "C1-", label="h_c formula")
    ax.plot(ds, hm, "C0o", label="h_min, solver")
    ax.plot(ds, hc, "C1s", label="h_c, solver")
    ax.fill_between(dd, [h_min(d) for d in dd], [h_c(d) for d in dd], color="0.9")
    ax.text(1.15, 4.5, "bistable", ha="center")
    ax.set(xlabel="δ", ylabel="h", ylim=(0, 16), title="phase diagram (solid below h_min, fluid above h_c)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(HERE / "phase_diagram.png", dpi=90)
    plt.close(fig)
    return max(abs(a / h_min(d) - 1) for a, d in zip(hm, ds)), max(abs(a / h_c(d) - 1) for a, d in zip(hc, ds))


def uphill_speed_1d(d0, h0=5.5, L=300.0, dx=0.5, T=200.0):
    n = int(L / dx)
    x = (np.arange(n) + 0.5) * dx
    s = OrderParameter1D(h=h0, A=np.where(np.abs(x - L / 2) < 5, 1.0, 0.0), dx=dx, delta0=d0, beta=0.25,
                         alpha=0.05, left="no_flux", right="outflow", dt_max=0.1, delta_range=CLIP)
    r = s.run(np.arange(1.0, T + 1.0))
    up = np.array([x[np.nonzero(A > 0.1)[0].min()] if (A > 0.1).any() else np.nan for A in r.A])
    k = len(up) // 2
    ok = np.isfinite(up[k:])
    v = -np.polyfit(r.t[k:][ok], up[k:][ok], 1)[0] if ok.sum() > 10 else np.nan
    return max(v, 0.0) if np.isfinite(v) else 0.0, r, x


def uphill_speed():
    ds = np.round(np.arange(1.02, 1.101, 0.005), 4)
    vs = [uphill_speed_1d(d)[0] for d in ds]
    fig, axs = plt.subplots(1, 2, figsize=(9, 3.6))
    axs[0].plot(ds, vs, "o-")
    axs[0].set(xlabel="δ0", ylabel="uphill front speed", title="h0 = 5.5, β = 0.25, α = 0.05")
    for d, c in ((1.03, "C0"), (1.07, "C3")):
        _, r, x = uphill_speed_1d(d)
        for k in (0, 100, 200):
            axs[1].plot(x, r.h[k], color=c, alpha=0.4 + 0.3 * k / 200, label=f"δ0={d}, t={k}" if k else None)
    axs[1].set(xlabel="x (downhill)", ylabel="h", title="1D cross-sections")
    axs[1].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(HERE / "uphill_speed.png", dpi=90)
    plt.close(fig)
    return dict(zip(ds.tolist(), np.round(vs, 3).tolist()))


def avalanche_2d():
    nx, ny, dx = 300, 150, 1.0
    x = (np.arange(nx) + 0.5) * dx
    y = (np.arange(ny) + 0.5) * dx
    X, Y = np.meshgrid(x, y)
    fig, axs = plt.subplots(2, 2, figsize=(10, 5.5))
    for row, d0 in enumerate((1.03, 1.06)):
        s = OrderParameter2D(h=5.5, A=np.where((X - 100) ** 2 + (Y - 75) ** 2 < 100, 1.2, 0.0), dx=dx,
                             delta0=d0, beta=0.25, alpha=0.05, west="no_flux", east="outflow", y="periodic",
                             dt_max=0.1, delta_range=CLIP)
        s.advance(150.0)
        ext = (0, nx * dx, 0, ny * dx)
        axs[row, 0].imshow(s.A, origin="lower", extent=ext, vmin=0, vmax=1.2, cmap="magma")
        axs[row, 0].set(title=f"A at t = 150, δ0 = {d0}", ylabel="y")
        im = axs[row, 1].imshow(s.h - 5.5, origin="lower", extent=ext, cmap="RdBu_r", vmin=-3, vmax=3)
        axs[row, 1].set(title=f"h − h0 (the avalanche's trace), δ0 = {d0}")
        for ax in axs[row]:
            ax.plot([100], [75], "w+")
    fig.colorbar(im, ax=axs[:, 1], shrink=0.8)
    for ax in axs[1]:
        ax.set_xlabel("x (downhill →)")
    fig.savefig(HERE / "avalanche_2d.png", dpi=80)
    plt.close(fig)


def fixed_flux():
    def fed(J0, T):
        s = OrderParameter1D(h=2.5, A=0.0, dx=0.5, cells=120, delta0=1.05, beta=1.0, alpha=0.05,
                             left={"flux": J0}, right="outflow", dt_max=0.2, delta_range=CLIP, seed=1e-6,
                             inlet_A="zero_gradient")
        r = s.run(np.arange(1.0, T + 1.0))
        out = np.diff(r.mass_out)
        on = out > 0.05 * J0
        return r, out, r.t[1:][1:][on[1:] & ~on[:-1]]

    Js = [0.2, 0.25, 0.3, 0.35, 0.45]
    Ts = []
    for J0 in Js:
        _, _, st = fed(J0, 1500.0 / J0 + 1000.0)
        Ts.append(np.diff(st)[-3:].mean())
    slope = np.polyfit(np.log(Js), np.log(Ts), 1)[0]
    fig, axs = plt.subplots(1, 3, figsize=(12, 3.6))
    for ax, J0 in zip(axs[:2], (0.3, 1.0)):
        r, _, _ = fed(J0, 2500.0)
        ax.imshow(r.h[-1000:], aspect="auto", origin="lower", extent=(0, 60, r.t[-1000], r.t[-1]), cmap="jet")
        ax.set(xlabel="x", ylabel="t", title=f"h(x, t), J0 = {J0}")
    axs[2].loglog(Js, Ts, "o-", label=f"fit exponent {slope:.2f}")
    axs[2].loglog(Js, Ts[0] * (np.array(Js) / Js[0]) ** -1, "k--", label="∝ 1/J0")
    axs[2].set(xlabel="J0", ylabel="avalanche period T")
    axs[2].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(HERE / "fixed_flux.png", dpi=80)
    plt.close(fig)
    return dict(zip(Js, np.round(Ts, 1).tolist())), slope


if __name__ == "__main__":
    print("phase diagram max rel. error (h_min, h_c):", phase_diagram())
    print("uphill speed:", uphill_speed())
    avalanche_2d()
    print("fixed flux periods, exponent:", fixed_flux())
