"""The Python package against the command line: the same scenario gives the same
numbers bit for bit, the same files, the same messages. The binary is
``$TRACKDYN_BIN`` or ``target/release/trackdyn`` of the repository (``cargo build
--release`` first; ``.ci/run`` does it)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import threading
import time
import tomllib
from pathlib import Path

import numpy as np
import pytest

import trackdyn

ROOT = Path(__file__).resolve().parents[2]
BIN = Path(os.environ.get("TRACKDYN_BIN", ROOT / "target" / "release" / "trackdyn"))

# A short run of the reference scenario: 20 m of travel, every key of the run as in
# the default otherwise.
SHORT = ["run.run_distance_m=20.0", "evaluation.start_time_s=0.05"]


def binary(*args: str, check: bool = True) -> subprocess.CompletedProcess[str]:
    if not BIN.exists():
        pytest.skip(f"{BIN} not built (cargo build --release)")
    p = subprocess.run([str(BIN), *args], capture_output=True, text=True)
    if check and p.returncode != 0:
        raise AssertionError(f"trackdyn {' '.join(args)} failed: {p.stderr}")
    return p


def short_scenario() -> trackdyn.Scenario:
    sc = trackdyn.Scenario.default()
    for s in SHORT:
        k, v = s.split("=")
        sc.set(k, float(v))
    return sc


def sets() -> list[str]:
    return [a for s in SHORT for a in ("--set", s)]


def test_maxima_equal_the_binary_bit_for_bit(tmp_path: Path) -> None:
    binary("run", *sets(), "--threads", "1", "--out", str(tmp_path / "cli"))
    cli = json.loads((tmp_path / "cli" / "summary.json").read_text())
    r = trackdyn.run(short_scenario(), threads=1, progress=False)
    assert r.status == "complete"
    assert len(r.maxima) == 17
    assert r.maxima == cli["maxima"]
    assert r.static == cli["static"]
    # Two threads give the same numbers.
    assert trackdyn.run(short_scenario(), threads=2, progress=False).maxima == cli["maxima"]


def test_write_produces_the_files_of_the_binary(tmp_path: Path) -> None:
    binary("run", *sets(), "--threads", "1", "--out", str(tmp_path / "cli"))
    r = trackdyn.run(short_scenario(), threads=1, progress=False)
    files = r.write(tmp_path / "py")
    assert sorted(Path(f).name for f in files) == sorted(
        p.name for p in (tmp_path / "cli").iterdir())
    for name in ["timeseries.csv", "envelope.csv", "irregularity.csv", "spectra.csv"]:
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes(), name
    a = json.loads((tmp_path / "py" / "summary.json").read_text())
    b = json.loads((tmp_path / "cli" / "summary.json").read_text())
    for d in (a, b):
        d["solver"].pop("wall_time_s")
        d["assessment"].pop("wall_time_s")
    assert a == b
    with pytest.raises(FileExistsError):
        r.write(tmp_path / "py")
    r.write(tmp_path / "py", force=True)


def test_tables_and_arrays(tmp_path: Path) -> None:
    r = trackdyn.run(short_scenario(), progress=False)
    ts, env = r.timeseries, r.envelope
    assert ts is not None and ts.columns[0] == "time_s"
    assert ts.values.shape == (len(ts), len(ts.columns))
    assert np.all(np.diff(ts["time_s"]) > 0)
    assert env.columns[0] == "x_m" and len(env) == 1281
    assert np.max(env["rail_displacement_mm"]) >= r.maxima["rail_displacement_mm"]
    x, z = r.irregularity
    assert len(x) == len(z) and x[1] - x[0] == pytest.approx(0.00125)
    pd = pytest.importorskip("pandas")
    df = env.to_pandas()
    assert isinstance(df, pd.DataFrame) and list(df.columns) == env.columns


def test_spectra_and_weighted_levels_equal_the_binarys(tmp_path: Path) -> None:
    binary("run", *sets(), "--threads", "1", "--out", str(tmp_path / "cli"))
    cli = json.loads((tmp_path / "cli" / "summary.json").read_text())
    r = trackdyn.run(short_scenario(), threads=1, progress=False)
    a = r.assessment
    assert a is not None and a["points"] == cli["assessment"]["points"]
    assert a["points"][0]["tunnel"]["vlz_wk_db"] < a["points"][0]["tunnel"]["val_db"]
    rows = r.spectra
    assert rows is not None
    text = (tmp_path / "cli" / "spectra.csv").read_text().splitlines()
    assert len(rows) == len(text) - 1
    first = text[1].split(",")
    assert rows[0]["quantity"] == first[1] and rows[0]["rms_db"] == float(first[4])
    assert {r["quantity"] for r in rows} == {"rail", "slab", "tunnel"}


def test_receptance_equals_the_binarys(tmp_path: Path) -> None:
    binary("receptance", "--band", "20:200", "--per-decade", "50", "--out", str(tmp_path / "cli"))
    cli = (tmp_path / "cli" / "receptance.csv").read_text().splitlines()
    js = json.loads((tmp_path / "cli" / "receptance.json").read_text())
    r = trackdyn.receptance(band_hz=(20, 200), per_decade=50)
    f = r["frequency_hz"]
    assert len(f) == len(cli) - 1
    row = cli[10].split(",")
    assert float(row[0]) == pytest.approx(f[9], rel=1e-6)
    # Magnitudes as the CSV writes them (7 significant digits).
    assert float(row[1]) == pytest.approx(abs(r["fastener"]["rail"][9]), rel=1e-6)
    assert float(row[11]) == pytest.approx(abs(r["mid_span"]["tunnel"][9]), rel=1e-6)
    assert r["fastener"]["x_m"] == js["fastener_x_m"]
    assert r["resonances"] == js["resonances"]
    assert r["estimates"] == js["estimates"]
    # Both rails, the scenario's (Euler-Bernoulli) first, as the binary's report and CSV.
    rails = (tmp_path / "cli" / "receptance-rails.csv").read_text().splitlines()
    assert [x["beam"] for x in r["rails"]] == ["euler-bernoulli", "timoshenko"]
    for mine, theirs in zip(r["rails"], js["rails"]):
        assert {k: v for k, v in mine.items() if k not in ("fastener", "mid_span")} == theirs
    row = rails[10].split(",")
    assert float(row[5]) == pytest.approx(abs(r["rails"][1]["fastener"][9]), rel=1e-6)
    assert abs(r["rails"][0]["fastener"][9]) == pytest.approx(abs(r["fastener"]["rail"][9]), rel=1e-12)
    with pytest.raises(trackdyn.ScenarioError, match="off the track"):
        trackdyn.receptance(at_m=500.0)
    with pytest.raises(trackdyn.ScenarioError, match="band_hz"):
        trackdyn.receptance(band_hz=(100, 10))


def test_the_sample_equals_the_binary(tmp_path: Path) -> None:
    binary("irregularity", "--seed", "7", "--length", "50", "--out", str(tmp_path / "irr"))
    s = trackdyn.irregularity.sample(seed=7, length_m=50.0)
    x, z = s
    rows = np.loadtxt(tmp_path / "irr" / "profile.csv", delimiter=",", skiprows=1)
    assert len(rows) == len(z)
    # The file holds z to ten significant digits: the sample rounded the same way.
    assert np.array_equal(rows[:, 1], np.array([float(f"{v:.9e}") for v in z]))
    assert np.array_equal(rows[:, 0], np.array([float(f"{v:.6f}") for v in x]))
    summary = json.loads((tmp_path / "irr" / "summary.json").read_text())
    assert s.bands == summary["bands"]
    assert s.third_octaves == summary["third_octaves"]
    assert list(s.parts) == ["german-low", "sato"]
    assert np.allclose(sum(s.parts.values()), z, rtol=0, atol=1e-15)


def test_scenario_api() -> None:
    names = [n for n, _ in trackdyn.scenarios()]
    assert "paper-case3" in names and len(names) == 13
    sc = trackdyn.Scenario.embedded("paper-case7")
    assert sc.name == "paper-case7"
    assert sc["track.mat.zones[0].stiffness_n_per_mm3"] == 4.0
    assert sc["run.speed_km_h"] == 300.0 and sc.get("run.nothing") is None
    sc2 = sc.copy().set("run.speed_km_h", 250).set("consist.vehicles", 2)
    assert sc2["run.speed_km_h"] == 250.0 and sc2["consist.vehicles"] == 2
    assert sc["run.speed_km_h"] == 300.0
    again = trackdyn.Scenario.from_toml(sc2.to_toml())
    assert again.to_dict() == sc2.to_dict()
    assert sc2.steps > sc.steps  # slower: more steps over the same distance
    assert sc.check() == []


def test_set_reaches_default_tables_and_array_elements() -> None:
    # paper-case1 leaves [irregularity] to its defaults: the override acts on them.
    sc = trackdyn.Scenario.embedded("paper-case1").set("irregularity.seed", 5)
    assert sc["irregularity.seed"] == 5
    sc = sc.set("irregularity.spectra[1].a", 4.15e-8)
    assert sc["irregularity.spectra[1].a"] == 4.15e-8
    assert sc["irregularity.spectra[0].kind"] == "german-low"
    sc = sc.set("track.mat.zones[0].stiffness_n_per_mm3", 0.02)
    assert sc["track.mat.zones[0].stiffness_n_per_mm3"] == 0.02
    with pytest.raises(trackdyn.ScenarioError, match=r"has 2 elements, so there is no \[5\]"):
        sc.set("irregularity.spectra[5].a", 1e-7)


def test_scenario_errors_carry_the_command_lines_message(tmp_path: Path) -> None:
    f = tmp_path / "x.toml"
    f.write_text("[run]\nsped_km_h = 250.0\n")
    with pytest.raises(trackdyn.ScenarioError) as e:
        trackdyn.Scenario.from_file(f)
    assert isinstance(e.value, ValueError)
    msg = str(e.value)
    assert msg == f"{f}:2:1: run.sped_km_h: unknown key `sped_km_h` in `run` (did you mean `speed_km_h`?)"
    cli = binary("run", str(f), "--out", str(tmp_path / "o"), check=False)
    assert cli.returncode == 2 and f"{f}:2:1" in cli.stderr and "did you mean `speed_km_h`?" in cli.stderr
    with pytest.raises(trackdyn.ScenarioError, match=r'--set run.speed_km_h="fast": expected a number'):
        trackdyn.Scenario.default().set("run.speed_km_h", "fast")
    with pytest.raises(trackdyn.ScenarioError, match=r"irregularity.seed"):
        trackdyn.Scenario.default().set("irregularity.seed", "abc")
    with pytest.raises(trackdyn.ScenarioError, match=r"unknown scenario 'nope'"):
        trackdyn.Scenario.embedded("nope")
    # A value the validation rejects: the same line as the command line, without `error: `.
    sc = trackdyn.Scenario.default().set("run.speed_km_h", 0)
    with pytest.raises(trackdyn.ScenarioError) as e:
        trackdyn.run(sc, progress=False)
    cli = binary("run", "--set", "run.speed_km_h=0", "--out", str(tmp_path / "o2"), check=False)
    assert cli.returncode == 2
    assert f"error: {str(e.value).splitlines()[0]}" in cli.stderr.splitlines()
    # A value the file states: the message points at it, as the command line does.
    g = tmp_path / "slow.toml"
    g.write_text("[run]\nspeed_km_h = 0.0\n")
    with pytest.raises(trackdyn.ScenarioError) as e:
        trackdyn.run(trackdyn.Scenario.from_file(g), progress=False)
    assert str(e.value) == f"{g}:2:14: run.speed_km_h = 0: must be > 0"
    cli = binary("run", str(g), "--out", str(tmp_path / "o3"), check=False)
    assert cli.returncode == 2 and f"--> {g}:2:14" in cli.stderr
    with pytest.raises(trackdyn.ScenarioError, match=r'threads = 3: must be "auto", 1 or 2'):
        trackdyn.run(short_scenario(), threads=3)
    with pytest.raises(trackdyn.ScenarioError, match="method"):
        trackdyn.irregularity.sample(method="fft")
    with pytest.raises(trackdyn.ScenarioError, match="spectrum"):
        trackdyn.irregularity.sample(spectra=["german-lo"])


def test_a_numerical_failure_is_a_run_error() -> None:
    # One contact iteration cannot meet a tolerance of 1e-15 of the wheel load.
    sc = short_scenario().set("run.contact_max_iterations", 1).set("run.contact_tolerance", 1e-15)
    with pytest.raises(trackdyn.RunError, match="contact"):
        trackdyn.run(sc, progress=False)


def test_the_gil_is_released_while_a_run_computes() -> None:
    ticks = 0
    running = True

    def count() -> None:
        nonlocal ticks
        while running:
            ticks += 1
            time.sleep(0.005)

    t = threading.Thread(target=count)
    t.start()
    t0 = time.time()
    trackdyn.run(short_scenario(), threads=1, progress=False)
    elapsed = time.time() - t0
    running = False
    t.join()
    # A thread that held the GIL for the run would let the counter tick once or twice.
    assert ticks > 0.3 * elapsed / 0.005


def test_ctrl_c_raises_keyboard_interrupt_within_a_fraction_of_a_second() -> None:
    sc = trackdyn.Scenario.default()  # about 7 s: the signal comes long before its end
    sent = []

    def interrupt() -> None:
        sent.append(time.time())
        os.kill(os.getpid(), signal.SIGINT)

    # Python's own Ctrl-C handler, even where the test was started with SIGINT ignored
    # (a shell's background job inherits SIG_IGN, and Python then keeps it)
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    timer = threading.Timer(0.5, interrupt)
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            trackdyn.run(sc, threads=1, progress=False)
    finally:
        signal.signal(signal.SIGINT, previous)
    latency = time.time() - sent[0]
    timer.join()
    assert latency < 0.5, latency


def test_progress_false_is_quiet(capfd: pytest.CaptureFixture[str]) -> None:
    trackdyn.run(short_scenario(), progress=False)
    out, err = capfd.readouterr()
    assert out == "" and err == ""


def test_a_reduced_study_equals_the_binarys(tmp_path: Path) -> None:
    pd = pytest.importorskip("pandas")
    common = ('set = ["track.length_m=60.0", "track.element_size_m=0.3125", '
              '"track.foundation.absorbing_length_m=10.0", "run.time_step_s=5e-5", '
              '"run.start_position_m=20.0", "run.run_distance_m=20.0", '
              '"evaluation.window_start_m=20.0", "evaluation.window_end_m=40.0", '
              '"evaluation.start_time_s=0.05", "output.observation_points_m=[30.0]", '
              '"irregularity={kind=\\"harmonic\\",amplitude_mm=0.2,wavelength_m=0.63}", ')
    text = ('name = "reduced"\ndescription = "three mats"\nreference = "stiff"\n\n'
            '[design_rule]\nrail_displacement_limit_mm = 2.0\ncases = ["soft", "medium", "stiff"]\n')
    for name, k in [("soft", 0.02), ("medium", 0.1), ("stiff", 4.0)]:
        text += (f'\n[[cases]]\nname = "{name}"\nscenario = "paper-case3"\n'
                 f'{common}"track.mat.zones=[{{start_m=0.0,stiffness_n_per_mm3={k}}}]"]\n')
    f = tmp_path / "reduced.toml"
    f.write_text(text)
    binary("study", str(f), "--out", str(tmp_path / "cli"), "--no-plots")
    cli = json.loads((tmp_path / "cli" / "study.json").read_text())
    res = trackdyn.study(f, progress=False)
    assert res.status == "complete" and res.out is None
    df = res.table
    assert isinstance(df, pd.DataFrame)
    assert set(df.index.get_level_values("case")) == {"soft", "medium", "stiff"}
    for c in cli["cases"]:
        for key, st in c["quantities"].items():
            assert df.loc[(c["name"], key), "mean"] == st["mean"], (c["name"], key)
    assert res.design_rule == cli["design_rule"]
    assert res.design_rule_sentence
    il = {c["case"]: c for c in res.insertion_loss}
    assert set(il) == {"soft", "medium", "stiff"} and il["soft"]["note"] is None
    singles = {(c["case"]): [r for r in c["levels"]] for c in cli["insertion_loss"]}
    mine = {c: [r for r in il[c]["rows"] if r["band_hz"] is None] for c in il}
    assert mine == singles
    # With an output directory the study writes what the binary writes.
    res2 = trackdyn.study(f, out=tmp_path / "py", plots=False, progress=False)
    assert (tmp_path / "py" / "table5.md").read_text() == (tmp_path / "cli" / "table5.md").read_text()
    assert res2.out == str(tmp_path / "py")
    with pytest.raises(trackdyn.ScenarioError, match="study"):
        trackdyn.study(tmp_path / "missing.toml", progress=False)


SHORT_CASE = ROOT / "tests" / "bad_fits" / "_short.toml"


def _numbers(doc: dict) -> dict:
    """What of fit.json does not depend on the run times."""
    return {k: doc[k] for k in ("parameters", "objective", "targets", "covariance", "jacobian")} | {
        "history": [(h["evaluation"], h["values"], h["objective"]) for h in doc["history"]]}


def test_fit_and_design_equal_the_binarys(tmp_path: Path) -> None:
    fit = tmp_path / "fit.toml"
    fit.write_text(f"""name = "py"
