"""Bare numba reference kernel for issue 8: the C reference's model written the way the issue's facts recommend.

Benchmark-only code. The model, the sweep and the arithmetic are those of the vectorised C reference
(experiments/benchmarks/c_reference/hll2d.c, "vector"): slope-aligned granular shallow water on a plane inclined at
theta along x, unknowns (h, hu, hv) on an n x n grid with one zero-gradient ghost layer, branch-free HLL with Davis
speeds and the dry-front speeds u -+ 2a, forward Euler, the implicit Coulomb projection of |hU| (it stops, never
reverses), CFL 0.45 on the previous step's largest wave speed. One fused sweep per step: row j computes its x-face
fluxes into row buffers and the y-face fluxes between rows j and j+1 into a second set (the south faces are the
previous row's north faces), then updates row j. Written as the issue's recipe: `fastmath`, `error_model="numpy"`,
the small kernels `inline="always"`, and the largest wave speed reduced from a row buffer after each face loop
(a float max() reduction inside the face loop stops LLVM from vectorising it). No terrain metric, no locked faces,
no film-speed bound, no peaks, no wet box: what separates the project's full step from what numba can do with the
bare model on the same machine.

    python experiments/benchmarks/numba_reference.py N STEPS [THREADS]   -> one line of JSON, as hll2d.c prints
                                                                          (STEPS timed steps after one untimed one)
"""

from __future__ import annotations

import json
import math
import sys
import time

import numba
import numpy as np

G = 9.81
DRY = 1e-8
JIT = dict(cache=True, fastmath=True, error_model="numpy")


@numba.njit(inline="always", **JIT)
def _velocity(h, q):
    return q / max(h, DRY) if h > DRY else 0.0


@numba.njit(inline="always", **JIT)
def _faces(lo, hi, ha, qna, qta, hb, qnb, qtb, k, fm, fn, ft, speed):
    """HLL fluxes of (h, q_normal, q_transverse) between the cells a[i] and b[i], i in [lo, hi)."""
    for i in range(lo, hi):
        hl = ha[i]
        hr = hb[i]
        ul = _velocity(hl, qna[i])
        vl = _velocity(hl, qta[i])
        ur = _velocity(hr, qnb[i])
        vr = _velocity(hr, qtb[i])
        al = math.sqrt(k * hl)
        ar = math.sqrt(k * hr)
        sl = (min(ul - al, ur - ar) if hr > 0.0 else ul - al) if hl > 0.0 else ur - 2.0 * ar
        sr = (max(ul + al, ur + ar) if hl > 0.0 else ur + ar) if hr > 0.0 else ul + 2.0 * al
        ql = hl * ul
        qr = hr * ur
        fl = ql * ul + 0.5 * k * hl * hl
        fr = qr * ur + 0.5 * k * hr * hr
        speed[i] = max(abs(sl), abs(sr))
        s_minus = min(sl, 0.0)
        s_plus = max(sr, 0.0)
        inv = 1.0 / max(s_plus - s_minus, 1e-300)
        m = (s_plus * ql - s_minus * qr + s_minus * s_plus * (hr - hl)) * inv
        fm[i] = m
        fn[i] = (s_plus * fl - s_minus * fr + s_minus * s_plus * (qr - ql)) * inv
        ft[i] = m * vl if m >= 0.0 else m * vr


@numba.njit(inline="always", **JIT)
def _row_max(lo, hi, speed):
    m = 0.0
    for i in range(lo, hi):
        m = max(m, speed[i])
    return m


@numba.njit(inline="always", **JIT)
def _update(n, h, hu, hv, h2, hu2, hv2, xm, xn, xt, sm, sn, st, nm, nn, nt, r, dt, gs, mu):
    for i in range(1, n + 1):
        hn = max(h[i] - r * (xm[i] - xm[i - 1]) - r * (nm[i] - sm[i]), 0.0)
        qx = hu[i] - r * (xn[i] - xn[i - 1]) - r * (nt[i] - st[i]) + dt * gs * h[i]
        qy = hv[i] - r * (xt[i] - xt[i - 1]) - r * (nn[i] - sn[i])
        q = math.sqrt(qx * qx + qy * qy)
        s = q - dt * mu * hn
        ratio = s / max(q, 1e-300) if (q > 0.0 and s > 0.0 and hn > DRY) else 0.0
        h2[i] = hn
        hu2[i] = qx * ratio
        hv2[i] = qy * ratio


