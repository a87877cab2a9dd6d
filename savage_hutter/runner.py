"""One run: config -> scene -> stepper -> output writer (CONTRACT.md, `savage_hutter.run`).

The time loop visits the frame times in order; between two frames the kernel runs in chunks of a few
million cell-updates so that a progress bar and Ctrl-C respond quickly. Every frame is written as soon
as it is reached. A numerical failure (a non-finite value, or a negative thickness that halving the step
does not cure) or an interrupt closes the file with `status = "failed: ..."`, keeping the frames so far,
and raises `RunFailed` (or re-raises KeyboardInterrupt).
"""
from __future__ import annotations

import signal
import sys
import tempfile
import threading
import time as _time
from pathlib import Path

import numpy as np

from .config import Config, load_config
from .core import chute1d as kernels
from .grids.chute1d import Chute


class RunFailed(RuntimeError):
    """The run stopped on a numerical failure; `dataset` holds what was written up to then."""

    def __init__(self, message: str, dataset=None):
        super().__init__(message)
        self.dataset = dataset


_STATUS_TEXT = {
    kernels.STATUS_NONFINITE: "non-finite value in the solution",
    kernels.STATUS_NEGATIVE: "negative thickness that step halving could not cure",
}


def frame_times(output: dict, t_end: float) -> np.ndarray:
    """Times of the saved frames: 0, the requested times (or every `every` s) and t_end."""
    if output["times"]:
        times = [0.0] + list(output["times"]) + [t_end]
    elif output["every"] > 0:
        count = int(np.floor(t_end / output["every"] + 1e-9))
        times = [k * output["every"] for k in range(count + 1)] + [t_end]
    else:
        times = [0.0, t_end]
    return np.unique(np.round(np.asarray(times, dtype=float), 12))


def _progress(enabled: bool, total: float):
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=total, unit="s", unit_scale=False, desc="simulated time", file=sys.stderr,
                bar_format="{l_bar}{bar}| {n:.3g}/{total:.3g} s [{elapsed}<{remaining}]")


def uses_model(cfg: Config) -> bool:
    """True for a scene that a model's scene class runs (savage_hutter.models.scene_class): [scene] equations
    other than "saint_venant", or a Saint-Venant scene with [erosion]."""
    return cfg["scene"]["equations"] != "saint_venant" or bool(cfg.get("erosion"))


def build_scene(cfg: Config):
    """The scene object that `run(cfg)` steps, built (geometry, initial state, files read) but not advanced:
    the model's scene class, the 2D raster or the 1D chute, by the same dispatch as `run`. `savage-hutter
    check` and `sweep --check` build it to validate a config; raises ConfigError (or TerrainError)."""
    if uses_model(cfg):
        from .models import scene_class

        return scene_class(cfg).from_config(cfg)
    if cfg["scene"]["dimension"] == 2:
        from .grids.raster2d import scene_from_config

        return scene_from_config(cfg)[0]
    return Chute.from_config(cfg)


def run(config, output: str | Path | None = None, overrides=(), quiet: bool = True):
    """Run a scene; see CONTRACT.md. Returns the xarray.Dataset that is (or would be) written."""
    cfg = config if isinstance(config, Config) else load_config(config, overrides)
    if uses_model(cfg):
        return run_model(cfg, output, quiet)
    if cfg["scene"]["dimension"] == 2:
        return run_2d(cfg, output, quiet)
    chute = Chute.from_config(cfg)
    path, scratch, target = _output_path(cfg, output)
    from .output import chute_writer

    attrs = {"title": cfg["scene"]["name"], "config": cfg.to_toml(), "cells": int(chute.x.size)}
    carries_a = chute.carries_order_parameter
    writer = chute_writer(path, chute.x, chute.bed_offset, attrs, cfg["output"]["precision"],
                          cfg["scene"]["release_time"], ("A",) if carries_a else ())

    def frame():
        extra = {"A": chute.order_parameter} if carries_a else {}
        writer.write_frame(chute.time, h=chute.thickness, u=chute.velocity, volume=chute.volume(), **extra)

    failure, interrupted, wall = _drive(chute, cfg, chute.x.size, quiet, frame, writer)
    extra = {"steps": int(chute.steps), "wall_time_s": wall,
             "mass_in_left": float(chute.budget[0]), "mass_out_right": float(chute.budget[1])}
    status = failure or "ok"
    writer.close(status, {"h_max": chute.h_max[chute.interior], "speed_max": chute.speed_max[chute.interior]}, extra)
    return _finish(path, scratch, target, cfg["output"]["plots"], status, failure, interrupted)


