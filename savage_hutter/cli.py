"""Command line: `savage-hutter run|check CONFIG.toml` (CONTRACT.md, "Commands"), `sweep SWEEP.toml`
(docs/sweep.md) and `hazard RUN.nc` (docs/hazard.md).

Exit codes: 0 success; 2 bad input, with one line `error: <key or file>: <what is wrong>` on stderr and
no traceback; 1 a run that failed numerically or was interrupted (its output is kept and marked failed).
"""
from __future__ import annotations

import argparse
import sys


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="savage-hutter", description="Depth-averaged granular flow solver")
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run one scene and write its NetCDF file and plots")
    run.add_argument("config", help="TOML config file")
    run.add_argument("--output", help="NetCDF file to write (overrides output.path)")
    run.add_argument("--set", dest="overrides", action="append", default=[], metavar="SECTION.KEY=VALUE",
                     help="override a config key; the value is parsed as TOML")
    run.add_argument("--quiet", action="store_true", help="no progress bar")
    disp = sub.add_parser("dispersion", help="roll-wave dispersion runs against linear theory")
    disp.add_argument("config", help="TOML config with a [dispersion] section")
    disp.add_argument("--output", help="table to write (.csv or .nc; overrides output.path)")
    disp.add_argument("--quiet", action="store_true")
    fp = sub.add_parser("fingerprint", help="front-speed fingerprints against analytic or stored references")
    fp.add_argument("names", nargs="*", metavar="NAME", help="fingerprints to run (default: all)")
    fp.add_argument("--suite", default="experiments/fingerprints/suite.toml", help="suite file")
    fp.add_argument("--quick", action="store_true", help="the reduced size that the tests run")
    fp.add_argument("--update", action="store_true", help="rewrite the stored references and print the diff")
    check = sub.add_parser("check", help="validate a config without running it")
    check.add_argument("config", help="TOML config file")
    check.add_argument("--set", dest="overrides", action="append", default=[], metavar="SECTION.KEY=VALUE")
    sweep = sub.add_parser("sweep", help="run an ensemble of members on Dask and write its summary")
    sweep.add_argument("sweep", help="sweep file (TOML): a base config and [[parameters]]")
    sweep.add_argument("--scheduler", metavar="ADDRESS", help="an existing Dask scheduler (default: a LocalCluster)")
    sweep.add_argument("--workers", type=int, metavar="N", help="LocalCluster worker processes (overrides sweep.workers)")
    sweep.add_argument("--output", metavar="DIR", help="output folder (overrides sweep.output)")
    sweep.add_argument("--check", action="store_true", help="validate the sweep file and every member, run nothing")
    sweep.add_argument("--quiet", action="store_true", help="no progress bar and no report")
    hazard = sub.add_parser("hazard", help="runout, alpha angle, GeoTIFFs and a PNG of a run or an ensemble summary")
    hazard.add_argument("netcdf", help="a run's NetCDF file, or a sweep's summary.nc")
    hazard.add_argument("--path", metavar="LINE", help="polyline for the runout (.geojson, .shp or .csv x,y)")
    hazard.add_argument("--threshold", type=float, default=None, metavar="M",
                        help="h_max (m) above which a cell counts as reached (default 0.01)")
    hazard.add_argument("--geotiff", nargs="+", default=[], metavar="FIELD",
                        help="write FIELD as <stem>_<FIELD>.tif beside the NetCDF (e.g. h_max speed_max)")
    hazard.add_argument("--png", action="store_true", help="write <stem>_hazard.png")
    hazard.add_argument("--json", action="store_true", help="print the runout as JSON")
    return parser


def _fail(key: str, message: str) -> int:
    print(f"error: {key}: {message}", file=sys.stderr)
    return 2


def _dispersion(args) -> int:
    from pathlib import Path

    from .dispersion import load_dispersion_config, plot_dispersion, run_dispersion, write_table

    cfg = load_dispersion_config(args.config)
    output = Path(args.output or cfg["output"]["path"])
    if output.suffix not in (".csv", ".nc"):
        return _fail("--output", f"got {str(output)!r}; must end in .csv or .nc")
    try:
        rows = run_dispersion(cfg)
    except (RuntimeError, ValueError) as exc:
        print(f"error: dispersion run failed: {exc}", file=sys.stderr)
        return 1
    write_table(rows, cfg, output)
    if cfg["output"]["plot"]:
        plot_dispersion(rows, cfg, output.with_suffix(".png"))
    if not args.quiet:
        print("k (1/m)   sigma theory  sigma run   c theory  c run   (1/s, m/s)")
        for r in rows:
            print(f"{r.wavenumber:8.4g}  {r.sigma_theory:11.5f} {r.sigma_measured:11.5f} "
                  f"{r.speed_theory:9.5f} {r.speed_measured:8.5f}")
        from .dispersion import measured_cutoff

        k_c = measured_cutoff(rows)
        if k_c == k_c:
            print(f"measured cut-off k_c = {k_c:.5g} 1/m")
        print(f"wrote {output}")
    return 0


def _fingerprint(args) -> int:
    from .fingerprints import report, run_suite

    try:
        results, diff = run_suite(args.suite, names=tuple(args.names), quick=args.quick, update=args.update)
    except RuntimeError as exc:
        print(f"error: fingerprint run failed: {exc}", file=sys.stderr)
        return 1
    for line in report(results):
        print(line)
    for line in diff:
        print("updated " + line)
    failed = [r.name for r in results if not r.ok]
    if failed:
        print(f"error: {len(failed)} fingerprint(s) deviate: {', '.join(failed)}", file=sys.stderr)
        return 1
    print(f"all {len(results)} fingerprints match")
    return 0


