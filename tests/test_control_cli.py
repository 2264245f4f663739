"""``delta-sim stability`` and the vehicle -> PlantPoint path (representative_booster.yaml)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from delta_sim.cli import OneLineParser
from delta_sim.cli import stability as cli_stability
from delta_sim.control.vehicle_points import plant_points_from_vehicle
from delta_sim.errors import InputError
from delta_sim.slosh.modal import tank_modes

VEHICLE = str(Path(__file__).resolve().parents[1] / "vehicles" / "representative_booster.yaml")
#: the flat-bottomed variant: its slosh modes are the closed forms (Eqs 1-4)
FLAT = str(Path(__file__).resolve().parents[1] / "vehicles" / "representative_booster_flat.yaml")


def _run(argv):
    p = OneLineParser(prog="delta-sim")
    sub = p.add_subparsers(dest="command")
    cli_stability.register(sub)
    args = p.parse_args(["stability", *argv])
    return args.func(args)


@pytest.fixture(scope="module")
def vehicle():
    from delta_sim.vehicle import load_vehicle

    return load_vehicle(VEHICLE)


@pytest.fixture(scope="module")
def flight(vehicle):
    from delta_sim import sim
    res = sim.simulate(vehicle, slosh_model="none", duration_s=70.0, output_rate_hz=10.0)
    assert res.status == "ok"
    return res


def test_json_rows_have_the_documented_keys_and_meet_requirements(capsys):
    rc = _run([VEHICLE, "--times", "10:60:25", "--json", "--no-critical"])
    assert rc == 0
    doc = json.loads(capsys.readouterr().out)
    assert [r["t_s"] for r in doc["rows"]] == [10.0, 35.0, 60.0]
    for r in doc["rows"]:
        assert {"t_s", "gm_low_db", "gm_high_db", "pm_deg", "crossover_rad_s", "slosh"} <= set(r)
        assert r["gm_low_db"] >= 6.0 and r["gm_high_db"] >= 6.0 and r["pm_deg"] >= 30.0
        assert {s["tank"] for s in r["slosh"]} == {"lox", "fuel"}
        for s in r["slosh"]:
            assert {"tank", "freq_hz", "damping", "unstable"} <= set(s)
            assert not s["unstable"]  # nominal damping (1 % LOX, 0.5 % fuel)


def test_zero_slosh_damping_is_reported_as_unstable_near_lift_off(capsys):
    """Measured on the representative booster: with no slosh damping at all the LOX mode is
    slightly unstable at lift-off (closed-loop zeta -0.05 % at T = 0 s) and stabilised by the
    autopilot from ~10 s on (+0.16 % at 20 s)."""
    _run([VEHICLE, "--times", "0,20", "--slosh-damping", "0", "--json", "--no-critical",
          ])
    doc = json.loads(capsys.readouterr().out)
    lox = [next(s for s in row["slosh"] if s["tank"] == "lox") for row in doc["rows"]]
    assert lox[0]["unstable"] and lox[0]["damping"] == pytest.approx(-0.0005, abs=0.0002)
    assert not lox[1]["unstable"] and lox[1]["damping"] > 0.001


def test_sensor_lag_costs_phase_margin(capsys):
    """A 30 rad/s first-order sensor lag adds ~ atan(2.3/30) = 4.4 deg of lag at crossover."""
    base = ["--times", "30", "--json", "--no-critical"]
    _run([VEHICLE, *base])
    pm0 = json.loads(capsys.readouterr().out)["rows"][0]["pm_deg"]
    _run([VEHICLE, *base, "--sensor-bandwidth", "30"])
    pm1 = json.loads(capsys.readouterr().out)["rows"][0]["pm_deg"]
    assert 2.5 < pm0 - pm1 < 6.5


def test_plot_is_written(tmp_path):
    out = tmp_path / "stab.png"
    assert _run([VEHICLE, "--times", "20,40", "--no-critical", "--plot", str(out)]) == 0
    assert out.stat().st_size > 20_000


@pytest.mark.parametrize("argv, flag", [
    (["--times", "abc"], "--times"),
    (["--times", "0:400:10"], "--times"),
    (["--times", "10:0:5"], "--times"),
    (["--slosh-damping", "1.5"], "--slosh-damping"),
    (["--rolloff", "2.0"], "--rolloff"),
    (["--rate", "0"], "--rate"),
    (["--sensor-bandwidth", "-3"], "--sensor-bandwidth"),
])
def test_bad_input_names_the_flag(argv, flag):
    with pytest.raises(InputError) as exc:
        _run([VEHICLE, "--no-critical", *argv])
    assert exc.value.field == flag


def test_dispatcher_exit_status_2_on_bad_flag(capsys):
    from delta_sim.cli import main

    rc = main(["stability", VEHICLE, "--times", "abc"])
    assert rc == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--times" in err[0]


def test_plant_points_use_the_vehicle_mass_properties():
    """Mass and c.m. equal the 6-DoF simulator's (same mass-property functions; the slosh
    masses at rest keep the liquid's c.m.), the slosh frequency is Eq 1 at the fill and a_x
    (independent evaluation by delta_sim.slosh.modal): on the flat-bottomed variant, whose
    modes are the closed forms (a domed tank's are its table's: tests/test_tank_shapes_flight.py)."""
    from delta_sim import sim
    from delta_sim.vehicle import load_vehicle

    vehicle = load_vehicle(FLAT)
    flight = sim.simulate(vehicle, slosh_model="none", duration_s=70.0, output_rate_hz=10.0)
    pts = plant_points_from_vehicle(vehicle, [30.0, 60.0], trajectory=flight)
    for p in pts:
        k = int(np.argmin(np.abs(flight.t_s - p.t_s)))
        assert p.mass_kg == pytest.approx(flight.channels["mass_kg"][k], rel=1e-6)
        assert p.cm_x_m == pytest.approx(flight.channels["cg_x_m"][k], rel=1e-6)
        assert p.axial_accel_m_s2 == pytest.approx(flight.channels["axial_accel_m_s2"][k], rel=0.02)
        lox = vehicle.model.tanks["lox"]
        m_l = _liquid(vehicle, "lox", p.t_s)
        h = m_l / (lox.density_kg_m3 * math.pi * lox.radius_m**2)
        tm = tank_modes(lox.radius_m, h, p.axial_accel_m_s2, liquid_mass_kg=m_l)
        mode = next(m for m in p.slosh if m.tank == "lox")
        assert mode.omega_rad_s == pytest.approx(tm.first.omega_rad_s, rel=1e-9)
        assert mode.mass_kg == pytest.approx(tm.first.mass_kg, rel=1e-9)
        assert mode.x_m == pytest.approx(lox.bottom_x_m + tm.first.mass_height_m, rel=1e-9)
        assert mode.zeta == 0.01  # zeta_r of the file


def _liquid(vehicle, tank, t):
    from delta_sim.control.vehicle_points import tank_liquid_kg

    return tank_liquid_kg(vehicle.model, t)[tank]


def test_designed_autopilot_is_linearised_on_the_production_flight(vehicle):
    """Issue 11: the autopilot's nominal trajectory is the flight's own code, not a copy.
    ``nominal_flight`` is ``simulate(..., slosh_model="none")`` bit for bit (the production
    propagator, guidance, Earth and vehicle kernels), the PlantPoints take its q and Mach
    at the sample times exactly, and the designed schedule is the design at those points."""
    from delta_sim.control.schedule import (
        autopilot_schedule, to_vehicle_discrete, vehicle_with_designed_autopilot,
    )
    from delta_sim.control.vehicle_points import design_spec_from_vehicle
    from delta_sim.sim import nominal_flight, simulate

    nom = nominal_flight(vehicle)
    ref = simulate(vehicle, slosh_model="none", output_rate_hz=10.0)
    assert nom.status == "ok" and nom.t_s[-1] == pytest.approx(nom.summary["final_time_s"])
    for k in ("q_pa", "mach", "speed_m_s", "altitude_m"):
        np.testing.assert_array_equal(nom.channels[k], ref.channels[k])
    from delta_sim.vehicle.propulsion import burnout_time

    times = np.arange(0.0, burnout_time(vehicle.model), 5.0)  # the default schedule, to 155 s
    pts = plant_points_from_vehicle(vehicle, times, trajectory=nom)
    for p in pts:
        k = int(np.argmin(np.abs(nom.t_s - p.t_s)))
        assert nom.t_s[k] == pytest.approx(p.t_s, abs=1e-9)
        assert p.q_pa == pytest.approx(nom.channels["q_pa"][k], rel=1e-12, abs=1e-9)
        assert p.mach == pytest.approx(nom.channels["mach"][k], rel=1e-12, abs=1e-12)
    designed = vehicle_with_designed_autopilot(vehicle, trajectory=nom).to_mapping()["autopilot"]["discrete"]
    expected = to_vehicle_discrete(autopilot_schedule(pts, design_spec_from_vehicle(vehicle),
                                                      vehicle.model.autopilot.rate_hz))
    assert len(designed) == len(expected) == len(times)
    for d, e in zip(designed, expected):
        assert d["time_s"] == e["time_s"]
        for m in "abcd":
            np.testing.assert_array_equal(np.asarray(d[m]), np.asarray(e[m]))


def test_lift_off_speed_at_round_off_is_at_rest(vehicle, flight):
    """Without wind the nominal flight's airspeed at lift-off is its Earth-relative speed,
    zero only to round-off (a difference of two ~400 m/s ECI velocities): 1e-14 m/s must give
    the plant of a vehicle at rest, not N_alpha / V ~ 1e16 (found when a build's round-off
    changed it from 0.0 to 9.6e-15 m/s, and the loop analysis at T = 0 lost its crossover)."""
    from types import SimpleNamespace

    from delta_sim.control.plant import rigid_body_pitch_matrices
    from delta_sim.control.vehicle_points import REST_SPEED_M_S

    def with_lift_off_speed(v0):
        ch = dict(flight.channels)
        ch["airspeed_m_s"] = np.concatenate([[v0], ch["airspeed_m_s"][1:]])
        return SimpleNamespace(t_s=flight.t_s, channels=ch)

    at_rest = plant_points_from_vehicle(vehicle, [0.0], trajectory=with_lift_off_speed(0.0))[0]
    assert at_rest.velocity_m_s == 0.0
    for v0 in (9.6e-15, 1e-12, 0.5 * REST_SPEED_M_S):
        p = plant_points_from_vehicle(vehicle, [0.0], trajectory=with_lift_off_speed(v0))[0]
        assert p.velocity_m_s == 0.0, v0
        for a, b in zip(rigid_body_pitch_matrices(p), rigid_body_pitch_matrices(at_rest)):
            np.testing.assert_array_equal(a, b)
    # a real speed is kept (0.4 m/s at 0.1 s)
    moving = plant_points_from_vehicle(vehicle, [0.0], trajectory=with_lift_off_speed(0.4))[0]
    assert moving.velocity_m_s == 0.4


def test_plant_speed_is_air_relative(vehicle, flight):
    """The plant's V is the air-relative speed, the one its dynamic pressure is made of (the
    angle of attack is against the air): at 65 s, in the jet-stream winds, the flight's
    Earth-relative speed is ~5 % higher (it was the plant's V until 2026-12-17). Checked
    against q = rho V^2 / 2 with US 1976's density at the flight's altitude (an independent
    route to the same speed) and against the flight's own channel."""
    from delta_sim.environment.atmosphere import us76

    t = 65.0
    p = plant_points_from_vehicle(vehicle, [t], trajectory=flight)[0]
    ch = {k: float(np.interp(t, flight.t_s, flight.channels[k]))
          for k in ("airspeed_m_s", "speed_m_s", "q_pa", "altitude_m")}
    assert p.velocity_m_s == ch["airspeed_m_s"]
    assert p.q_pa == ch["q_pa"]
    rho = us76(ch["altitude_m"])[2]
    assert p.velocity_m_s == pytest.approx(math.sqrt(2.0 * p.q_pa / rho), rel=2e-3)  # samples at 10 Hz
    assert ch["speed_m_s"] > 1.04 * p.velocity_m_s  # the Earth-relative speed is not it


def test_plant_points_refuse_times_beyond_the_trajectory(vehicle, flight):
    """The 70 s flight cannot linearise the plant at 100 s (no extrapolated flight condition)."""
    with pytest.raises(InputError) as exc:
        plant_points_from_vehicle(vehicle, [100.0], trajectory=flight)
    assert exc.value.field == "times_s"


def test_a_nominal_flight_that_fails_names_the_vehicle(vehicle):
    """A vehicle that cannot fly its nominal flight (thrust below weight: it sinks below the
    ground) has no designed autopilot: InputError on the field ``vehicle``."""
    from delta_sim.sim import nominal_flight
    from delta_sim.vehicle import Vehicle

    m = vehicle.to_mapping()
    m["engines"]["thrust_vac_n"] = 0.3 * float(m["engines"]["thrust_vac_n"])
    with pytest.raises(InputError) as exc:
        nominal_flight(Vehicle.from_mapping(m))
    assert exc.value.field == "vehicle" and "burnout" in exc.value.reason
