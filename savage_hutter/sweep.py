"""Parameter sweeps on Dask distributed: `savage-hutter sweep SWEEP.toml` (docs/sweep.md).

A sweep file is a base config (a path, or an inline `[base]` table) plus `[[parameters]]`: grids
(`values`) and random distributions (`distribution`), over any config key, and the special key
`release_factor` (a factor on the release thickness, hence on the volume). The members are the
Cartesian product of the grids (the last grid varies fastest), times `samples` random draws per grid
point. Member i draws its random parameters, in file order, from numpy's default_rng([seed, i]), so a
member's values do not depend on the order in which members run.

`run_sweep` validates the sweep file and every member's config (ConfigError naming the key), writes
`members.csv`, and runs the members that are not yet complete on a Dask cluster: a LocalCluster of
`workers` processes with one thread each by default, or an existing scheduler. Each member writes
`<output>/member_NNNN.nc` through `savage_hutter.run`, which writes to a temporary name and renames
into place, so the final name exists only for a finished run. A member is skipped when its file
exists with `status = "ok"` and the same effective config (the file's `config` attribute), so a
re-run resumes an interrupted sweep. A member that fails (a numerical failure, an exception, a lost
worker) is resubmitted up to `retries` times; one that still fails is recorded (summary `status`,
`failed_members`, the log). Every event is appended to `<output>/sweep_log.jsonl`. The ensemble
summary (savage_hutter.ensemble) goes to `<output>/summary.nc`, with an optional PNG and GeoTIFFs.

Dask is imported only here, and only when a sweep runs members.
"""
from __future__ import annotations

import copy
import csv
import itertools
import json
import math
import os
import sys
import time
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .schema import ConfigError, Key, non_negative, positive, validate_table

SWEEP = {
    "name": Key(str, "", "title of the ensemble summary"),
    "base": Key(str, "", "base config file (relative to the sweep file's folder); or an inline [base] table"),
    "output": Key(str, "", "output folder (relative to the working directory); default: the sweep file's stem"),
    "samples": Key(int, 1, "random draws per grid point (members = grid points x samples)", check=positive),
    "seed": Key(int, 0, "seed of the random draws", check=non_negative),
    "retries": Key(int, 2, "resubmissions of a failed member", check=non_negative),
    "workers": Key(int, 2, "worker processes of the LocalCluster", check=positive),
    "threads_per_worker": Key(int, 1, "numba threads per member run (NUMBA_NUM_THREADS of each worker)",
                              check=positive),
}
SUMMARY = {
    "thresholds": Key(list, [0.1, 1.0], "h_max thresholds (m) of the exceedance probabilities"),
    "quantiles": Key(list, [0.05, 0.5, 0.95], "quantiles of h_max and speed_max, in [0, 1]"),
    "runout_threshold": Key(float, 0.01, "h_max (m) above which a cell counts as reached, for the runout",
                            check=positive),
    "path": Key((str, list), "", "polyline for the runout: a .geojson/.shp/.csv file (relative to the sweep "
                "file's folder) or [[x, y], ...]"),
    "png": Key(bool, True, "write summary.png"),
    "geotiff": Key(list, [], "summary variables to export as GeoTIFF beside summary.nc (2D)"),
}
DISTRIBUTIONS = {
    "uniform": {"low": Key(float, doc="lower bound"), "high": Key(float, doc="upper bound")},
    "normal": {"mean": Key(float, doc="mean"), "std": Key(float, doc="standard deviation", check=positive)},
    "lognormal": {"median": Key(float, doc="median", check=positive),
                  "sigma": Key(float, doc="standard deviation of the logarithm", check=positive)},
    "choice": {"options": Key(list, doc="values to choose from"), "weights": Key(list, [], "probabilities")},
}
SUMMARY_FIELDS = ("exceedance_probability", "h_max_quantile", "speed_max_quantile", "h_max_mean", "speed_max_mean", "b")
RELEASE_FACTOR = "release_factor"
FILE_KEYS = {"topography.dem", "release.file", "domain.profile_file", "domain.bed_offset.file", "initial.file"}
SECTIONS = {"sweep", "base", "summary", "parameters"}