def _sweep(args) -> int:
    if args.workers is not None and args.workers < 1:
        return _fail("--workers", f"got {args.workers}; must be >= 1")
    if args.workers is not None and args.scheduler:
        return _fail("--workers", "only used with a LocalCluster; an existing scheduler (--scheduler) has its own workers")
    from .sweep import load_sweep, members, run_sweep, validate_members

    if args.check:
        sweep = load_sweep(args.sweep)
        items = members(sweep)
        validate_members(sweep, items)
        print(f"ok: {args.sweep}: {len(items)} members")
        return 0
    try:
        result = run_sweep(args.sweep, output=args.output, scheduler=args.scheduler, workers=args.workers,
                           quiet=args.quiet)
    except KeyboardInterrupt:
        print("error: sweep interrupted; finished members are kept, re-run the same command to resume",
              file=sys.stderr)
        return 1
    if not args.quiet:
        print(f"{len(result.records)} members: {len(result.computed)} computed, {len(result.skipped)} skipped "
              f"(already complete), {len(result.failed)} failed; wrote {result.output / 'summary.nc'}")
    if result.failed:
        names = ", ".join(result.records[i]["name"] for i in result.failed)
        print(f"error: {len(result.failed)} member(s) failed after all retries: {names} "
              f"(see {result.output / 'sweep_log.jsonl'})", file=sys.stderr)
        return 1
    return 0


def _hazard(args) -> int:
    import json
    from pathlib import Path

    import numpy as np
    import xarray as xr

    from . import hazard

    path = Path(args.netcdf)
    if not path.is_file():
        return _fail(str(path), "file not found")
    try:
        ds = xr.open_dataset(path, decode_times=False).load()
    except (OSError, ValueError) as exc:
        return _fail(str(path), f"not a readable NetCDF file ({exc})")
    threshold = hazard.RUNOUT_THRESHOLD if args.threshold is None else args.threshold
    if not threshold > 0:
        return _fail("--threshold", f"got {threshold!r}; must be > 0 (m)")
    line = hazard.read_polyline(args.path, "--path") if args.path else None
    if "exceedance_probability" not in ds:
        hazard.check_scene(ds)  # before anything is written: a reduced-model run has no runout
    written = hazard.export_geotiffs(ds, path, args.geotiff) if args.geotiff else []
    if "exceedance_probability" in ds:
        lengths = ds["runout_length"].values
        report = {"members_ok": int(ds.attrs.get("members_ok", 0)),
                  "runout_length_m": {"min": float(np.nanmin(lengths)), "median": float(np.nanmedian(lengths)),
                                      "max": float(np.nanmax(lengths))} if np.isfinite(lengths).any() else None}
    else:
        report = hazard.runout(ds, line, threshold).as_dict()
    if args.png:
        written.append(hazard.summary_png(ds, path.with_name(f"{path.stem}_hazard.png"), line, threshold))
    if args.json:
        print(json.dumps(report, default=float))
    elif "runout_length" in report:
        print(f"runout {report['runout_length']:.2f} m, alpha {report['alpha_deg']:.3f} deg "
              f"(tan alpha = {report['tan_alpha']:.4f}; h_max > {threshold:g} m)"
              + ("; warning: the runout end is at the end of the path" if report["beyond_path"] else ""))
    else:
        print(f"ensemble of {report['members_ok']} members: runout {report['runout_length_m']}")
    for item in written:
        print(f"wrote {item}")
    return 0


def main(argv=None) -> int:
    args = _parser().parse_args(argv)
    from .schema import ConfigError, netcdf_path
    from topography.errors import TerrainError

    try:
        if args.command == "dispersion":
            return _dispersion(args)
        if args.command == "fingerprint":
            return _fingerprint(args)
        if args.command == "sweep":
            return _sweep(args)
        if args.command == "hazard":
            return _hazard(args)
        from .config import load_config

        cfg = load_config(args.config, args.overrides)
        if args.command == "check":
            from .runner import build_scene

            # the scene `run` would step (1D chute, 2D raster, order-parameter or erosion scene), built but not
            # advanced: geometry, DEM, release, initial state and their files are checked too
            build_scene(cfg)
            print(f"ok: {args.config}")
            return 0
        from .runner import RunFailed, run

        output = args.output or cfg["output"]["path"]
        if not output:
            return _fail("output.path", "missing; give output.path in the config or --output PATH")
        problem = netcdf_path(output)
        if problem:
            return _fail("--output", f"got {output!r}; {problem}")
        try:
            ds = run(cfg, output=output, quiet=args.quiet)
        except RunFailed as exc:
            print(f"error: run failed: {exc} (frames so far kept in {output})", file=sys.stderr)
            return 1
        except KeyboardInterrupt:
            print(f"error: run interrupted (frames so far kept in {output})", file=sys.stderr)
            return 1
        if not args.quiet:
            print(f"wrote {output}: {ds.attrs['steps']} steps, {ds.attrs['wall_time_s']:.2f} s wall time")
        return 0
    except (ConfigError, TerrainError) as exc:
        return _fail(exc.key, exc.message)
    except PermissionError as exc:
        return _fail(str(exc.filename or "output.path"), f"permission denied ({exc.strerror})")
    except OSError as exc:
        return _fail(str(exc.filename or "output.path"), exc.strerror or str(exc))
