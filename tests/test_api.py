"""The public library API (``import delta_sim``): light to import, one default autopilot
everywhere (library, CLI, campaigns), plots that leave matplotlib's backend alone, and the
example script of docs/examples."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import delta_sim
from delta_sim.errors import InputError

ROOT = Path(__file__).resolve().parents[1]
BOOSTER = ROOT / "vehicles" / "representative_booster.yaml"
DESIGNED = ROOT / "vehicles" / "representative_booster_designed.yaml"


def _python(code: str, **env) -> str:
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT,
                         env={**os.environ, "PYTHONPATH": str(ROOT), **env}, timeout=300)
    assert out.returncode == 0, out.stderr
    return out.stdout


# ------------------------------------------------------------------------ the namespace
def test_every_public_name_resolves_and_is_documented():
    for name in delta_sim.__all__:
        obj = getattr(delta_sim, name)
        if callable(obj):
            assert (obj.__doc__ or "").strip(), f"delta_sim.{name} has no docstring"
    with pytest.raises(AttributeError):
        delta_sim.no_such_name  # noqa: B018


def test_import_and_the_tank_command_stay_light():
    """``import delta_sim`` and ``delta-sim tank`` load neither python-control nor the flight
    kernels (issue 11): the names load on first use."""
    code = ("import sys, delta_sim\n"
            "heavy = ('control', 'delta_sim.control', 'delta_sim.sim', 'delta_sim.dynamics.vehicle_rhs', "
            "'montecarlo', 'matplotlib', 'pandas')\n"
            "print(sorted(m for m in heavy if m in sys.modules))\n"
            "delta_sim.tank_modes(1.0, 1.0, 9.81)\n"
            "from delta_sim.cli import main\n"
            "main(['tank', '--radius', '1', '--fill-height', '1', '--accel', '9.81', '--json'])\n"
            "print(sorted(m for m in heavy if m in sys.modules))\n")
    lines = _python(code).strip().splitlines()
    assert lines[0] == "[]" and lines[-1] == "[]", lines


# ---------------------------------------------------------------------- the autopilot
def test_designed_default_is_the_designed_vehicle_file_bit_for_bit():
    """``simulate(vehicle)`` designs the autopilot (the default); the result equals flying
    vehicles/representative_booster_designed.yaml (the frozen design, tools/designed_vehicle.py)
    through the propagator as written, and a discrete-autopilot file is flown as written."""
    from delta_sim.sim import simulate as fly_as_written

    v = delta_sim.load_vehicle(BOOSTER)
    api = delta_sim.simulate(v, duration_s=2.0)
    ref = fly_as_written(delta_sim.load_vehicle(DESIGNED), duration_s=2.0)
    assert api.meta["autopilot"] == "designed"
    for k, x in ref.channels.items():
        np.testing.assert_array_equal(api.channels[k], x, err_msg=k)
    again = delta_sim.simulate(str(DESIGNED), duration_s=2.0)  # a path; discrete: as written
    np.testing.assert_array_equal(again.channels["gimbal_yaw_rad"], ref.channels["gimbal_yaw_rad"])
    pd_flight = delta_sim.simulate([v], duration_s=2.0, autopilot="file")[0]
    file_ref = fly_as_written(v, duration_s=2.0)
    np.testing.assert_array_equal(pd_flight.channels["gimbal_pitch_rad"], file_ref.channels["gimbal_pitch_rad"])


@pytest.mark.parametrize("kwargs, field", [({"autopilot": "pd"}, "autopilot"),
                                           ({"slosh_model": "bogus"}, "slosh_model")])
def test_bad_arguments_name_the_field(kwargs, field):
    with pytest.raises(InputError) as ei:
        delta_sim.simulate(delta_sim.load_vehicle(BOOSTER), duration_s=1.0, **kwargs)
    assert ei.value.field == field
    with pytest.raises(InputError) as ei:
        delta_sim.simulate(42)
    assert ei.value.field == "vehicles"


def _campaign_file(tmp_path, name, vehicle, extra=""):
    p = tmp_path / f"{name}.yaml"
    p.write_text(f"""
name: {name}
vehicle: {vehicle}
draws: 2
seed: 11
duration_s: 3.0
models: [pendulum]
chunk_size: 2
detection: {{window_s: 1.0, min_duration_s: 2.0, growth_window_s: 2.0}}
{extra}
dispersions:
  - {{path: tanks.lox.zeta_r, dist: uniform, low: 0.002, high: 0.02}}
