"""Numerical roll-wave dispersion experiment against linear theory (issue 4, physics.md section 7).

For each wavenumber k the solver runs a periodic chute of `wavelengths` wavelengths, resolved by
`cells_per_wavelength` cells, from the uniform state (h0, u0) plus the least stable linear eigenmode,

    h = h0 (1 + a cos(k x)),   q = h0 u0 + a h0 Re(r exp(i k x)),

with r the (q/h) ratio of the eigenvector of  k A + i B - i k^2 V  (`stability.LinearModel.mode`), so that
no transient of the other mode pollutes the fit. At every frame the complex amplitude of the mode is the
projection  c(t) = (2/N) sum_j (h_j - h0) exp(-i k x_j) / h0. The measured growth rate is the least-squares
slope of log|c| against t, and the phase speed is -(d arg c / dt)/k (the mode moves as exp(i(kx - omega t))).
The run lasts `growth` e-foldings of the theoretical rate, bounded to 2-40 wave periods.

`run_dispersion(cfg)` returns a table (one row per k) with k, sigma_theory, sigma_measured, c_theory,
c_measured and cells_per_wavelength; the CLI writes it as CSV or NetCDF and plots theory against runs.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .schema import ConfigError, Key, positive, validate_table

DISPERSION = {
    "slope_deg": Key(float, doc="chute inclination (degrees)", check=lambda v: None if 0 < v < 90 else "must lie in (0, 90)"),
    "froude": Key(float, 0.0, "Froude number of the uniform flow (or give thickness)", check=lambda v: None if v >= 0 else "must be >= 0"),
    "thickness": Key(float, 0.0, "thickness h0 of the uniform flow in m (or give froude)", check=lambda v: None if v >= 0 else "must be >= 0"),
    "wavenumbers": Key(list, doc="wavenumbers k (1/m)"),
    "cells_per_wavelength": Key(int, 64, "cells per wavelength", check=positive),
    "wavelengths": Key(int, 1, "wavelengths in the periodic domain", check=positive),
    "amplitude": Key(float, 1e-4, "relative amplitude a of the seeded mode", check=positive),
    "growth": Key(float, 2.0, "run for this many e-foldings of the theoretical rate", check=positive),
    "frames": Key(int, 60, "samples of the mode amplitude", check=lambda v: None if v >= 4 else "must be >= 4"),
}

SECTIONS = ("scene", "friction", "model", "numerics", "dispersion", "output")
OUTPUT = {
    "path": Key(str, "dispersion.csv", "table to write: .csv or .nc"),
    "plot": Key(bool, True, "write a PNG of theory against the runs beside the table"),
}


@dataclass
class DispersionRow:
    wavenumber: float
    sigma_theory: float
    sigma_measured: float
    speed_theory: float
    speed_measured: float
    cells_per_wavelength: int
    steps: int


def load_dispersion_config(source) -> dict:
    """Validate a dispersion config (a TOML path or a dict)."""
    from .schema import read_toml

    raw = source if isinstance(source, dict) else read_toml(source)
    for section in raw:
        if section not in SECTIONS:
            raise ConfigError(section, "unknown section; allowed: " + ", ".join(SECTIONS))
    if "dispersion" not in raw:
        raise ConfigError("dispersion", "missing section")
    disp = validate_table("dispersion", raw["dispersion"], DISPERSION)
    if (disp["froude"] > 0) == (disp["thickness"] > 0):
        raise ConfigError("dispersion.froude", "give exactly one of froude and thickness (> 0)")
    for i, k in enumerate(disp["wavenumbers"]):
        if isinstance(k, bool) or not isinstance(k, (int, float)) or k <= 0:
            raise ConfigError(f"dispersion.wavenumbers[{i}]", f"got {k!r}; must be a number > 0")
    if not disp["wavenumbers"]:
        raise ConfigError("dispersion.wavenumbers", "must list at least one wavenumber")
    if "friction" not in raw:
        raise ConfigError("friction", "missing section")
    out = validate_table("output", raw.get("output", {}), OUTPUT)
    if not out["path"].endswith((".csv", ".nc")):
        raise ConfigError("output.path", f"got {out['path']!r}; must end in .csv or .nc")
    return {"scene": raw.get("scene", {}), "friction": raw["friction"], "model": raw.get("model", {}),
            "numerics": raw.get("numerics", {}), "dispersion": disp, "output": out}


def _chute_config(cfg: dict, length: float, cells: int, h0: float, u0: float, t_end: float) -> dict:
    return {
        "scene": {"name": cfg["scene"].get("name", "dispersion")},
        "domain": {"x_min": 0.0, "x_max": length, "cells": cells, "slope_deg": cfg["dispersion"]["slope_deg"]},
        "initial": {"shape": "uniform", "thickness": h0, "velocity": u0},
        "friction": dict(cfg["friction"]),
        "model": dict(cfg["model"]),
        "numerics": dict(cfg["numerics"]),
        "boundary": {"left": "periodic", "right": "periodic"},
        "time": {"t_end": t_end},
    }


def measure_mode(cfg: dict, wavenumber: float) -> DispersionRow:
    """Run one seeded mode and fit its growth rate and phase speed."""
    from .config import load_config
    from .grids.chute1d import Chute
    from .stability import LinearModel

    disp = cfg["dispersion"]
    model = LinearModel.from_tables(cfg["friction"], disp["slope_deg"], cfg["model"])
    if disp["froude"] > 0:
        h0, u0 = model.uniform_state(froude=disp["froude"])
    else:
        h0, u0 = model.uniform_state(thickness=disp["thickness"])
    omega, vector = model.mode(wavenumber, h0, u0)
    sigma_th, speed_th = float(omega.imag), float(omega.real / wavenumber)
    wavelength = 2 * math.pi / wavenumber
    period = wavelength / max(abs(speed_th), 1e-12)
    duration = disp["growth"] / max(abs(sigma_th), 1e-12)
    duration = min(max(duration, 2 * period), 40 * period)
    cells = disp["cells_per_wavelength"] * disp["wavelengths"]
    length = wavelength * disp["wavelengths"]
    chute = Chute.from_config(load_config(_chute_config(cfg, length, cells, h0, u0, duration)))
    amp = disp["amplitude"]
    phase = np.exp(1j * wavenumber * chute.x)
    inner = chute.interior
    chute.h[inner] = h0 * (1.0 + amp * phase.real)
    chute.q[inner] = h0 * u0 + amp * h0 * (vector[1] * phase).real
    # at least 8 samples per wave period, so that the phase can be unwrapped
    frames = max(disp["frames"], int(math.ceil(8 * duration / period)) + 1)
    times = np.linspace(0.0, duration, frames)
    amplitudes = []
    for t in times:
        if t > chute.time:
            status = chute.advance(float(t), 10**9)
            if status != 0:
                raise RuntimeError(f"the run at k = {wavenumber:g} failed with status {status}")
        amplitudes.append(2.0 / cells * np.sum((chute.thickness - h0) * np.conj(phase)) / h0)
    amplitudes = np.array(amplitudes)
    fit = slice(max(1, len(times) // 10), None)
    sigma = np.polyfit(times[fit], np.log(np.abs(amplitudes[fit])), 1)[0]
    angle = np.unwrap(np.angle(amplitudes))
    speed = -np.polyfit(times[fit], angle[fit], 1)[0] / wavenumber
    return DispersionRow(wavenumber, sigma_th, float(sigma), speed_th, float(speed),
                         disp["cells_per_wavelength"], chute.steps)


def run_dispersion(cfg: dict) -> list[DispersionRow]:
    return [measure_mode(cfg, float(k)) for k in cfg["dispersion"]["wavenumbers"]]


def measured_cutoff(rows: list[DispersionRow]) -> float:
    """The short-wave cut-off where the measured sigma changes sign (linear interpolation); nan if none."""
    rows = sorted(rows, key=lambda r: r.wavenumber)
    for a, b in zip(rows[:-1], rows[1:]):
        if a.sigma_measured > 0 >= b.sigma_measured:
            return a.wavenumber + (b.wavenumber - a.wavenumber) * a.sigma_measured / (a.sigma_measured - b.sigma_measured)
    return math.nan


def rows_to_dataset(rows: list[DispersionRow], cfg: dict):
    import xarray as xr

    from . import __version__

    k = np.array([r.wavenumber for r in rows])
    ds = xr.Dataset(
        {
            "sigma_theory": ("k", [r.sigma_theory for r in rows], {"units": "s-1", "long_name": "linear growth rate"}),
            "sigma_measured": ("k", [r.sigma_measured for r in rows], {"units": "s-1", "long_name": "measured growth rate"}),
            "c_theory": ("k", [r.speed_theory for r in rows], {"units": "m s-1", "long_name": "linear phase speed"}),
            "c_measured": ("k", [r.speed_measured for r in rows], {"units": "m s-1", "long_name": "measured phase speed"}),
            "cells_per_wavelength": ("k", [r.cells_per_wavelength for r in rows], {"long_name": "cells per wavelength"}),
            "steps": ("k", [r.steps for r in rows], {"long_name": "time steps of the run"}),
        },
        coords={"k": ("k", k, {"units": "m-1", "long_name": "wavenumber"})},
        attrs={"Conventions": "CF-1.10", "source": f"savage_hutter {__version__}",
               "title": str(cfg["scene"].get("name", "dispersion"))},
    )
    return ds


def write_table(rows: list[DispersionRow], cfg: dict, path) -> None:
    """Write the table as CSV or NetCDF (to a temporary name, then renamed into place)."""
    import os
    from pathlib import Path

    from .output import temporary_beside

    path = Path(path)
    tmp = temporary_beside(path)
    if path.suffix == ".nc":
        rows_to_dataset(rows, cfg).to_netcdf(tmp)
    else:
        with open(tmp, "w") as fh:
            fh.write("k,sigma_theory,sigma_measured,c_theory,c_measured,cells_per_wavelength\n")
            for r in rows:
                fh.write(f"{r.wavenumber:.9g},{r.sigma_theory:.9g},{r.sigma_measured:.9g},"
                         f"{r.speed_theory:.9g},{r.speed_measured:.9g},{r.cells_per_wavelength}\n")
    os.chmod(tmp, 0o644)
    os.replace(tmp, path)


def plot_dispersion(rows: list[DispersionRow], cfg: dict, path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .stability import LinearModel

    disp = cfg["dispersion"]
    model = LinearModel.from_tables(cfg["friction"], disp["slope_deg"], cfg["model"])
    h0, u0 = (model.uniform_state(froude=disp["froude"]) if disp["froude"] > 0
              else model.uniform_state(thickness=disp["thickness"]))
    k_meas = np.array([r.wavenumber for r in rows])
    ks = np.geomspace(k_meas.min() / 3, k_meas.max() * 2, 300)
    theory = np.array([model.growth_rate(k, h0, u0) for k in ks])
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4), dpi=120)
    ax1.semilogx(ks, theory[:, 0], "k-", label="linear theory")
    ax1.semilogx(k_meas, [r.sigma_measured for r in rows], "o", color="C3", label="solver")
    ax1.axhline(0, color="0.6", lw=0.8)
    ax1.set_xlabel("k (1/m)")
    ax1.set_ylabel("growth rate sigma (1/s)")
    ax1.legend()
    ax2.semilogx(ks, theory[:, 1], "k-")
    ax2.semilogx(k_meas, [r.speed_measured for r in rows], "o", color="C3")
    ax2.set_xlabel("k (1/m)")
    ax2.set_ylabel("phase speed (m/s)")
    fr = model.froude(h0, u0)
    fig.suptitle(f"{cfg['scene'].get('name', 'dispersion')} (theta = {disp['slope_deg']:g} deg, Fr = {fr:.4g}, "
                 f"{rows[0].cells_per_wavelength} cells per wavelength)")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