@dataclass
class Parameter:
    """One swept key: a grid (`values`) or a distribution (`distribution` and its `arguments`)."""

    key: str
    values: list | None = None
    distribution: str = ""
    arguments: dict = field(default_factory=dict)

    def draw(self, rng: np.random.Generator):
        a = self.arguments
        if self.distribution == "uniform":
            return float(rng.uniform(a["low"], a["high"]))
        if self.distribution == "normal":
            return float(rng.normal(a["mean"], a["std"]))
        if self.distribution == "lognormal":
            return float(a["median"] * math.exp(rng.normal(0.0, a["sigma"])))
        weights = np.asarray(a["weights"], dtype=float) if a["weights"] else None
        return a["options"][int(rng.choice(len(a["options"]), p=weights))]


@dataclass
class Sweep:
    """A validated sweep file: the base config (raw table and its folder), parameters and settings."""

    settings: dict
    summary: dict
    parameters: list[Parameter]
    base: dict
    base_dir: Path
    sweep_dir: Path
    name: str

    @property
    def keys(self) -> list[str]:
        return [p.key for p in self.parameters]


@dataclass
class Member:
    """One member: its index, file stem, parameter values and raw config."""

    index: int
    name: str
    parameters: dict
    config: dict


# ------------------------------------------------------------------------------------------ loading
def load_sweep(source, base_dir: str | Path | None = None) -> Sweep:
    """Read and validate a sweep file (TOML path or dict); raises ConfigError naming the key."""
    if isinstance(source, dict):
        raw = copy.deepcopy(source)
        sweep_dir = Path(base_dir) if base_dir is not None else Path.cwd()
        stem = "sweep"
    else:
        path = Path(source)
        if not path.is_file():
            raise ConfigError(str(path), "file not found")
        try:
            raw = tomllib.loads(path.read_text())
        except tomllib.TOMLDecodeError as exc:
            raise ConfigError(str(path), f"not valid TOML ({exc})") from None
        except UnicodeDecodeError:
            raise ConfigError(str(path), "not a UTF-8 text file") from None
        sweep_dir = path.resolve().parent
        stem = path.stem
    for section in raw:
        if section not in SECTIONS:
            raise ConfigError(section, "unknown section; allowed: " + ", ".join(sorted(SECTIONS)))
    settings = validate_table("sweep", raw.get("sweep", {}), SWEEP)
    summary = _validate_summary(raw.get("summary", {}), sweep_dir)
    if bool(settings["base"]) == ("base" in raw):
        raise ConfigError("sweep.base", "give exactly one of sweep.base (a config file) or an inline [base] table")
    if settings["base"]:
        base_path = Path(settings["base"])
        base_path = base_path if base_path.is_absolute() else sweep_dir / base_path
        if not base_path.is_file():
            raise ConfigError("sweep.base", f"{base_path}: file not found")
        try:
            base = tomllib.loads(base_path.read_text())
        except tomllib.TOMLDecodeError as exc:
            raise ConfigError("sweep.base", f"{base_path}: not valid TOML ({exc})") from None
        base_dir_ = base_path.resolve().parent
    else:
        if not isinstance(raw["base"], dict):
            raise ConfigError("base", "must be a table (a full config)")
        base, base_dir_ = copy.deepcopy(raw["base"]), sweep_dir
    parameters = _validate_parameters(raw.get("parameters", []), settings)
    settings["output"] = settings["output"] or stem
    return Sweep(settings, summary, parameters, base, base_dir_, sweep_dir, settings["name"] or stem)


def _validate_summary(table, sweep_dir: Path) -> dict:
    out = validate_table("summary", table, SUMMARY)
    for name, low, high in (("thresholds", 0.0, math.inf), ("quantiles", 0.0, 1.0)):
        values = out[name]
        if not values:
            raise ConfigError(f"summary.{name}", "must not be empty")
        for i, v in enumerate(values):
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not (low <= v <= high):
                raise ConfigError(f"summary.{name}[{i}]", f"got {v!r}; must be a number in [{low:g}, {high:g}]")
        if len(set(values)) != len(values):
            raise ConfigError(f"summary.{name}", "values must be distinct")
        out[name] = [float(v) for v in values]
    if isinstance(out["path"], str) and out["path"]:
        p = Path(out["path"])
        out["path"] = str(p if p.is_absolute() else sweep_dir / p)
    from .hazard import read_polyline

    out["polyline"] = read_polyline(out["path"], "summary.path") if out["path"] else None
    for i, name in enumerate(out["geotiff"]):
        if name not in SUMMARY_FIELDS:
            raise ConfigError(f"summary.geotiff[{i}]", f"got {name!r}; allowed: " + ", ".join(SUMMARY_FIELDS))
    return out