""")
    return p


def test_campaign_default_designs_once_on_the_nominal_vehicle(tmp_path):
    """``autopilot: designed`` (the default) flies what the designed vehicle file flies;
    ``autopilot: file`` the file's PD; dispersing autopilot.* with a design is refused."""
    from montecarlo.runner import run_chunk
    from montecarlo.schema import CampaignError, load_campaign

    designed = load_campaign(_campaign_file(tmp_path, "d", BOOSTER))
    frozen = load_campaign(_campaign_file(tmp_path, "f", DESIGNED))
    filepd = load_campaign(_campaign_file(tmp_path, "p", BOOSTER, "autopilot: file"))
    assert designed.vehicle_mapping["autopilot"] == frozen.vehicle_mapping["autopilot"]
    assert "pd" in filepd.vehicle_mapping["autopilot"]
    rows = [run_chunk(c, [0, 1]).rows.to_pandas() for c in (designed, frozen, filepd)]
    cols = [c for c in rows[0].columns if c.startswith("flight.") or c.endswith("max_amplitude_m")]
    assert rows[0][cols].equals(rows[1][cols])
    assert not rows[0][cols].equals(rows[2][cols])
    bad = _campaign_file(tmp_path, "b", BOOSTER).read_text() + (
        "  - {path: autopilot.pd.bandwidth_rad_s, dist: uniform, low: 1.2, high: 1.8}\n")
    (tmp_path / "b.yaml").write_text(bad)
    with pytest.raises(CampaignError) as ei:
        load_campaign(tmp_path / "b.yaml")
    assert [p.field for p in ei.value.problems] == ["dispersions[1].path"]
    assert "autopilot: file" in ei.value.problems[0].message


def test_bundled_configs_fly_the_autopilot_their_numbers_were_made_with():
    """configs/quickstart.yaml and rotary_ascent.yaml were flown with the file PD (docs/study.md);
    the marginal and tuned variants fly the discrete design of the designed vehicle file."""
    import yaml

    want = {"quickstart.yaml": "file", "rotary_ascent.yaml": "file",
            "rotary_ascent_marginal.yaml": "designed", "rotary_ascent_tuned.yaml": "designed"}
    for name, mode in want.items():
        cfg = yaml.safe_load((ROOT / "configs" / name).read_text())
        assert cfg["autopilot"] == mode, name
        if mode == "designed":
            veh = yaml.safe_load((ROOT / "configs" / cfg["vehicle"]).read_text())
            assert "discrete" in veh["autopilot"], name  # flown as written: nothing re-designed


# ------------------------------------------------------------------------- the result
def test_flight_result_exports(tmp_path):
    res = delta_sim.simulate(delta_sim.load_vehicle(BOOSTER), duration_s=1.0, autopilot="file",
                             slosh_model="spring")
    df = res.to_pandas()
    assert list(df.columns) == ["t_s", *res.channels] and len(df) == len(res.t_s)
    out = tmp_path / "f.parquet"
    out.write_bytes(b"an older file")
    res.to_parquet(out)
    frame, meta = delta_sim.read_flight_parquet(out)
    assert frame.equals(df)
    assert (meta["slosh_model"], meta["autopilot"], meta["status"]) == ("spring", "file", "ok")
    assert meta["summary"]["final_time_s"] == res.summary["final_time_s"]
    assert sorted(f.name for f in tmp_path.iterdir()) == ["f.parquet"]  # written beside, renamed over
    fig = res.plot(tmp_path / "f.png")
    assert (tmp_path / "f.png").stat().st_size > 20_000 and len(fig.axes) >= 12


# ----------------------------------------------------------------------------- plotting
def test_no_module_switches_the_matplotlib_backend():
    pat = re.compile(r"matplotlib\.use\(|import matplotlib\.pyplot|from matplotlib import pyplot")
    hits = [str(p.relative_to(ROOT)) for d in ("delta_sim", "montecarlo") for p in (ROOT / d).rglob("*.py")
            if pat.search(p.read_text())]
    assert hits == []


