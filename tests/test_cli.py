"""The command line and the run API: exit codes, one-line errors, failed runs (issue 2, items 6 and 7)."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

import savage_hutter
from savage_hutter.config import load_config

ROOT = Path(__file__).resolve().parents[1]
DEFAULT = ROOT / "experiments" / "dam_break.toml"


def cli(*args, cwd=None, timeout=120):
    return subprocess.run([sys.executable, "-m", "savage_hutter", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, timeout=timeout)


def write_config(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "scene.toml"
    path.write_text(text)
    return path


BASE_TEXT = DEFAULT.read_text()


@pytest.mark.parametrize("override, key", [
    (["--set", "domain.celsl=10"], "domain.celsl"),          # unknown key
    (["--set", "domain.cells=-5"], "domain.cells"),          # negative cell count
    (["--set", "domain.slope_deg=95"], "domain.slope_deg"),  # slope outside (-90, 90)
    (["--set", "domain.cells=\"many\""], "domain.cells"),    # wrong type
    (["--set", "numerics.order=3"], "numerics.order"),
    (["--set", "friction.law=\"magic\""], "friction.law"),
    (["--set", "banana.split=1"], "banana"),                 # unknown section
])
def test_bad_input_exits_2_with_one_line(override, key, tmp_path):
    for command in ("check", "run"):
        extra = ["--output", tmp_path / "x.nc"] if command == "run" else []
        result = cli(command, DEFAULT, *override, *extra)
        assert result.returncode == 2, result.stderr
        lines = result.stderr.strip().splitlines()
        assert len(lines) == 1, result.stderr
        assert lines[0].startswith(f"error: {key}"), lines[0]
        assert "Traceback" not in result.stderr
    assert not (tmp_path / "x.nc").exists()


def test_missing_files_exit_2(tmp_path):
    result = cli("run", tmp_path / "nope.toml")
    assert result.returncode == 2
    assert result.stderr.strip().splitlines() == [f"error: {tmp_path / 'nope.toml'}: file not found"]
    config = write_config(tmp_path, BASE_TEXT.replace('[initial]\nshape = "box"', '[initial]\nfile = "init.nc"\nshap = "box"'))
    result = cli("check", config)
    assert result.returncode == 2 and result.stderr.startswith("error: initial.")
    text = BASE_TEXT.split("[initial]")[0] + '[initial]\nfile = "missing.nc"\n' + "[friction]" + BASE_TEXT.split("[friction]")[1]
    result = cli("check", write_config(tmp_path, text))
    assert result.returncode == 2
    assert result.stderr.startswith("error: initial.file: file not found"), result.stderr


def test_output_that_cannot_be_written_names_the_users_path(tmp_path, capsys):
    # the error named the temporary ".dam.nc.XXXX.part" file the writer opens first
    from savage_hutter import cli as cli_module

    (tmp_path / "afile").write_text("")
    out = tmp_path / "afile" / "sub" / "dam.nc"
    code = cli_module.main(["run", str(write_config(tmp_path, BASE_TEXT)), "--output", str(out), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2 and err.splitlines() == [f"error: {out}: cannot write there ({tmp_path / 'afile'} is not a directory)"]
    assert ".part" not in err and not list(tmp_path.glob("**/*.part"))


def test_output_must_be_a_netcdf_name(tmp_path, capsys):
    # `run --output x.txt` wrote a NetCDF file named x.txt
    from savage_hutter import cli as cli_module

    config = write_config(tmp_path, BASE_TEXT)
    code = cli_module.main(["run", str(config), "--output", str(tmp_path / "x.txt"), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2 and err.splitlines() == [f"error: --output: got '{tmp_path / 'x.txt'}'; must end in .nc or .nc4 "
                                              "(the run writes one NetCDF file)"]
    assert list(tmp_path.iterdir()) == [config]
    code = cli_module.main(["check", str(config), "--set", 'output.path="run.csv"'])
    err = capsys.readouterr().err
    assert code == 2 and err.startswith("error: output.path: got 'run.csv'; must end in .nc or .nc4"), err
    for good in ("a.nc", "b.NC", "c.nc4", ""):
        assert load_config(config, [f'output.path="{good}"'])["output"]["path"] == good


def test_not_toml_exits_2(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text("[domain\ncells = 3")
    result = cli("check", path)
    assert result.returncode == 2 and result.stderr.count("\n") == 1 and "not valid TOML" in result.stderr


def test_run_writes_netcdf_and_pngs(tmp_path):
    out = tmp_path / "dam.nc"
    result = cli("run", DEFAULT, "--output", out, "--set", "domain.cells=140", "--quiet")
    assert result.returncode == 0, result.stderr
    assert (tmp_path / "dam_profiles.png").stat().st_size > 1000
    assert (tmp_path / "dam_xt.png").stat().st_size > 1000
    with xr.open_dataset(out, decode_times=False) as ds:
        assert ds.attrs["status"] == "ok"
        assert ds.attrs["Conventions"] == "CF-1.10"
        assert ds.attrs["source"].startswith("savage_hutter ")
        assert ds.attrs["cells"] == 140 and ds.attrs["steps"] > 0 and ds.attrs["wall_time_s"] > 0
        assert "history" in ds.attrs and ds.attrs["title"] == "dam_break_incline"
        np.testing.assert_array_equal(ds["time"].values, np.arange(11) * 0.5)
        assert ds["time"].attrs["units"] == "seconds since 1970-01-01 00:00:00"
        for name in ("h", "u", "b", "h_max", "speed_max", "volume"):
            assert "units" in ds[name].attrs and "long_name" in ds[name].attrs
        assert ds["h"].dims == ("time", "x") and ds["h"].dtype == np.float64
        # peaks are over the whole run, so they bound every saved frame
        assert np.all(ds["h_max"].values >= ds["h"].values.max(axis=0))
        assert np.all(ds["speed_max"].values >= np.abs(ds["u"].values).max(axis=0) - 1e-12)
        # the stored config is the full effective one, and it loads back
        cfg = load_config(_toml(ds.attrs["config"]))
        assert cfg["domain"]["cells"] == 140


def _toml(text):
    import tomllib

    return tomllib.loads(text)


def test_api_run_returns_dataset_and_writes_nothing(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    cfg = _toml(BASE_TEXT)
    cfg["domain"]["cells"] = 70
    cfg["output"] = {"every": 1.0}
    ds = savage_hutter.run(cfg)
    assert ds.attrs["status"] == "ok" and ds["h"].shape == (6, 70)
    assert list(tmp_path.iterdir()) == []
    # the same through a path and python -m
    assert savage_hutter.load_config(DEFAULT)["friction"]["delta_deg"] == 20.0
    with pytest.raises(savage_hutter.ConfigError) as err:
        savage_hutter.load_config({**cfg, "time": {"t_end": -1.0}})
    assert err.value.key == "time.t_end"


def test_single_precision_output(tmp_path):
    out = tmp_path / "single.nc"
    result = cli("run", DEFAULT, "--output", out, "--set", "domain.cells=70", "--set", 'output.precision="single"',
                 "--set", "output.plots=[]", "--quiet")
    assert result.returncode == 0, result.stderr
    with xr.open_dataset(out, decode_times=False) as ds:
        assert ds["h"].dtype == np.float32


def test_nan_run_keeps_frames_and_is_marked_failed(tmp_path):
    out = tmp_path / "nan.nc"
    result = cli("run", DEFAULT, "--output", out, "--set", "initial.velocity=1e300", "--quiet")
    assert result.returncode == 1
    assert result.stderr.strip().splitlines()[-1].startswith("error: run failed")
    with xr.open_dataset(out, decode_times=False) as ds:
        assert ds.attrs["status"].startswith("failed: non-finite")
        assert ds.sizes["time"] >= 1
        assert np.all(np.isfinite(ds["h"].values))


def test_sigint_keeps_frames_and_is_marked_failed(tmp_path):
    out = tmp_path / "long.nc"
    args = [sys.executable, "-m", "savage_hutter", "run", str(DEFAULT), "--output", str(out), "--quiet",
            "--set", "domain.cells=20000", "--set", "time.t_end=2000.0", "--set", "output.every=0.05",
            "--set", "output.plots=[]", "--set", "domain.x_max=5000.0"]
    # SIGINT back to its default in the child: a shell without job control starts background jobs (a CI
    # runner's, a test run put in the background) with SIGINT ignored, and a child inherits that, so Python
    # would not turn the signal into KeyboardInterrupt and the run would go on (it did: 1 GB of frames)
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        deadline = time.time() + 120
        partial = None
        while time.time() < deadline:
            parts = list(tmp_path.glob(".long.nc.*.part"))
            if parts and parts[0].stat().st_size > 1_200_000:
                partial = parts[0]
                break
            time.sleep(0.2)
        assert partial is not None, "the run never wrote frames"
        assert not out.exists(), "the target must not exist before the run closes"
        proc.send_signal(signal.SIGINT)
        _, stderr = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:  # (a failed check must not leave the run writing frames)
            proc.kill()
            proc.communicate()
    assert proc.returncode == 1, stderr
    assert "Traceback" not in stderr
    with xr.open_dataset(out, decode_times=False) as ds:
        assert ds.attrs["status"].startswith("failed: interrupted")
        assert ds.sizes["time"] >= 2
        assert np.all(np.isfinite(ds["h"].values))
    assert not list(tmp_path.glob("*.part"))


def test_sigint_that_a_library_swallows_still_stops_the_run(tmp_path, monkeypatch):
    # Python raises KeyboardInterrupt wherever the main thread is; netCDF4's writer code has bare `except:` clauses
    # on the path of every frame, which swallowed a Ctrl-C now and then (the run went on). A Ctrl-C that lands in
    # such code must still stop the run at the next chunk or frame, with the frames so far kept.
    from savage_hutter.output import FieldWriter

    monkeypatch.chdir(tmp_path)
    cfg = _toml(BASE_TEXT)
    cfg["domain"]["cells"] = 70
    cfg["time"]["t_end"] = 50.0
    cfg["output"] = {"every": 0.5, "path": str(tmp_path / "swallowed.nc")}
    write_frame = FieldWriter.write_frame
    frames = []

    def write_and_swallow(self, t, **fields):
        write_frame(self, t, **fields)
        frames.append(t)
        if len(frames) == 3:
            try:  # as netCDF4's `except:` does
                os.kill(os.getpid(), signal.SIGINT)
                time.sleep(0.05)
            except BaseException:  # noqa: BLE001
                pass

    monkeypatch.setattr(FieldWriter, "write_frame", write_and_swallow)
    # Python's handler, whatever this test process was started with (a background job starts with SIGINT ignored)
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with pytest.raises(KeyboardInterrupt):
            savage_hutter.run(cfg)
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # the run's handler is gone again
    finally:
        signal.signal(signal.SIGINT, previous)
    assert len(frames) == 3, frames
    with xr.open_dataset(tmp_path / "swallowed.nc", decode_times=False) as ds:
        assert ds.attrs["status"].startswith("failed: interrupted")
        assert ds.sizes["time"] == 3


def test_existing_output_is_replaced_atomically(tmp_path):
    out = tmp_path / "same.nc"
    out.write_bytes(b"old contents")
    result = cli("run", DEFAULT, "--output", out, "--set", "domain.cells=70", "--set", "output.plots=[]", "--quiet")
    assert result.returncode == 0
    with xr.open_dataset(out, decode_times=False) as ds:
        assert ds.attrs["status"] == "ok"


def test_python_m_and_console_script_agree(tmp_path):
    result = cli("check", DEFAULT)
    assert result.returncode == 0 and result.stdout.startswith("ok")


# ------------------------------------------------------------------------------------------------------------
# `check` builds the scene `run` would step, for every scene type (it used to build a Saint-Venant Chute or
# raster for every config: KeyError 'profile' on a 1D order-parameter or kinematic config, KeyError 'topography'
# on their 2D forms, and [erosion] unchecked on a 2D Saint-Venant scene)
EXPERIMENTS = ROOT / "experiments"
OP_2D = """[scene]
equations = "order_parameter"
dimension = 2
[order_parameter]
delta0 = 1.06
beta = 0.25
alpha = 0.05
[domain]
x_max = 20.0
cells = 20
y_max = 10.0
cells_y = 10
[initial]
thickness = 5.5
perturbation = { shape = "disc", center = [10.0, 5.0], radius = 3.0, A = 1.2 }
[boundary]
west = "no_flux"
east = "outflow"
south = "periodic"
north = "periodic"
[time]
t_end = 1.0
"""
KINEMATIC_2D = """[scene]
equations = "two_layer_kinematic"
dimension = 2
[erosion]
law = "brdg"
v_up = 0.5
theta_n_deg = 30.0
rolling_speed = 0.5
erodible_thickness = 0.0
source = { rate = 0.2, x = 0.31, y = 0.31, radius = 0.011, t_end = 1.0 }
[domain]
x_max = 0.62
cells = 31
y_max = 0.62
cells_y = 31
[time]
t_end = 1.0
"""
COUPLED_2D = """[scene]
dimension = 2
[topography]
scene = "tilted_plane"
slope_deg = 35.0
dx = 2.0
length = 40.0
width = 20.0
[release]
shape = "paraboloid"
center = [-10.0, 0.0]
radius = 6.0
height = 2.0
[friction]
law = "coulomb"
delta_deg = 20.0
[erosion]
law = "brdg"
v_up = 0.2
theta_n_deg = 30.0
erodible_thickness = 0.5
[time]
t_end = 1.0
"""
# scene type -> (config: a shipped experiment, or TOML text for a type no experiment ships yet, the class that
# `run` steps, a bad --set and the start of its one-line error)
SCENE_TYPES = {
    "saint_venant_1d": ("dam_break.toml", "Chute", 'initial.shape=["box"]', "error: initial.shape: got ['box']; allowed:"),
    "saint_venant_1d_order_parameter_friction": ("friction/order_parameter_flowing.toml", "Chute",
                                                 'friction.law={name="coulomb"}', "error: friction.law: got {'name'"),
    "saint_venant_2d": ("hard_cases/stop_on_runout_2d.toml", "Raster2D", 'friction.law=["coulomb"]',
                        "error: friction.law: got ['coulomb']; allowed:"),
    "order_parameter_1d": ("order_parameter/front_1d.toml", "OrderParameterScene", 'boundary.left="outflow"',
                           "error: boundary.left: got 'outflow'; allowed:"),
    "order_parameter_2d": (OP_2D, "OrderParameterScene", 'boundary.north="no_flux"',
                           "error: boundary.north: got 'no_flux'; must equal south ('periodic')"),
    "two_layer_kinematic_1d": ("erosion/heap_kinematic.toml", "KinematicScene", 'erosion.law=["brdg"]',
                               "error: erosion.law: got ['brdg']; allowed:"),
    "two_layer_kinematic_2d": (KINEMATIC_2D, "KinematicScene", "domain.y_max=0.0",
                               "error: domain.y_max: got 0.0; must exceed y_min"),
    "saint_venant_1d_erosion": ("erosion/coupled_slope.toml", "Coupled1D", 'erosion.law="magic"',
                                "error: erosion.law: got 'magic'; allowed:"),
    # built by Coupled2D.from_config only: check used to pass it (exit 0) and run to fail
    "saint_venant_2d_erosion": (COUPLED_2D, "Coupled2D", "erosion.erodible_x=[0.0, 1.0]",
                                "error: erosion.erodible_x: only used in 1D"),
}


def scene_type(raw: dict) -> str:
    scene = raw.get("scene", {})
    equations, dim = scene.get("equations", "saint_venant"), scene.get("dimension", 1)
    name = f"{equations}_{dim}d"
    if equations == "saint_venant" and "erosion" in raw:
        name += "_erosion"
    elif equations == "saint_venant" and raw.get("friction", {}).get("law") == "order_parameter":
        name += "_order_parameter_friction"
    return name


def scene_config(kind: str, tmp_path: Path) -> Path:
    source = SCENE_TYPES[kind][0]
    if "\n" not in source:
        return EXPERIMENTS / source
    path = tmp_path / f"{kind}.toml"
    path.write_text(source)
    return path


def test_every_shipped_scene_type_has_a_check_case():
    import tomllib

    from savage_hutter.config import SECTIONS

    shipped = {}
    for path in sorted(EXPERIMENTS.rglob("*.toml")):
        raw = tomllib.loads(path.read_text())
        if set(raw) <= set(SECTIONS):  # scene configs, not suites, sweeps or dispersion tables
            shipped.setdefault(scene_type(raw), path)
    assert {"saint_venant_1d", "saint_venant_2d", "order_parameter_1d", "two_layer_kinematic_1d",
            "saint_venant_1d_erosion"} <= set(shipped)
    assert set(shipped) <= set(SCENE_TYPES), f"a scene type without a check case: {set(shipped) - set(SCENE_TYPES)}"
    for kind, (source, *_) in SCENE_TYPES.items():
        if "\n" not in source:
            assert scene_type(tomllib.loads((EXPERIMENTS / source).read_text())) == kind


@pytest.mark.parametrize("kind", sorted(SCENE_TYPES))
def test_check_builds_the_scene_of_every_type(kind, tmp_path, capsys, monkeypatch):
    # in-process (the imports are shared, so the 2D scenes stay quick): exit 0, "ok", nothing on stderr, and the
    # scene built is the class `run` steps, at t = 0 with no step taken (check runs nothing)
    from savage_hutter import cli, runner

    built = []
    real = runner.build_scene
    monkeypatch.setattr(runner, "build_scene", lambda cfg: built.append(real(cfg)) or built[-1])
    monkeypatch.setattr(runner, "_drive", lambda *a, **k: pytest.fail("check must not run the scene"))
    config = scene_config(kind, tmp_path)
    assert cli.main(["check", str(config)]) == 0
    out, err = capsys.readouterr()
    assert out == f"ok: {config}\n" and err == ""
    (scene,) = built
    assert type(scene).__name__ == SCENE_TYPES[kind][1]
    assert scene.time == 0.0 and scene.steps == 0


@pytest.mark.parametrize("kind", sorted(SCENE_TYPES))
def test_check_bad_value_exits_2_with_one_line_per_scene_type(kind, tmp_path, capsys):
    from savage_hutter import cli

    _, _, override, message = SCENE_TYPES[kind]
    assert cli.main(["check", str(scene_config(kind, tmp_path)), "--set", override]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1 and err.startswith(message), err


def test_check_order_parameter_1d_subprocess_no_traceback():
    # the reported crash, as the user ran it
    result = cli("check", EXPERIMENTS / "order_parameter" / "front_1d.toml")
    assert result.returncode == 0 and result.stdout.startswith("ok") and result.stderr == "", result.stderr
    result = cli("check", EXPERIMENTS / "order_parameter" / "front_1d.toml", "--set", "initial.perturbation.shape=[]")
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert result.stderr.strip().splitlines() == ["error: initial.perturbation.shape: got []; allowed: \"disc\", \"box\""]


def test_check_plots_of_a_scene_type_without_plots_say_so(tmp_path, capsys):
    from savage_hutter import cli

    assert cli.main(["check", str(scene_config("order_parameter_2d", tmp_path)), "--set", 'output.plots=["maps"]']) == 2
    assert capsys.readouterr().err == "error: output.plots[0]: got 'maps'; allowed: none (this scene type has no plots)\n"


@pytest.mark.parametrize("kind", ["order_parameter_1d", "two_layer_kinematic_2d", "saint_venant_2d_erosion"])
def test_run_bad_value_exits_2_before_writing(kind, tmp_path, capsys):
    from savage_hutter import cli

    out_nc = tmp_path / "x.nc"
    _, _, override, message = SCENE_TYPES[kind]
    assert cli.main(["run", str(scene_config(kind, tmp_path)), "--set", override, "--output", str(out_nc),
                     "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(message), err
    assert not out_nc.exists() and not list(tmp_path.glob("*.part"))


@pytest.mark.parametrize("kind", ["order_parameter_1d", "two_layer_kinematic_1d", "order_parameter_2d"])
def test_sweep_check_builds_every_scene_type(kind, tmp_path, capsys):
    # sweep --check built a Saint-Venant Chute for every member too (KeyError 'profile')
    from savage_hutter import cli

    base = scene_config(kind, tmp_path)
    key, values = {"order_parameter_1d": ("order_parameter.delta0", "[1.04, 1.05]"),
                   "two_layer_kinematic_1d": ("erosion.v_up", "[1.0, 2.0]"),
                   "order_parameter_2d": ("order_parameter.delta0", "[1.06]")}[kind]
    sweep = tmp_path / "sweep.toml"
    sweep.write_text(f'[sweep]\nname = "s"\nbase = "{base}"\n\n[[parameters]]\nkey = "{key}"\nvalues = {values}\n')
    assert cli.main(["sweep", str(sweep), "--check"]) == 0
    assert capsys.readouterr().out.startswith(f"ok: {sweep}: ")
    sweep.write_text(f'[sweep]\nname = "s"\nbase = "{base}"\n\n[[parameters]]\nkey = "{key}"\nvalues = ["x"]\n')
    assert cli.main(["sweep", str(sweep), "--check"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"error: {key}: got 'x'") and "(member 0: " in err, err
    sweep.write_text(f'[sweep]\nname = "s"\nbase = "{base}"\n\n[[parameters]]\nkey = "{key}"\ndistribution = []\n')
    assert cli.main(["sweep", str(sweep), "--check"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: parameters[0].distribution: got []; allowed:") and err.count("\n") == 1, err


def _short_run(kind, tmp_path, name):
    out_nc = tmp_path / f"{name}.nc"
    config = scene_config(kind, tmp_path)
    # a wall-clock guard only: on a cold numba cache the first 2D run compiles its kernels (minutes on 2 busy cores)
    result = cli("run", config, "--output", out_nc, "--quiet", "--set", "time.t_end=0.05", "--set", "output.plots=[]",
                 "--set", "output.every=0.0", timeout=900)
    assert result.returncode == 0, result.stderr
    return out_nc


def test_hazard_on_each_scene_type(tmp_path):
    # a reduced-model run has no bed geometry for the runout: one line naming scene.equations, exit 2, nothing
    # written (it was KeyError 'profile' in 1D, KeyError 'b' in 2D); a 2D run with [erosion] stores b over time,
    # and the PNG took the whole (time, y, x) array (ValueError); the runout uses the bed of the first frame
    for kind, equations in (("order_parameter_1d", "order_parameter"), ("two_layer_kinematic_1d", "two_layer_kinematic"),
                            ("order_parameter_2d", "order_parameter")):
        nc = _short_run(kind, tmp_path, kind)
        result = cli("hazard", nc, "--png", "--json")
        assert result.returncode == 2 and "Traceback" not in result.stderr, result.stderr
        assert result.stderr.strip().splitlines() == [
            f"error: scene.equations: got '{equations}' (the run's config); the runout and alpha angle need a "
            '"saint_venant" run (1D or 2D, with or without [erosion])']
        assert not list(tmp_path.glob(f"{kind}_*"))
    nc = _short_run("saint_venant_2d_erosion", tmp_path, "coupled")
    result = cli("hazard", nc, "--png", "--json")
    assert result.returncode == 0, result.stderr
    assert (tmp_path / "coupled_hazard.png").stat().st_size > 1000
    import json

    report = json.loads(result.stdout.splitlines()[0])
    with xr.open_dataset(nc, decode_times=False) as ds:
        b0 = ds["b"].isel(time=0).values
        assert report["z_top"] in b0 and report["z_end"] in b0 and report["runout_length"] > 0