def _validate_parameters(table, settings) -> list[Parameter]:
    if not isinstance(table, list) or not all(isinstance(t, dict) for t in table):
        raise ConfigError("parameters", "must be an array of tables: [[parameters]] key = ..., values = [...]")
    params = []
    seen = set()
    for i, item in enumerate(table):
        where = f"parameters[{i}]"
        key = item.get("key")
        if not isinstance(key, str) or not key or (key != RELEASE_FACTOR and "." not in key):
            raise ConfigError(f"{where}.key", f"got {key!r}; must be a config key SECTION.KEY (e.g. friction.delta_deg) "
                                              f"or {RELEASE_FACTOR!r}")
        if key in seen:
            raise ConfigError(f"{where}.key", f"{key} is swept twice")
        seen.add(key)
        rest = {k: v for k, v in item.items() if k != "key"}
        if "values" in rest:
            if "distribution" in rest or len(rest) > 1:
                extra = sorted(set(rest) - {"values"})
                raise ConfigError(f"{where}.{extra[0]}", "a grid takes only key and values")
            values = rest["values"]
            if not isinstance(values, list) or not values:
                raise ConfigError(f"{where}.values", "must be a non-empty array")
            params.append(Parameter(key, values=list(values)))
            continue
        kind = rest.pop("distribution", None)
        if kind is None:
            raise ConfigError(where, "give values = [...] (a grid) or distribution = "
                              + " | ".join(f'"{d}"' for d in DISTRIBUTIONS))
        if not isinstance(kind, str) or kind not in DISTRIBUTIONS:
            raise ConfigError(f"{where}.distribution", f"got {kind!r}; allowed: "
                              + ", ".join(f'"{d}"' for d in DISTRIBUTIONS))
        args = validate_table(where, rest, DISTRIBUTIONS[kind])
        if kind == "uniform" and not args["low"] < args["high"]:
            raise ConfigError(f"{where}.high", f"got {args['high']!r}; must be greater than low = {args['low']!r}")
        if kind == "choice":
            if not args["options"]:
                raise ConfigError(f"{where}.options", "must not be empty")
            w = args["weights"]
            if w and (len(w) != len(args["options"]) or any(isinstance(x, bool) or not isinstance(x, (int, float))
                                                            or x < 0 for x in w) or not math.isclose(sum(w), 1.0)):
                raise ConfigError(f"{where}.weights", "must hold one probability >= 0 per option, summing to 1")
        params.append(Parameter(key, distribution=kind, arguments=args))
    if settings["samples"] > 1 and not any(p.distribution for p in params):
        raise ConfigError("sweep.samples", f"got {settings['samples']}; more than 1 needs a parameter with a distribution")
    return params


# ------------------------------------------------------------------------------------------ members
def _set(raw: dict, key: str, value) -> None:
    node = raw
    parts = key.split(".")
    for part in parts[:-1]:
        node = node.setdefault(part, {})
        if not isinstance(node, dict):
            raise ConfigError(key, f"{part} is not a table")
    node[parts[-1]] = value


def _release_factor(raw: dict, factor, base_dir: Path, where: str) -> None:
    """Multiply the release thickness of a raw config by `factor` (see docs/sweep.md)."""
    if isinstance(factor, bool) or not isinstance(factor, (int, float)) or not factor > 0:
        raise ConfigError(where, f"got {factor!r}; {RELEASE_FACTOR} must be a number > 0")
    factor = float(factor)
    if "initial" in raw:  # 1D
        table = raw["initial"]
        for name in ("thickness", "height"):
            if name in table:
                table[name] = float(table[name]) * factor
                return
        raise ConfigError(where, "the 1D initial state has no thickness or height to scale")
    table = raw.get("release")
    if not isinstance(table, dict):
        raise ConfigError(where, "the base config has no [release] table")
    for name in ("thickness", "height"):
        if name in table:
            table[name] = float(table[name]) * factor
            return
    file = table.get("file")
    if not file:
        raise ConfigError(where, "the release has no thickness, height or file to scale")
    path = Path(file) if Path(file).is_absolute() else base_dir / file
    if path.suffix.lower() in (".shp", ".geojson", ".json"):
        from topography.errors import TerrainError
        from topography.vector import read_polygons

        try:
            features = read_polygons(path, "release.file").features
        except TerrainError as exc:
            raise ConfigError(exc.key, exc.message) from None
        attribute = table.get("attribute", "thickness")
        values = {f.properties.get(attribute) for f in features}
        if len(values) != 1 or not isinstance(next(iter(values)), (int, float)):
            raise ConfigError(where, f"{path}: the polygons' {attribute!r} values {sorted(map(str, values))} are not "
                                     "one number; give release.thickness in the base config")
        table["thickness"] = float(next(iter(values))) * factor
    else:
        table["scale"] = float(table.get("scale", 1.0)) * factor


