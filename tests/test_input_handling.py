"""Bad input is refused up front with one line naming the flag or field (issue 14, defects 7-11).

Each test reproduces one reported defect: before the fix it gave a traceback, hung, wrote
output or passed silently; now ``delta-sim`` prints one ``error:`` line (a campaign file: one
line per problem, each ``file:line: field: message``) and exits with status 2, before any
heavy work and without writing anything.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest

from delta_sim.cli import main

ROOT = Path(__file__).resolve().parents[1]
BOOSTER = ROOT / "vehicles" / "representative_booster.yaml"
DESIGNED = ROOT / "vehicles" / "representative_booster_designed.yaml"
TANK = ["--radius", "0.1519", "--fill-height", "0.3", "--accel", "9.80665"]
TANK_SIM = ["tank-sim", "--model", "bauer", *TANK, "--eta", "1.01", "--epsilon", "0.0054",
            "--periods", "20", "--steps-per-period", "20"]


def refused(capsys, argv, *words):
    """Run the CLI; assert exit 2, one error line, no traceback, and each word in the line."""
    rc = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    assert rc == 2, (rc, out, err)
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "error:" in lines[0], err
    for w in words:
        assert w in lines[0], (w, lines[0])
    return lines[0]


def campaign_file(tmp_path, body: str, vehicle: Path = BOOSTER) -> Path:
    p = tmp_path / "c.yaml"
    p.write_text(f"vehicle: {vehicle}\nseed: 1\nmodels: [pendulum, bauer_split]\n" + body)
    return p


def campaign_problems(capsys, path, out) -> str:
    """Run ``delta-sim campaign``; assert exit 2, the problem list, nothing written."""
    rc = main(["campaign", str(path), "--out", str(out), "--workers", "1", "--no-progress"])
    _, err = capsys.readouterr()
    assert rc == 2 and "Traceback" not in err, err
    assert "problem" in err
    assert not Path(out).exists()
    return err


# --------------------------------------------------------------------- 7. work limits
def test_campaign_with_a_nanosecond_step_is_refused_with_the_estimate(tmp_path, capsys):
    p = campaign_file(tmp_path, "draws: 4\nduration_s: null\ndt_s: 1.0e-9\n")
    err = campaign_problems(capsys, p, tmp_path / "out")
    assert "dt_s" in err and "RK4 steps" in err and "CPU-hours" in err


def test_a_billion_draws_are_refused_before_the_directory_exists(tmp_path, capsys):
    p = campaign_file(tmp_path, "draws: 1000000000\nduration_s: null\n")
    err = campaign_problems(capsys, p, tmp_path / "out")  # was a MemoryError after mkdir
    assert "draws: must be at most 1,000,000" in err
    assert "CPU-hours" in err  # and the work estimate


def test_tank_with_a_hundred_million_modes_is_refused(capsys):
    refused(capsys, ["tank", *TANK, "--modes", "100000000"], "--modes", "at most 10000", "GB")


def test_stability_with_150001_times_is_refused_before_any_work(capsys, monkeypatch):
    import delta_sim.control.vehicle_points as vp

    monkeypatch.setattr(vp, "plant_points_from_vehicle", lambda *a, **k: pytest.fail("worked"))
    refused(capsys, ["stability", BOOSTER, "--times", "0:150:0.001", "--no-critical"],
            "--times", "150001 analysis times", "min")


def test_tank_sim_with_1e8_periods_is_refused(capsys):
    refused(capsys, [*TANK_SIM[:-4], "--periods", "1e8"], "--periods", "RK4 steps", "GB")


# ------------------------------------------------------- 8. campaigns where every run fails
@pytest.mark.parametrize("body, field", [
    ("draws: 2\nduration_s: .inf\n", "duration_s"),
    ("draws: 2\nduration_s: 20.0\ndispersions:\n  - {path: tanks.lox.zeta_r, dist: normal, mean: 0.01, std: .inf}\n",
     "dispersions[0].std"),
    ("draws: 2\nduration_s: 20.0\ndispersions:\n  - {path: tanks.lox.zeta_r, dist: truncnormal, mean: 0.01, std: .inf, low: 0, high: 0.1}\n",
     "dispersions[0].std"),
    ("draws: 2\nduration_s: 20.0\ndt_s: 0.003\n", "dt_s: the autopilot period 0.02 s"),
    ("draws: 2\nduration_s: 20.0\ndetection: {growth_window_s: 30.0}\n", "detection.growth_window_s"),
    ("draws: 2\nduration_s: null\ndetection: {min_duration_s: 400.0}\n", "detection.min_duration_s"),
    ("draws: 2\nduration_s: 20.0\noutput: {history_channels: ['tank.*.y_m', 'tnak.*.z_m']}\n",
     "output.history_channels[1]: 'tnak.*.z_m' matches no channel"),
])
def test_campaigns_in_which_every_run_must_fail_are_refused(tmp_path, capsys, body, field):
    err = campaign_problems(capsys, campaign_file(tmp_path, body), tmp_path / "out")
    assert field in err, err


def test_history_channels_that_match_are_accepted():
    from montecarlo.schema import load_campaign

    c = load_campaign(ROOT / "configs" / "quickstart.yaml")
    assert c.spec.output.history_channels  # the defaults and the bundled files stay valid


# ----------------------------------------------------------- 9. tracebacks -> one line
def test_unreadable_input_files_are_one_line(tmp_path, capsys):
    binary = tmp_path / "b.yaml"
    binary.write_bytes(b"\x7fELF\x00\x01\xd0\xff" * 64)
    latin = tmp_path / "l.yaml"
    latin.write_bytes("name: caf\xe9\n".encode("latin-1"))
    for path, word in ((tmp_path, "directory"), (binary, "binary"), (latin, "UTF-8")):
        refused(capsys, ["campaign", path, "--out", tmp_path / "o", "--workers", "1"], word)
        refused(capsys, ["fly", path], word)
        refused(capsys, ["stability", path], word)
    assert not (tmp_path / "o").exists()


def test_campaign_naming_a_directory_as_vehicle_is_a_problem(tmp_path, capsys):
    p = tmp_path / "c.yaml"
    p.write_text(f"vehicle: {tmp_path}\nseed: 1\nmodels: [pendulum]\ndraws: 1\nduration_s: 5.0\n")
    err = campaign_problems(capsys, p, tmp_path / "out")
    assert "vehicle: " in err and "is a directory" in err


@pytest.mark.parametrize("argv, flag", [
    ([*TANK_SIM, "--out", "{d}"], "--out"),
    ([*TANK_SIM, "--out", "{d}/missing/x.parquet"], "--out"),
    ([*TANK_SIM, "--plot", "{d}"], "--plot"),
    (["fly", BOOSTER, "--out", "{d}/missing/x.parquet"], "--out"),
    (["fly", BOOSTER, "--plot", "{d}"], "--plot"),
    (["response", "--model", "duffing", "--epsilon", "0.01", "--plot", "{d}/missing/r.png"], "--plot"),
    (["stability", BOOSTER, "--plot", "{d}/missing/s.png"], "--plot"),
    (["campaign", ROOT / "configs" / "quickstart.yaml", "--out", "{d}/file.txt"], "--out"),
    (["replay", "{d}", "--run", "0", "--plot", "{d}"], "--plot"),
    (["report", "{d}", "--out", "{d}/file.txt"], "--out"),
])
def test_unwritable_outputs_are_refused_before_simulating(tmp_path, capsys, monkeypatch, argv, flag):
    import delta_sim.analysis.tank_sim as ts
    import delta_sim.sim as sim

    (tmp_path / "file.txt").write_text("x")
    monkeypatch.setattr(ts, "run_tank_sim", lambda *a, **k: pytest.fail("simulated first"))
    monkeypatch.setattr(sim, "simulate", lambda *a, **k: pytest.fail("simulated first"))
    refused(capsys, [str(a).replace("{d}", str(tmp_path)) for a in argv], flag)


def _fake_campaign_dir(tmp_path) -> Path:
    from montecarlo.engine import run_campaign
    from montecarlo.schema import load_campaign
    from montecarlo.testing import FAKE_BACKEND

    camp = load_campaign(ROOT / "tests" / "data" / "campaigns" / "fake_campaign.yaml", backend=FAKE_BACKEND)
    camp = dataclasses.replace(camp, spec=camp.spec.model_copy(update={"draws": 4, "chunk_size": 2}))
    out = tmp_path / "results"
    run_campaign(camp, out, backend=FAKE_BACKEND, progress=False)
    return out


def test_damaged_manifest_and_runs_table_are_one_line(tmp_path, capsys):
    from montecarlo.replay import replay
    from delta_sim.errors import InputError
    from montecarlo.testing import FAKE_BACKEND

    d = _fake_campaign_dir(tmp_path)
    good_manifest = (d / "manifest.json").read_bytes()
    (d / "manifest.json").write_text('{"chunks": {"000000-0')  # truncated
    refused(capsys, ["replay", d, "--run", "0"], "manifest.json is damaged")
    refused(capsys, ["campaign", ROOT / "configs" / "quickstart.yaml", "--out", d, "--resume",
                     "--workers", "1", "--no-progress"], "--out", "manifest.json is damaged")
    (d / "manifest.json").write_bytes(good_manifest)
    (d / "manifest.journal").write_bytes(b'{"chunk": "000000-0\n')  # a complete line, damaged
    refused(capsys, ["replay", d, "--run", "0"], "manifest.journal is damaged at line 1")
    refused(capsys, ["campaign", ROOT / "configs" / "quickstart.yaml", "--out", d, "--resume",
                     "--workers", "1", "--no-progress"], "--out", "manifest.journal is damaged at line 1")
    (d / "manifest.journal").unlink()
    runs = d / "runs.parquet"
    runs.write_bytes(runs.read_bytes()[:100])  # truncate -s 100
    with pytest.raises(InputError, match="runs.parquet is damaged"):
        replay(d, 0, backend=FAKE_BACKEND)
    refused(capsys, ["report", d, "--out", tmp_path / "rep"], "runs.parquet", "not a readable parquet")


def test_scheduler_that_is_not_an_address(tmp_path, capsys):
    refused(capsys, ["campaign", ROOT / "configs" / "quickstart.yaml", "--out", tmp_path / "o",
                     "--scheduler", "not-an-address"], "--scheduler", "tcp://host:8786")
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("argv, flag", [
    (["tank", "--radius", "1e300", "--fill-height", "1", "--accel", "9.8"], "--radius"),
    ([*TANK_SIM, "--eta", "1e300"], "--eta"),
    (["tank", *TANK, "--modes", "1e400"], "--modes"),
    (["fly", BOOSTER, "--duration", "1e309"], "--duration"),
])
def test_absurd_magnitudes_are_one_line_not_overflow(capsys, argv, flag):
    refused(capsys, argv, flag)


def test_a_negative_number_after_a_flag_is_a_number(capsys):
    # was "argument --viscosity: expected one argument": now the value itself is judged
    refused(capsys, ["tank", *TANK, "--viscosity", "-1e-6"], "--viscosity: must be a finite positive")
    assert main([*TANK_SIM, "--y0", "-1e-5", "--z0", "-.5e-5", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["inputs"]["x0"][:2] == [-1e-5, -0.5e-5]


def test_fly_checks_its_arguments_before_designing_the_autopilot(capsys, monkeypatch):
    import delta_sim.control.schedule as sch

    monkeypatch.setattr(sch, "vehicle_with_designed_autopilot", lambda v: pytest.fail("designed first"))
    refused(capsys, ["fly", BOOSTER, "--dt", "0.003"], "--dt", "autopilot period")
    refused(capsys, ["fly", BOOSTER, "--dt", "1e-9"], "--dt", "CPU-hours")
    refused(capsys, ["fly", BOOSTER, "--output-rate", "7"], "--output-rate")
    refused(capsys, ["fly", BOOSTER, "--duration", "-5"], "--duration")


# ---------------------------------------------------------------- 10. doubtful input
def test_tank_sim_out_must_be_parquet(tmp_path, capsys):
    refused(capsys, [*TANK_SIM, "--out", tmp_path / "o.txt"], "--out", ".parquet")
    assert not (tmp_path / "o.txt").exists()


@pytest.mark.parametrize("model, flag, value", [
    ("duffing", "--cs", "1.0"), ("duffing", "--alpha", "0.5"), ("spherical", "--fill-ratio", "1.0"),
    ("bauer", "--truncation", "cubic"), ("duffing", "--truncation", "exact"),
])
def test_a_flag_the_model_ignores_is_refused(capsys, model, flag, value):
    refused(capsys, ["response", "--model", model, "--epsilon", "0.01", flag, value], flag, model)


def test_process_executor_with_a_scheduler_is_refused(tmp_path, capsys):
    refused(capsys, ["campaign", ROOT / "configs" / "quickstart.yaml", "--out", tmp_path / "o",
                     "--executor", "process", "--scheduler", "tcp://127.0.0.1:8786"],
            "--scheduler", "--executor dask")


def test_tank_sim_that_went_non_finite_exits_non_zero(capsys):
    rc = main(["tank-sim", "--model", "spherical", "--radius", "0.15", "--fill-height", "0.3",
               "--accel", "9.8", "--eta", "1.0", "--epsilon", "0.2", "--periods", "50",
               "--steps-per-period", "50"])
    _, err = capsys.readouterr()
    assert rc == 1 and "nonfinite" in err and "hemisphere" in err


# ------------------------------------------------ 11. detector defaults from the vehicle
@pytest.mark.parametrize("vehicle", [BOOSTER, DESIGNED])
def test_default_detection_does_not_flag_nominal_flights(tmp_path, vehicle):
    """A campaign without a detection section, flying the nominal vehicle (no dispersions)
    to burnout: no unstable or diverged tank, and the pendulum never rotary. With the
    schema's former fixed defaults (window 4 s, episode 10 s, growth fit 8 s) the same
    histories are flagged unstable (the LOX response to the 12-16 s yaw doublet)."""
    from montecarlo.detect import Thresholds, detect_tank
    from montecarlo.runner import run_chunk
    from montecarlo.schema import load_campaign

    p = campaign_file(tmp_path, "draws: 1\nduration_s: null\noutput: {keep_histories: all, history_channels: ['tank.*']}\n",
                      vehicle)
    c = load_campaign(p)
    det = c.spec.detection
    # derived: 3 lift-off LOX periods (1.69 s, Eq 1) -> 5.5 s; 3 windows; 2 x (8 s kick + window)
    assert (det.window_s, det.min_duration_s, det.growth_window_s) == (5.5, 16.5, 27.0)
    res = run_chunk(c, [0])
    rows = res.rows.to_pandas().set_index("model")
    assert (rows.status == "ok").all()
    assert not rows.unstable.any() and not rows.diverged.any(), rows[["unstable", "diverged"]]
    assert not rows.loc["pendulum", "rotary"]
    # the same flights with the old fixed defaults: flagged (the defect)
    old = Thresholds(window_s=4.0, min_duration_s=10.0, growth_window_s=8.0)
    h = res.histories["pendulum"].to_pandas()
    t = h.t_s.to_numpy()
    lox = detect_tank(t, *(h[f"tank.lox.{k}"].to_numpy() for k in ("y_m", "z_m", "ydot_m_s", "zdot_m_s")),
                      1.83, old)
    assert lox.unstable


def test_derived_windows_fit_a_short_flight(tmp_path):
    from montecarlo.schema import load_campaign

    c = load_campaign(campaign_file(tmp_path, "draws: 1\nduration_s: 12.0\n"))
    det = c.spec.detection
    assert det.window_s == 5.5 and det.min_duration_s == 12.0 and det.growth_window_s == 12.0


def test_library_simulate_refuses_a_flight_that_cannot_finish_before_allocating():
    # the library path too (not only the CLI and campaigns): dt 1e-9 s over a 159 s burn is
    # 1.6e11 RK4 steps (~146 CPU-hours and a recorded array of terabytes)
    import delta_sim.sim as sim
    from delta_sim.errors import InputError
    from delta_sim.vehicle import load_vehicle

    v = load_vehicle(ROOT / "vehicles" / "representative_booster.yaml")
    with pytest.raises(InputError, match=r"dt_s: .*RK4 steps") as exc:
        sim.prepare([v], "bauer", None, 1e-9, 20.0)
    assert exc.value.field == "dt_s"