def test_plotting_leaves_the_backend_unchanged(tmp_path):
    """Each plotting entry point, run under the 'svg' backend: the backend is still 'svg'
    afterwards (a ``matplotlib.use("Agg")`` anywhere fails) and pyplot's figure registry is
    empty (python-control imports pyplot; nothing of ours registers a figure there)."""
    code = f"""
import sys, matplotlib, numpy as np
out = {str(tmp_path)!r}
before = matplotlib.get_backend()
import delta_sim
from delta_sim.sim import FlightResult
from delta_sim.plotting.figures import _append_caption
from delta_sim.plotting.response import plot_response
from delta_sim.plotting.tank_sim import plot_tank_sim
from delta_sim.analysis.harmonic import make_system
from delta_sim.analysis.hb_response import compute_response
r = delta_sim.run_tank_sim("bauer", 0.1519, 0.3, 9.80665, 1.01, epsilon=0.0054, periods=20)
plot_tank_sim(r, out + "/t.png"); _append_caption(out + "/t.png", "caption")
plot_response(compute_response(make_system("duffing", 0.01), 0.9, 1.1, 20, None), out + "/r.png")
t = np.linspace(0, 1, 11)
ch = {{k: np.zeros(11) for k in ("altitude_m", "speed_m_s", "inertial_speed_m_s", "mach", "q_pa",
     "roll_torque_n_m", "alpha_rad", "beta_rad", "gimbal_pitch_rad", "gimbal_yaw_rad")}}
for k in ("roll", "pitch", "yaw"):
    ch[f"attitude_error_{{k}}_rad"] = np.zeros(11); ch[f"{{k}}_rate_rad_s"] = np.zeros(11)
for k in ("y_m", "z_m", "omega_rad_s", "force_y_n", "force_z_n"):
    ch[f"tank.lox.{{k}}"] = np.ones(11)
FlightResult("ok", "synthetic", t, ch, {{}}, ("lox",)).plot(out + "/f.png")
v = delta_sim.load_vehicle({str(BOOSTER)!r})
delta_sim.stability_analysis(v, [20.0], critical=False).plot(out + "/s.png")
pyplot = sys.modules.get("matplotlib.pyplot")
print(before, matplotlib.get_backend(), pyplot.get_fignums() if pyplot else [])
"""
    assert _python(code, MPLBACKEND="svg").split() == ["svg", "svg", "[]"]
    assert all((tmp_path / f).stat().st_size > 5_000 for f in ("t.png", "r.png", "f.png", "s.png"))


def test_replay_plot_leaves_the_backend_unchanged(tmp_path):
    """plot_replay on a FakeBackend campaign (montecarlo.testing), under the 'svg' backend."""
    code = f"""
import sys, matplotlib
from montecarlo.testing import FakeBackend
from montecarlo.schema import load_campaign
from montecarlo.engine import run_campaign
from montecarlo.replay import plot_replay, replay
b = FakeBackend()
c = load_campaign({str(ROOT / "tests" / "data" / "campaigns" / "fake_campaign.yaml")!r}, backend=b)
run_campaign(c, {str(tmp_path / "c")!r}, workers=1, backend=b, progress=False)
plot_replay(replay({str(tmp_path / "c")!r}, 0, backend=b), {str(tmp_path / "r.png")!r})
print(matplotlib.get_backend(), "matplotlib.pyplot" in sys.modules)
"""
    assert _python(code, MPLBACKEND="svg").split() == ["svg", "False"]
    assert (tmp_path / "r.png").stat().st_size > 5_000


# ------------------------------------------------------------------------------ example
def test_quick_tour_runs(tmp_path):
    """docs/examples/quick_tour.py, with 4 s flights (the script's own checks must hold)."""
    out = subprocess.run([sys.executable, str(ROOT / "docs" / "examples" / "quick_tour.py"),
                          str(tmp_path), "4"], capture_output=True, text=True, cwd=tmp_path,
                         env={**os.environ, "PYTHONPATH": str(ROOT)}, timeout=600)
    assert out.returncode == 0, out.stderr[-3000:]
    assert "run 2 replays exactly: True" in out.stdout
    for f in ("flight.parquet", "flight.png", "stability.png", "campaign/runs.parquet"):
        assert (tmp_path / f).stat().st_size > 1000, f
    assert json.loads((tmp_path / "campaign" / "manifest.json").read_text())


def test_no_test_turns_an_import_error_into_a_skip():
    """Nothing skips in a plain clone: an import regression must fail (no importorskip).
    The NESC check-case data is vendored in delta_sim/data/nesc, so those tests need nothing outside."""
    hits = [p.name for p in (ROOT / "tests").glob("*.py") if "importorskip(" in p.read_text()
            and p.name != "test_api.py"]
    assert hits == []


def test_library_errors_name_the_field_and_the_cli_the_flag(tmp_path, capsys):
    from delta_sim.cli import main
    from montecarlo.engine import run_campaign
    from montecarlo.executors import open_executor
    from montecarlo.replay import replay
    from montecarlo.schema import load_campaign
    from montecarlo.testing import FakeBackend

    fake = ROOT / "tests" / "data" / "campaigns" / "fake_campaign.yaml"
    c = load_campaign(fake, backend=FakeBackend())
    for call, field in ((lambda: run_campaign(c, tmp_path / "a", workers=0, backend=FakeBackend()), "workers"),
                        (lambda: open_executor("threads", 1), "executor"),
                        (lambda: replay(tmp_path, 0), "out_dir")):
        with pytest.raises(InputError) as ei:
            call()
        assert ei.value.field == field
    for argv, flag in ((["campaign", str(fake), "--out", str(tmp_path / "b"), "--workers", "0"], "--workers"),
                       (["replay", str(tmp_path), "--run", "0"], "DIR")):
        assert main(argv) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and f": {flag}: " in err[0], err
    assert not (tmp_path / "b").exists()  # refused before anything was written