def members(sweep: Sweep) -> list[Member]:
    """The members of a sweep in index order (module docstring), with their raw configs."""
    grids = [p for p in sweep.parameters if p.values is not None]
    randoms = [p for p in sweep.parameters if p.values is None]
    points = list(itertools.product(*[p.values for p in grids]))
    total = len(points) * sweep.settings["samples"]
    width = max(4, len(str(total - 1)))
    out = []
    index = 0
    for point in points:
        for _ in range(sweep.settings["samples"]):
            values = dict(zip([p.key for p in grids], point))
            rng = np.random.default_rng([sweep.settings["seed"], index])
            for p in randoms:
                values[p.key] = p.draw(rng)
            ordered = {p.key: values[p.key] for p in sweep.parameters}
            out.append(Member(index, f"member_{index:0{width}d}", ordered, _member_config(sweep, ordered)))
            index += 1
    return out


def _member_config(sweep: Sweep, values: dict) -> dict:
    raw = copy.deepcopy(sweep.base)
    factor = None
    for i, (key, value) in enumerate(values.items()):
        if key == RELEASE_FACTOR:
            factor = (value, f"parameters[{i}]")
            continue
        if key in FILE_KEYS and isinstance(value, str) and not Path(value).is_absolute():
            value = str((sweep.sweep_dir / value).resolve())
        _set(raw, key, value)
    if factor is not None:
        _release_factor(raw, factor[0], sweep.base_dir, factor[1])
    output = raw.setdefault("output", {})
    if not isinstance(output, dict):
        raise ConfigError("output", "must be a table")
    output["path"] = ""
    output["plots"] = []
    return raw


def validate_members(sweep: Sweep, items: list[Member]) -> dict[int, str]:
    """Validate every member's config and build the scene of each distinct terrain/release file choice
    (as `savage-hutter check` does); returns the expected `config` attribute (TOML) per member index.
    A ConfigError names the parameter and the member."""
    from topography.errors import TerrainError

    from .config import load_config

    expected = {}
    checked = set()
    for m in items:
        try:
            cfg = load_config(m.config, base_dir=sweep.base_dir)
        except ConfigError as exc:
            raise ConfigError(exc.key, f"{exc.message} (member {m.index}: {_describe(m.parameters)})") from None
        expected[m.index] = cfg.to_toml()
        signature = json.dumps({s: {k: v for k, v in cfg.get(s, {}).items() if k not in ("thickness", "height", "scale")}
                                for s in ("topography", "release", "domain")}, sort_keys=True, default=str)
        if signature in checked:
            continue
        checked.add(signature)
        try:
            from .runner import build_scene

            build_scene(cfg)  # the scene the member's run steps, of whatever scene type
        except (ConfigError, TerrainError) as exc:
            raise ConfigError(exc.key, f"{exc.message} (member {m.index}: {_describe(m.parameters)})") from None
    return expected


def _describe(values: dict) -> str:
    return ", ".join(f"{k} = {v!r}" for k, v in values.items()) or "the base config"


