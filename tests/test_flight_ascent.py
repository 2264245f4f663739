"""The representative booster's first-stage flight: a sensible ascent, mass and slosh parameters
that follow the propellant (Eqs 1, 3, 28-29), batch independence, failures as data, the CLI."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from delta_sim.cli import main
from delta_sim.kernel_interface import StateLayout
from delta_sim.sim import prepare, results_from, run_prepared, simulate
from delta_sim.slosh.modal import tank_modes
from delta_sim.vehicle import Vehicle, load_vehicle
from delta_sim.vehicle.arrays import nominal_tank_masses, pd_schedule
from delta_sim.vehicle.mass_properties import GBAR_MIN
from delta_sim.vehicle.propulsion import burnout_time

ROOT = Path(__file__).resolve().parents[1]
BOOSTER = ROOT / "vehicles" / "representative_booster.yaml"
#: the flat-bottomed variant: its slosh modes are the closed forms Eqs 1-3 at every fill
FLAT = ROOT / "vehicles" / "representative_booster_flat.yaml"


@pytest.fixture(scope="module")
def booster():
    return load_vehicle(BOOSTER)


@pytest.fixture(scope="module")
def flight(booster):
    return simulate(booster, slosh_model="bauer")


def test_sensible_ascent_to_burnout(booster, flight):
    s = flight.summary
    assert flight.status == "ok", flight.message
    assert s["burnout_time_s"] == pytest.approx(burnout_time(booster.model), abs=1e-9)
    assert flight.t_s[-1] == pytest.approx(s["burnout_time_s"], abs=1e-9)
    # a Falcon-9-class first stage (the file's numbers): MECO at 60-120 km, 2-3.5 km/s,
    # max q 25-45 kPa near Mach 1-2, the attitude held within a few degrees
    assert 60e3 < s["altitude_m"] < 120e3
    assert 2000.0 < s["speed_m_s"] < 3500.0
    assert 25e3 < s["max_q_pa"] < 45e3
    i = int(np.argmax(flight.channels["q_pa"]))
    assert 0.9 < flight.channels["mach"][i] < 2.5
    assert s["max_attitude_error_deg"] < 5.0
    for t in flight.tanks:
        assert 0.0 < s[f"tank.{t}.max_slosh_amplitude_m"] < 0.3 * s[f"tank.{t}.radius_m"]
    # the altitude rises monotonically and the mass falls by the propellant burnt
    assert np.all(np.diff(flight.channels["altitude_m"]) > 0.0)
    m = flight.channels["mass_kg"]
    burnt = sum(t.load_kg for t in booster.model.tanks.values()) - sum(nominal_tank_masses(booster.model, flight.t_s[-1]).values())
    assert m[0] - m[-1] == pytest.approx(burnt, rel=1e-9)


def test_slosh_parameters_follow_eqs_1_3_and_28():
    """omega (Eq 1), m_s (Eq 3) and the smooth-wall zeta_t (Eqs 28-29) re-evaluated from the
    current fill and axial acceleration at every sample, equal to slosh.modal / slosh.damping:
    the flat-bottomed variant (the domed booster's modes are its tables':
    tests/test_tank_shapes_flight.py)."""
    from delta_sim.slosh.damping import smooth_wall_damping

    booster = load_vehicle(FLAT)
    flight = simulate(booster, slosh_model="bauer")

    c = flight.channels
    for name, tank in booster.model.tanks.items():
        h = c[f"tank.{name}.fill_height_m"]
        mliq = c[f"tank.{name}.liquid_mass_kg"]
        assert np.allclose(h, mliq / (tank.density_kg_m3 * math.pi * tank.radius_m**2), rtol=1e-13)
        g = np.maximum(c["axial_accel_m_s2"], GBAR_MIN)
        for j in range(0, len(h), 97):
            tm = tank_modes(tank.radius_m, h[j], g[j], liquid_mass_kg=mliq[j])
            assert c[f"tank.{name}.omega_rad_s"][j] == pytest.approx(tm.first.omega_rad_s, rel=1e-12)
            assert c[f"tank.{name}.slosh_mass_kg"][j] == pytest.approx(tm.first.mass_kg, rel=1e-12)
            assert c[f"tank.{name}.zeta_t"][j] == pytest.approx(
                smooth_wall_damping(tank.viscosity_m2_s, tank.radius_m, g[j]), rel=1e-12)
        w = c[f"tank.{name}.omega_rad_s"]
        assert w.max() / w.min() > 1.5  # it really varies along the flight (acceleration, fill)
        assert np.all(c[f"tank.{name}.zeta_r"] == tank.zeta_r)


def test_tank_drains_by_the_integral_of_mass_flow(booster):
    """A throttle schedule that changes the flow: the propellant removed from each tank equals
    the integral of its share of mdot (exact piecewise-linear integral; RK4 integrates a
    piecewise-linear rate exactly between kinks that fall on step boundaries)."""
    raw = booster.to_mapping()
    raw["engines"]["throttle"] = [{"time_s": 0.0, "throttle": 1.0}, {"time_s": 10.0, "throttle": 0.8},
                                  {"time_s": 25.0, "throttle": 0.9}, {"time_s": 30.0, "throttle": 1.0}]
    v = Vehicle.from_mapping(raw)
    res = simulate(v, slosh_model="spring", duration_s=40.0)
    assert res.status == "ok"
    expect = nominal_tank_masses(v.model, 40.0)
    for name, tank in v.model.tanks.items():
        got = res.channels[f"tank.{name}.liquid_mass_kg"]
        assert got[-1] == pytest.approx(expect[name], abs=1e-6)
    total_flow = np.trapezoid(res.channels["mass_flow_kg_s"], res.t_s) if hasattr(np, "trapezoid") else np.trapz(res.channels["mass_flow_kg_s"], res.t_s)
    removed = sum(t.load_kg for t in v.model.tanks.values()) - sum(expect.values())
    assert total_flow == pytest.approx(removed, rel=1e-9)
    assert res.channels["mass_flow_kg_s"].max() / res.channels["mass_flow_kg_s"].min() == pytest.approx(1.25, rel=1e-9)


def test_batch_results_are_bit_identical_to_single_runs(booster):
    raw = booster.to_mapping()
    raw["tanks"]["lox"]["zeta_r"] = 0.002
    other = Vehicle.from_mapping(raw)
    single = simulate(booster, slosh_model="bauer_split", duration_s=30.0)
    batch = simulate([other, booster, other], slosh_model="bauer_split", duration_s=30.0)
    chunked = []
    simulate(booster, slosh_model="bauer_split", duration_s=30.0, progress=lambda d, t: chunked.append(d))
    assert len(chunked) >= 2  # the progress path runs in several compiled chunks
    again = simulate(booster, slosh_model="bauer_split", duration_s=30.0, progress=lambda d, t: None)
    for name, a in single.channels.items():
        assert np.array_equal(a, batch[1].channels[name], equal_nan=True), name
        assert np.array_equal(a, again.channels[name], equal_nan=True), name
    assert not np.array_equal(single.channels["tank.lox.y_m"], batch[0].channels["tank.lox.y_m"])


def test_the_record_rate_does_not_change_the_flight(booster):
    # a record evaluates the RHS at the next step's start, and the propagator reuses that
    # evaluation as the step's first RK4 stage: at 50 Hz every record is followed by a
    # flight-computer sample (which changes the commands the stage was evaluated with), at
    # 20 Hz every other one, at 0.5 Hz the records are 400 steps apart; the flight through
    # the throttle ramp (125-130 s, where t + h and the next step's t differ in the last bit
    # at some steps) must be the same bit for bit
    runs = {hz: prepare([booster], "bauer_split", 140.0, output_rate_hz=hz) for hz in (50.0, 20.0, 0.5)}
    for p in runs.values():
        run_prepared(p)
    res = {hz: results_from(p)[0] for hz, p in runs.items()}
    ref = runs[0.5]
    for hz, p in runs.items():
        assert np.array_equal(p.X, ref.X), hz  # the state at the end
        assert np.array_equal(p.DISC, ref.DISC), hz
    t50, t20 = res[50.0].t_s, res[20.0].t_s
    common, i50, i20 = np.intersect1d(t50, t20, return_indices=True)
    assert len(common) > 1000 and common[-1] > 130.0
    assert set(res[50.0].channels) == set(res[20.0].channels)
    for name, a in res[50.0].channels.items():
        assert np.array_equal(a[i50], res[20.0].channels[name][i20], equal_nan=True), name


def test_failures_are_data(booster):
    # (1) a destabilising autopilot (the PD gains with the wrong sign): loss of control
    raw = booster.to_mapping()
    del raw["autopilot"]["pd"]
    raw["autopilot"]["discrete"] = [{"time_s": p["time_s"], "a": [], "b": [], "c": [[], [], []],
                                     "d": (-p["d"]).tolist()} for p in pd_schedule(booster.model)]
    res = simulate(Vehicle.from_mapping(raw), slosh_model="bauer", duration_s=60.0)
    assert res.status == "limits" and "attitude error" in res.message
    assert res.t_s[-1] < 60.0
    # (2) a spherical pendulum started outside its hemisphere (r > L): non-finite, named
    prep = prepare([booster], "spherical", 5.0)
    lay = StateLayout(prep.batch.tanks)
    prep.X[0, lay.slosh("lox").start] = 1.5  # L = a / (eps1 tanh) ~ 1.0 m
    run_prepared(prep)
    res = results_from(prep)[0]
    assert res.status == "nonfinite" and "tank.lox" in res.message


def test_cli_fly_json_parquet_plot(tmp_path, capsys):
    out = tmp_path / "f.parquet"
    png = tmp_path / "f.png"
    rc = main(["fly", str(BOOSTER), "--slosh", "spring", "--duration", "6", "--json",
               "--out", str(out), "--plot", str(png)])
    assert rc == 0
    summ = json.loads(capsys.readouterr().out)
    assert summ["status"] == "ok" and summ["final_time_s"] == pytest.approx(6.0)
    assert summ["autopilot"] == "designed"
    import pyarrow.parquet as pq

    tab = pq.read_table(out)
    assert "tank.lox.y_m" in tab.column_names and "altitude_m" in tab.column_names
    md = tab.schema.metadata
    assert md[b"delta_sim.slosh_model"] == b"spring"
    assert json.loads(md[b"delta_sim.summary"])["max_q_pa"] == pytest.approx(summ["max_q_pa"])
    assert png.stat().st_size > 10_000


@pytest.mark.parametrize("argv, words", [
    (["fly", "no_such_vehicle.yaml"], "no such file"),
    (["fly", str(BOOSTER), "--slosh", "liquid"], "invalid choice"),
    (["fly", str(BOOSTER), "--dt", "0.003"], "--dt"),
    (["fly", str(BOOSTER), "--duration", "-1"], "--duration"),
    (["fly", str(BOOSTER), "--out", "x.csv"], "--out"),
])
def test_cli_bad_input_exits_2_with_one_line(argv, words, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and words in err


def test_cli_malformed_vehicle_names_the_field(tmp_path, capsys):
    import yaml

    raw = yaml.safe_load(BOOSTER.read_text())
    raw["tanks"]["lox"]["radius_m"] = 0.0
    p = tmp_path / "v.yaml"
    p.write_text(yaml.safe_dump(raw))
    assert main(["fly", str(p)]) == 2
    err = capsys.readouterr().err.strip()
    assert "tanks.lox.radius_m" in err and len(err.splitlines()) == 1


def test_cli_fly_designed_and_file_autopilots_both_fly_the_manoeuvre(capsys):
    """The default flies the python-control design (issue: fly on the designed, scheduled,
    discretised autopilot); both laws must hold the 1 deg yaw doublet to a few degrees."""
    out = {}
    for ap in ("designed", "file"):
        assert main(["fly", str(BOOSTER), "--slosh", "bauer", "--duration", "40", "--json",
                     "--autopilot", ap]) == 0
        out[ap] = json.loads(capsys.readouterr().out)
    for doc in out.values():
        assert doc["status"] == "ok"
        assert 0.5 < doc["max_attitude_error_deg"] < 5.0
    # they are different control laws, so the gimbal histories differ
    assert out["designed"]["max_gimbal_deg"] != out["file"]["max_gimbal_deg"]