@numba.njit(**JIT)
def _sweep(n, ja, jb, h, hu, hv, h2, hu2, hv2, dt, dx, gs, k, mu, buf):
    """One step over the interior rows [ja, jb) of the (n + 2)^2 planes; returns the largest wave speed."""
    xm, xn, xt, speed = buf[0], buf[1], buf[2], buf[3]
    south = (buf[4], buf[5], buf[6])
    north = (buf[7], buf[8], buf[9])
    r = dt / dx
    _faces(1, n + 1, h[ja - 1], hv[ja - 1], hu[ja - 1], h[ja], hv[ja], hu[ja], k, south[0], south[1], south[2], speed)
    smax = _row_max(1, n + 1, speed)
    for j in range(ja, jb):
        _faces(0, n + 1, h[j], hu[j], hv[j], h[j, 1:], hu[j, 1:], hv[j, 1:], k, xm, xn, xt, speed)
        smax = max(smax, _row_max(0, n + 1, speed))
        _faces(1, n + 1, h[j], hv[j], hu[j], h[j + 1], hv[j + 1], hu[j + 1], k, north[0], north[1], north[2], speed)
        smax = max(smax, _row_max(1, n + 1, speed))
        _update(n, h[j], hu[j], hv[j], h2[j], hu2[j], hv2[j], xm, xn, xt, south[0], south[1], south[2],
                north[0], north[1], north[2], r, dt, gs, mu)
        south, north = north, south
    return smax


@numba.njit(parallel=True, **JIT)
def _step(n, h, hu, hv, h2, hu2, hv2, dt, dx, gs, k, mu, bufs):
    blocks = bufs.shape[0]
    speeds = np.zeros(blocks)
    for b in numba.prange(blocks):
        ja = 1 + n * b // blocks
        jb = 1 + n * (b + 1) // blocks
        speeds[b] = _sweep(n, ja, jb, h, hu, hv, h2, hu2, hv2, dt, dx, gs, k, mu, bufs[b])
    return speeds.max()


@numba.njit(**JIT)
def _ghosts(a):
    n = a.shape[0] - 2
    for j in range(1, n + 1):
        a[j, 0] = a[j, 1]
        a[j, n + 1] = a[j, n]
    a[0, :] = a[1, :]
    a[n + 1, :] = a[n, :]


def initial_state(n: int):
    """The project benchmark's wet case, as hll2d.c: a 1 m layer with a 0.5 m Gaussian hump in the middle."""
    w = n + 2
    h = np.zeros((w, w))
    idx = np.arange(1, n + 1) - 0.5 * (n + 1)
    x, y = np.meshgrid(idx, idx)
    s = 0.05 * n
    h[1:-1, 1:-1] = 1.0 + 0.5 * np.exp(-(x * x + y * y) / (s * s))
    return h, np.zeros((w, w)), np.zeros((w, w))


def run(n: int, steps: int, threads: int = 1) -> dict:
    """`steps` steps of the n x n wet case on `threads` numba threads (restored afterwards); rates count n^2 cells."""
    before = numba.get_num_threads()
    numba.set_num_threads(threads)
    try:
        return _run(n, steps, threads)
    finally:
        numba.set_num_threads(before)


def _run(n: int, steps: int, threads: int) -> dict:
    theta, delta = math.radians(30.0), math.radians(20.0)
    gs, k, mu = G * math.sin(theta), G * math.cos(theta), math.tan(delta) * G * math.cos(theta)
    h, hu, hv = initial_state(n)
    h2, hu2, hv2 = np.zeros_like(h), np.zeros_like(h), np.zeros_like(h)
    bufs = np.zeros((threads, 10, n + 2))
    speed = 2.0 * math.sqrt(k * h.max())
    dx = 1.0
    wall0 = cpu0 = 0.0
    for s in range(-1, steps):  # one untimed step first, as hll2d.c (the first touch of the output planes)
        if s == 0:
            wall0, cpu0 = time.perf_counter(), time.process_time()
        for a in (h, hu, hv):
            _ghosts(a)
        dt = 0.45 * dx / (2.0 * speed)
        speed = _step(n, h, hu, hv, h2, hu2, hv2, dt, dx, gs, k, mu, bufs)
        h, h2, hu, hu2, hv, hv2 = h2, h, hu2, hu, hv2, hv
    wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
    return {"cells": n * n, "steps": steps, "threads": threads, "kernel": "numba", "wall_s": wall, "cpu_s": cpu,
            "updates_per_s": n * n * steps / wall, "mass": float(h[1:-1, 1:-1].sum())}


def warm_up() -> None:
    run(8, 2, 1)


if __name__ == "__main__":
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 600
    steps = int(sys.argv[2]) if len(sys.argv) > 2 else 55
    threads = int(sys.argv[3]) if len(sys.argv) > 3 else 1
    warm_up()
    print(json.dumps(run(n, steps, threads)))