# ------------------------------------------------------------------------------------ one member run
def run_member(config: dict, base_dir: str, path: str, threads: int = 1) -> dict:
    """Run one member on a worker: validate `config` against `base_dir`, set numba's thread count, run
    it into `path` (temporary name, renamed into place) and return {status, steps, wall_time_s, pid,
    host, numba_threads (this member's), numba_pool (the worker's NUMBA_NUM_THREADS)}. A numerical failure returns its status (the file is kept, marked failed);
    other errors propagate to the client, which counts them as failed attempts."""
    import socket

    import numba

    from .config import load_config
    from .runner import RunFailed, run

    numba.set_num_threads(max(1, min(int(threads), numba.config.NUMBA_NUM_THREADS)))
    cfg = load_config(config, base_dir=base_dir)
    start = time.perf_counter()
    try:
        ds = run(cfg, output=path, quiet=True)
        status, steps = ds.attrs["status"], int(ds.attrs["steps"])
    except RunFailed as exc:
        status = str(exc)
        steps = int(exc.dataset.attrs.get("steps", -1)) if exc.dataset is not None else -1
    return {"status": status, "steps": steps, "wall_time_s": time.perf_counter() - start, "pid": os.getpid(),
            "host": socket.gethostname(), "numba_threads": int(numba.get_num_threads()),
            "numba_pool": int(numba.config.NUMBA_NUM_THREADS)}


def member_complete(path: Path, expected_config: str) -> bool:
    """True when `path` holds a finished member run (status "ok") of exactly this config."""
    if not path.is_file():
        return False
    import netCDF4

    try:
        with netCDF4.Dataset(path) as nc:
            return getattr(nc, "status", "") == "ok" and getattr(nc, "config", None) == expected_config
    except OSError:
        return False


# --------------------------------------------------------------------------------------------- driver
@dataclass
class SweepResult:
    """What a sweep did: the member records, the summary dataset and the files written."""

    records: list[dict]
    summary: object
    output: Path
    computed: list[int]
    skipped: list[int]
    failed: list[int]


class _Log:
    """Append-only JSON-lines event log of a sweep (one object per line)."""

    def __init__(self, path: Path):
        self.path = path

    def write(self, **event) -> None:
        event = {"time": time.strftime("%Y-%m-%dT%H:%M:%S%z"), **event}
        with self.path.open("a") as handle:
            handle.write(json.dumps(event, default=str) + "\n")
            handle.flush()
            os.fsync(handle.fileno())


def _write_members_csv(path: Path, sweep: Sweep, items: list[Member]) -> None:
    tmp = path.with_name(f".{path.name}.part")
    with tmp.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["member", "file", *sweep.keys])
        for m in items:
            writer.writerow([m.index, f"{m.name}.nc", *[m.parameters[k] for k in sweep.keys]])
    tmp.replace(path)


def _progress(enabled: bool, total: int, initial: int):
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=total, initial=initial, unit="member", desc="sweep", file=sys.stderr)


def _client(scheduler: str | None, workers: int, threads: int):
    """(client, cluster or None): a connection to `scheduler`, or a LocalCluster of `workers`
    single-threaded processes whose numba pool has `threads` threads."""
    import logging

    from distributed import Client, LocalCluster

    if scheduler:
        try:
            client = Client(scheduler, timeout="30s")
        except OSError as exc:
            raise ConfigError("--scheduler", f"cannot connect to {scheduler} ({exc})") from None
        try:
            client.wait_for_workers(1, timeout=120)
        except TimeoutError:
            client.close()
            raise ConfigError("--scheduler", f"no worker joined {scheduler} within 120 s; start workers with "
                              f"`dask worker {scheduler} --nthreads 1`") from None
        return client, None
    env = {"NUMBA_NUM_THREADS": str(threads), "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
           "OPENBLAS_NUM_THREADS": "1"}
    # the workers' own log lines go to our stderr: at ERROR level, a heartbeat that races the cluster's shutdown
    # ("Failed to communicate with scheduler during heartbeat") broke the CLI's one-line error; member failures
    # reach us through their futures (sweep_log.jsonl), so only CRITICAL passes
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None,
                           silence_logs=logging.CRITICAL, env=env)
    return Client(cluster), cluster