def run_2d(cfg: Config, output=None, quiet: bool = True):
    """A raster (dimension = 2) run: the same frame loop, file handling and failure semantics as 1D, plus the
    stop at rest ([time] rest_fraction), the peak fields and the CF grid_mapping of the DEM's CRS."""
    from .core import raster2d as k2d
    from .grids.raster2d import scene_from_config
    from .output import raster_writer

    sim, terrain = scene_from_config(cfg)
    path, scratch, target = _output_path(cfg, output)
    attrs = {"title": cfg["scene"]["name"], "config": cfg.to_toml(), "cells": int(sim.open_cells.sum())}
    mapping = _grid_mapping(terrain, attrs)
    out_cfg = cfg["output"]
    writer = raster_writer(path, sim.x, sim.y, sim.z, attrs, out_cfg["precision"], cfg["scene"]["release_time"],
                           mapping, out_cfg["arrival_threshold"])

    def frame():
        writer.write_frame(sim.time, h=sim.thickness, u=sim.velocity_x, v=sim.velocity_y, volume=sim.volume(),
                           kinetic_energy=sim.kinetic_energy())

    failure, interrupted, wall = _drive(sim, cfg, int(sim.open_cells.sum()), quiet, frame, writer,
                                        at_rest=k2d.STATUS_AT_REST)
    status = failure or "ok"
    peaks = {"h_max": sim.h_max, "speed_max": sim.speed_max, "pressure_max": sim.pressure_max,
             "arrival_time": sim.arrival_time, "deposit": sim.thickness}
    extra = {"steps": int(sim.steps), "wall_time_s": wall,
             "end_time_s": float(sim.time), "stopped_at_rest": int(sim.at_rest),
             "kinetic_energy_peak": float(sim.energy[1]),
             "mass_out_west": float(sim.budget[0]), "mass_out_east": float(sim.budget[1]),
             "mass_out_south": float(sim.budget[2]), "mass_out_north": float(sim.budget[3])}
    writer.close(status, peaks, extra)
    return _finish(path, scratch, target, out_cfg["plots"], status, failure, interrupted)


def run_model(cfg: Config, output=None, quiet: bool = True):
    """A scene with optional physics ([scene] equations = "order_parameter" | "two_layer_kinematic", or a
    Saint-Venant scene with [erosion]): the scene class of its model (savage_hutter.models.scene_class) runs in
    the same frame loop and writes every field its `frame()` returns (h, u, [v,] A or static_thickness and b)."""
    from .models import scene_class
    from .output import model_writer

    sim = scene_class(cfg).from_config(cfg)
    path, scratch, target = _output_path(cfg, output)
    first = sim.frame()
    attrs = {"title": cfg["scene"]["name"], "config": cfg.to_toml(), "cells": int(np.size(first["h"]))}
    terrain = getattr(sim, "terrain", None)  # a DEM scene (2D Saint-Venant with [erosion])
    mapping = _grid_mapping(terrain, attrs) if terrain is not None else None
    writer = model_writer(path, sim.x, getattr(sim, "y", None), first, getattr(sim, "variable_info", {}),
                          attrs, cfg["output"]["precision"], cfg["scene"]["release_time"], tuple(sim.peaks()),
                          mapping)

    def frame():
        writer.write_frame(sim.time, volume=sim.volume(), **sim.frame())

    failure, interrupted, wall = _drive(sim, cfg, attrs["cells"], quiet, frame, writer)
    status = failure or "ok"
    writer.close(status, sim.peaks(), {"steps": int(sim.steps), "wall_time_s": wall})
    return _finish(path, scratch, target, cfg["output"]["plots"], status, failure, interrupted)


def _grid_mapping(terrain, attrs: dict):
    """The CF grid_mapping of the DEM's CRS (None without one, or for a CRS CF cannot express); records the
    CRS in `attrs["crs"]`."""
    if terrain.crs is None:
        return None
    attrs["crs"] = str(terrain.crs if isinstance(terrain.crs, str) else terrain.crs_wkt)
    try:
        return terrain.cf_grid_mapping()
    except Exception:  # noqa: BLE001 - a CRS that cannot be expressed in CF: write no grid_mapping
        return None


def _output_path(cfg: Config, output):
    """(path written, scratch folder or None, target or None): a run with no output path writes to a scratch
    file that `_finish` removes after loading it."""
    target = Path(output) if output else (Path(cfg["output"]["path"]) if cfg["output"]["path"] else None)
    if target is not None:
        return target, None, target
    scratch = tempfile.TemporaryDirectory(prefix="savage_hutter_")
    return Path(scratch.name) / "run.nc", scratch, None