seeds = 1
[[cases]]
name = "short"
scenario = "{SHORT_CASE}"
[[parameters]]
name = "mat_damping"
key = "track.mat.damping_n_s_per_m3"
min = 5e3
max = 2e5
start = 3.5e4
scale = "log"
[[targets]]
case = "short"
key = "tunnel_vibration_level_db"
measured = 110.0
uncertainty_db = 1.0
[optimiser]
max_evaluations = 8
""")
    binary("fit", str(fit), "--out", str(tmp_path / "cli"), "--no-plots")
    cli = json.loads((tmp_path / "cli" / "fit.json").read_text())
    doc = trackdyn.fit(fit, progress=False)
    assert doc["status"] == "complete"
    assert _numbers(doc) == _numbers(cli)
    design = tmp_path / "design.toml"
    design.write_text(f"""name = "py"
scenario = "{SHORT_CASE}"
seeds = 1
key = "track.mat.zones[0].stiffness_n_per_mm3"
min = 0.01
max = 1.0
limit = 2.5
tolerance = 0.05
""")
    binary("design", str(design), "--out", str(tmp_path / "dcli"), "--no-plots")
    dcli = json.loads((tmp_path / "dcli" / "design.json").read_text())
    d = trackdyn.design(design, out=tmp_path / "dpy", plots=False, progress=False)
    assert d["value"] == dcli["value"] and d["points"] == dcli["points"]
    with pytest.raises(trackdyn.ScenarioError, match="bounds are reversed"):
        design.write_text(design.read_text().replace("max = 1.0", "max = 0.001"))
        trackdyn.design(design, progress=False)


def test_calibrate_foundation_equals_the_binarys(tmp_path: Path) -> None:
    coarse = {
        "mesh.angular_elements": 12,
        "mesh.soil_radial_elements": 5,
        "mesh.shortest_wavelength_m": 5.0,
        "model.length_m": 200.0,
        "model.positions": 2,
        "output.vtk": False,
    }
    args = [a for k, v in coarse.items() for a in ("--set", f"{k}={str(v).lower()}")]
    binary("calibrate-foundation", *args, "--out", str(tmp_path / "cal"))
    js = json.loads((tmp_path / "cal" / "calibration.json").read_text())
    r = trackdyn.calibrate_foundation(overrides=coarse)
    rep = r["report"]
    assert rep["stiffness_n_per_m2"] == js["stiffness_n_per_m2"]
    assert rep["settlement_3d_mm"] == js["settlement_3d_mm"]
    assert rep["scenario_line"] == js["scenario_line"]
    assert rep["relative_error"] < 1e-6
    p3 = r["profile_3d"]
    assert max(p3["settlement_mm"]) == pytest.approx(rep["settlement_3d_mm"], rel=1e-3)
    assert len(p3["z_m"]) == len(p3["settlement_mm"])
    with pytest.raises(trackdyn.ScenarioError, match="soil.poisson_ratio"):
        trackdyn.calibrate_foundation(overrides={"soil.poisson_ratio": 0.5})


def test_receivers_and_their_insertion_loss_are_dataframes(tmp_path: Path) -> None:
    """A run's receivers in the ground and a study's insertion loss at them come back
    as the binary writes them, as DataFrames."""
    pd = pytest.importorskip("pandas")
    ground = tmp_path / "hs.toml"
    ground.write_text(
        '[model]\ngeometry = "half-space"\n[source]\nat = "surface"\n[[receivers]]\nname = "r"\n'
        'across_m = 10.0\ndepth_m = 0.0\n[frequencies]\nlowest_band_hz = 8.0\nhighest_band_hz = 16.0\n'
        "[mesh]\ndepth_below_m = 10.0\n")
    sets = ["track.length_m=60.0", "track.element_size_m=0.3125", "track.fastener.spacing_m=0.625",
            "track.foundation.absorbing_length_m=10.0", "run.time_step_s=5e-5", "run.start_position_m=20.0",
            "run.run_distance_m=20.0", "evaluation.window_start_m=20.0", "evaluation.window_end_m=40.0",
            "evaluation.start_time_s=0.05", "output.observation_points_m=[30.0]",
            f'ground.config="{ground}"', f'ground.cache_dir="{tmp_path / "cache"}"',
            'ground.receivers=[{name="near",across_m=10.0,along_m=30.0}]']
    sc = trackdyn.Scenario.default()
    for s in sets:
        k, v = s.split("=", 1)
        sc = sc.set(k, tomllib.loads(f"v = {v}")["v"])
    res = trackdyn.run(sc, progress=False)
    rs = res.receivers
    assert rs is not None and rs[0]["name"] == "near" and rs[0]["vlz_db"] > 0
    df = res.receiver_bands
    assert isinstance(df, pd.DataFrame) and list(df["band_hz"]) == [8.0, 10.0, 12.5, 16.0]
    res.write(tmp_path / "run")
    csv_text = (tmp_path / "run" / "receivers.csv").read_text()
    assert csv_text.startswith("receiver,across_m")
    study = tmp_path / "s.toml"
    case = "scenario = \"paper-case3\"\nset = [" + ", ".join(f"'{s}'" for s in sets)
    study.write_text(
        'name = "r"\nreference = "ref"\n'
        f'[[cases]]\nname = "ref"\n{case}]\n'
        f'[[cases]]\nname = "soft"\n{case}, \'track.mat.zones=[{{start_m=0.0,stiffness_n_per_mm3=0.01}}]\']\n')
    st = trackdyn.study(study, progress=False)
    il = st.insertion_loss_table
    assert isinstance(il, pd.DataFrame)
    ground_rows = il[il["quantity"] == "ground near"]
    assert set(ground_rows["case"]) == {"ref", "soft"}
    assert (ground_rows[ground_rows["case"] == "ref"]["mean"] == 0.0).all()


def test_a_run_reports_the_foundation_it_took_from_the_ground_model(tmp_path: Path) -> None:
    """``track.foundation.ground_config``: the run stands on the ground model's fit and
    says so; a second run reads the fit back from the cache."""
    ground = tmp_path / "tunnel.toml"
    ground.write_text(
        '[[receivers]]\nname = "r"\nacross_m = 10.0\ndepth_m = 0.0\n[frequencies]\nlist_hz = [10.0]\n'
        "[impedance]\nwavenumbers_rad_m = [0.0, 0.05]\nfit_lowest_hz = 10.0\nfit_highest_hz = 10.0\n")
    sets = {"track.length_m": 60.0, "track.element_size_m": 0.3125, "track.fastener.spacing_m": 0.625,
            "track.foundation.absorbing_length_m": 10.0, "run.time_step_s": 5e-5,
            "run.start_position_m": 20.0, "run.run_distance_m": 5.0, "evaluation.start_time_s": 0.02,
            "evaluation.window_start_m": 20.0,
            "evaluation.window_end_m": 40.0, "output.observation_points_m": [30.0],
            "track.foundation.ground_config": str(ground), "ground.cache_dir": str(tmp_path / "cache")}
    sc = trackdyn.Scenario.embedded("paper-case3")
    for k, v in sets.items():
        sc = sc.set(k, v)
    first = trackdyn.run(sc, progress=False).foundation_from_ground
    assert first is not None and first["from_cache"] is False
    assert first["fit"]["damping_n_s_per_m2"] > 1e6
    again = trackdyn.run(sc, progress=False)
    assert again.foundation_from_ground["from_cache"] is True
    assert again.foundation_from_ground["fit"] == first["fit"]