def run_sweep(source, output: str | Path | None = None, scheduler: str | None = None, workers: int | None = None,
              quiet: bool = True, base_dir: str | Path | None = None) -> SweepResult:
    """Run a sweep (module docstring); returns a SweepResult. Raises ConfigError for bad input and
    KeyboardInterrupt after cancelling the members in flight (finished members are kept)."""
    sweep = load_sweep(source, base_dir)
    items = members(sweep)
    expected = validate_members(sweep, items)
    out_dir = Path(output) if output else Path(sweep.settings["output"])
    out_dir.mkdir(parents=True, exist_ok=True)
    log = _Log(out_dir / "sweep_log.jsonl")
    _write_members_csv(out_dir / "members.csv", sweep, items)
    records = {m.index: {"index": m.index, "name": m.name, "parameters": m.parameters,
                         "file": out_dir / f"{m.name}.nc", "status": "pending", "attempts": 0} for m in items}
    todo, skipped = [], []
    for m in items:
        if member_complete(records[m.index]["file"], expected[m.index]):
            records[m.index]["status"] = "ok"
            skipped.append(m.index)
            log.write(event="skipped", member=m.index, reason="complete file with the same config")
        else:
            for stale in out_dir.glob(f".{m.name}.nc.*.part"):
                stale.unlink(missing_ok=True)
            todo.append(m)
    log.write(event="start", members=len(items), to_run=len(todo), skipped=len(skipped),
              scheduler=scheduler or f"LocalCluster({workers or sweep.settings['workers']})")
    computed, failed = [], []
    if todo:
        computed, failed = _dispatch(sweep, todo, records, out_dir, log, scheduler,
                                     workers or sweep.settings["workers"], quiet, len(items), len(skipped))
    summary = _summarise(sweep, items, records, out_dir)
    log.write(event="finished", computed=len(computed), skipped=len(skipped), failed=failed)
    return SweepResult([records[m.index] for m in items], summary, out_dir, computed, skipped, failed)


def _dispatch(sweep, todo, records, out_dir, log, scheduler, workers, quiet, total, done):
    """Submit the members, resubmit failures up to `retries` times, and record the outcome."""
    from distributed import as_completed

    threads = sweep.settings["threads_per_worker"]
    retries = sweep.settings["retries"]
    client, cluster = _client(scheduler, workers, threads)
    bar = _progress(not quiet and sys.stderr.isatty(), total, done)
    computed, failed = [], []
    futures = {}

    def submit(m):
        record = records[m.index]
        record["attempts"] += 1
        future = client.submit(run_member, m.config, str(sweep.base_dir), str(record["file"]), threads,
                               key=f"{m.name}-attempt{record['attempts']}-{os.getpid()}-{time.time_ns()}",
                               pure=False, retries=0)
        futures[future] = m
        return future

    try:
        queue = as_completed([submit(m) for m in todo])
        for future in queue:
            m = futures.pop(future)
            record = records[m.index]
            try:
                result = dict(future.result())
                status = result.pop("status")
            except Exception as exc:  # noqa: BLE001 - any task or worker failure counts as a failed attempt
                result, status = {}, f"failed: {type(exc).__name__}: {exc}"
            if status == "ok":
                record["status"] = "ok"
                computed.append(m.index)
                log.write(event="computed", member=m.index, attempt=record["attempts"], status=status, **result)
            elif record["attempts"] <= retries:
                log.write(event="retry", member=m.index, attempt=record["attempts"], status=status, **result)
                queue.add(submit(m))
                continue
            else:
                record["status"] = status
                failed.append(m.index)
                log.write(event="failed", member=m.index, attempt=record["attempts"], status=status, **result)
            if bar is not None:
                bar.update(1)
    except KeyboardInterrupt:
        for future in list(futures):
            future.cancel()
        log.write(event="interrupted", pending=sorted(m.index for m in futures.values()))
        raise
    finally:
        if bar is not None:
            bar.close()
        client.close()
        if cluster is not None:
            cluster.close()
    return computed, failed


def _summarise(sweep: Sweep, items, records, out_dir: Path):
    from .ensemble import summarise, write_summary

    s = sweep.summary
    ds = summarise([records[m.index] for m in items], s["thresholds"], s["quantiles"], s["runout_threshold"],
                   s["polyline"], sweep.name, sweep.keys)
    target = write_summary(ds, out_dir / "summary.nc")
    if s["png"] and ds.attrs["members_ok"] > 0:
        from .hazard import summary_png

        summary_png(ds, out_dir / "summary.png", s["polyline"])
    if s["geotiff"]:
        from .hazard import export_geotiffs

        export_geotiffs(ds, target, s["geotiff"])
    return ds