class _CountedSigint:
    """Ctrl-C (SIGINT) during `_drive`, kept as a count: `check` raises KeyboardInterrupt once one came.

    Python's default handler raises KeyboardInterrupt wherever the main thread is, and library code with a bare
    `except:` swallows it there: netCDF4's writer has several on the path of every frame (`utils._find_dim`,
    `_is_int`, `Variable.__getattr__` behind `hasattr`), so a run that spends much of its time writing frames
    ignored a Ctrl-C now and then and ran on. Counted here, the interrupt takes effect at the next chunk or frame
    whatever caught it; a second Ctrl-C also raises at once, as before. As a context manager it serves SIGINT
    inside the block only where Python's default handler is the current one and this is the main thread (a
    caller's own handler, or SIGINT ignored, is left alone)."""

    def __init__(self):
        self.count = 0
        self.installed = False

    def _handler(self, signum, frame):
        self.count += 1
        if self.count > 1:
            raise KeyboardInterrupt

    def check(self):
        if self.count:
            raise KeyboardInterrupt

    def __enter__(self):
        self.installed = (threading.current_thread() is threading.main_thread()
                          and signal.getsignal(signal.SIGINT) is signal.default_int_handler)
        if self.installed:
            signal.signal(signal.SIGINT, self._handler)
        return self

    def __exit__(self, *exc):
        if self.installed:
            signal.signal(signal.SIGINT, signal.default_int_handler)
        return False


def _drive(sim, cfg: Config, cells: int, quiet: bool, frame, writer, at_rest: int | None = None):
    """Advance `sim` through the frame times, calling `frame()` at each; chunks of ~3 M cell-updates keep the
    progress bar and Ctrl-C responsive. Returns (failure text or None, interrupted, wall time in s).

    A scene that reports `at_rest` (the 2D stop at rest) ends the run after writing that frame. An exception
    from the writer or the scene removes the partial file and propagates."""
    t_end = cfg["time"]["t_end"]
    chunk = max(1, int(3_000_000 // max(cells, 1)))
    max_steps = cfg["numerics"]["max_steps"]
    bar = _progress(not quiet and sys.stderr.isatty(), t_end)
    failure = None
    interrupted = False
    wall0 = _time.perf_counter()
    try:
        with _CountedSigint() as interrupt:
            for t_frame in frame_times(cfg["output"], t_end):
                code = kernels.STATUS_OK
                while sim.time < t_frame:
                    before = sim.time
                    code = sim.advance(float(t_frame), min(chunk, max_steps - sim.steps))
                    if bar is not None:
                        bar.update(sim.time - before)
                    interrupt.check()
                    failure = _failure(code, sim, max_steps)
                    if failure or code == at_rest:
                        break
                if failure:
                    break
                frame()
                interrupt.check()
                if code == at_rest:
                    break
    except KeyboardInterrupt:
        interrupted = True
        failure = f"failed: interrupted at t = {sim.time:.6g} s after {sim.steps} steps"
    except BaseException:
        writer.abandon()
        raise
    finally:
        if bar is not None:
            bar.close()
    return failure, interrupted, float(_time.perf_counter() - wall0)


def _failure(code: int, sim, max_steps: int) -> str | None:
    """The status text of a chunk that failed numerically or used up numerics.max_steps, else None.

    Both drivers share the status codes of core.chute1d (core.raster2d adds STATUS_AT_REST)."""
    if code in _STATUS_TEXT:
        return f"failed: {_STATUS_TEXT[code]} at t = {sim.time:.6g} s after {sim.steps} steps"
    if code == kernels.STATUS_STEP_LIMIT and sim.steps >= max_steps:
        return f"failed: numerics.max_steps = {max_steps} reached at t = {sim.time:.6g} s"
    return None


def _finish(path: Path, scratch, target, plots, status: str, failure, interrupted: bool):
    """Load the closed file, drop the scratch folder, write the plots, and raise for a failed run."""
    import xarray as xr

    with xr.open_dataset(path, decode_times=False) as ds:
        dataset = ds.load()
    if scratch is not None:
        scratch.cleanup()
    if plots and target is not None:
        from .plots import write_plots

        write_plots(dataset, target, plots)
    if interrupted:
        raise KeyboardInterrupt(status)
    if failure:
        raise RunFailed(status, dataset)
    return dataset
