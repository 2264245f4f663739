"""Vehicle file: loading, the raw-mapping round trip, validation errors that name the field."""

from __future__ import annotations

import copy
import dataclasses
from pathlib import Path

import numpy as np
import pytest

from delta_sim.errors import InputError
from delta_sim.vehicle import Vehicle, load_vehicle
from delta_sim.vehicle.arrays import compile_batch, discrete_schedule, pd_schedule, rigid_parameters_at

ROOT = Path(__file__).resolve().parents[1]
BOOSTER = ROOT / "vehicles" / "representative_booster.yaml"


@pytest.fixture(scope="module")
def booster() -> Vehicle:
    return load_vehicle(BOOSTER)


def test_representative_booster_loads(booster):
    assert booster.name == "representative_booster"
    assert booster.tank_names == ("lox", "fuel")
    m = booster.model
    # lift-off mass ~ 550 t and T/W at sea level ~ 1.4 (Falcon-9 class, the file's header)
    mass = m.dry.mass_kg + m.upper.mass_kg + sum(t.load_kg for t in m.tanks.values())
    t_sl = m.engines.thrust_vac_n - 101325.0 * m.engines.nozzle_exit_area_m2
    assert 500e3 < mass < 600e3
    assert 1.3 < t_sl / (mass * 9.80665) < 1.5


def test_from_mapping_round_trip_and_perturbation(booster):
    raw = booster.to_mapping()
    again = Vehicle.from_mapping(raw, source="copy")
    assert again.model == booster.model
    raw["tanks"]["lox"]["zeta_r"] = 0.02  # a Monte Carlo perturbation by dotted path
    pert = Vehicle.from_mapping(raw)
    assert pert.model.tanks["lox"].zeta_r == 0.02
    assert booster.model.tanks["lox"].zeta_r == 0.01  # the original is untouched
    with pytest.raises(dataclasses.FrozenInstanceError):
        booster.source = "x"  # type: ignore[misc]
    with pytest.raises(Exception):
        booster.model.name = "x"  # pydantic frozen


def _edit(mapping, path, value):
    keys = path.split(".")
    d = mapping
    for k in keys[:-1]:
        d = d[int(k)] if isinstance(d, list) else d[k]
    if value is _DELETE:
        del d[keys[-1]]
    else:
        d[keys[-1]] = value


_DELETE = object()


@pytest.mark.parametrize("path, value, field, words", [
    ("tanks.lox.radius_m", -1.0, "tanks.lox.radius_m", "greater than 0"),
    ("tanks.lox.radius_ft", 6.0, "tanks.lox.radius_ft", "unknown key"),
    ("engines.thrust_vac_lbf", 1.0, "engines.thrust_vac_lbf", "unknown key"),
    ("tanks.fuel.zeta_r", _DELETE, "tanks.fuel.zeta_r", "missing"),
    ("tanks.lox.zeta_r", 1.5, "tanks.lox.zeta_r", "damping ratio"),
    ("tanks.lox.zeta_r", "smoth_wall", "tanks.lox.zeta_r", "smooth_wall"),
    ("tanks.lox.load_kg", 1.0e6, "tanks.lox.load_kg", "ullage the modal table needs"),  # domed tanks
    ("tanks.lox.viscosity_m2_s", _DELETE, "tanks.lox.viscosity_m2_s", "required"),
    ("tanks.fuel.residual_kg", 2.0e5, "tanks.fuel.residual_kg", "below load_kg"),
    ("engines.isp_vac_s", 0.0, "engines.isp_vac_s", "greater than 0"),
    ("aero.ca", [0.3, 0.3], "aero.ca", "one entry per mach"),
    ("aero.mach", [0.0, 0.5, 0.4, 0.95, 1.05, 1.2, 1.5, 2.0, 3.0, 5.0, 8.0], "aero.mach", "increasing"),
    ("guidance.pitch_program.kick_angle_deg", -2.0, "guidance.pitch_program.kick_angle_deg", "greater than 0"),
    ("launch_site.latitude_deg", 95.0, "launch_site.latitude_deg", "less than or equal"),
    ("wind.east_m_s", [1.0], "wind", "one entry per altitude_m"),
])
def test_validation_errors_name_the_field(booster, path, value, field, words):
    raw = booster.to_mapping()
    _edit(raw, path, value)
    with pytest.raises(InputError) as ei:
        Vehicle.from_mapping(raw, source="bad.yaml")
    assert ei.value.field == field
    assert words in str(ei.value)
    assert "bad.yaml" in str(ei.value)


def test_flat_tank_overfilled_names_the_barrel():
    # the flat-bottomed variant: Eqs 1-6 hold only with the surface in the barrel
    raw = load_vehicle(ROOT / "vehicles" / "representative_booster_flat.yaml").to_mapping()
    raw["tanks"]["lox"]["load_kg"] = 1.0e6
    with pytest.raises(InputError, match="above the barrel") as ei:
        Vehicle.from_mapping(raw, source="bad.yaml")
    assert ei.value.field == "tanks.lox.load_kg"


def test_file_errors(tmp_path, monkeypatch):
    with pytest.raises(FileNotFoundError):
        load_vehicle(tmp_path / "missing.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: [unclosed\n")
    with pytest.raises(InputError, match="not valid YAML"):
        load_vehicle(bad)
    deep = tmp_path / "deep.yaml"  # hostile: lists nested thousands deep
    deep.write_text("name: " + "[" * 3000 + "]" * 3000 + "\n")
    import yaml

    from delta_sim.vehicle import loader

    for parser in {loader._SAFE_LOADER, yaml.SafeLoader}:  # libyaml's, and the pure-Python fallback
        with monkeypatch.context() as m:
            m.setattr(loader, "_SAFE_LOADER", parser)
            with pytest.raises(InputError, match="not valid YAML"):  # the fallback raised RecursionError
                load_vehicle(deep)
    lst = tmp_path / "list.yaml"
    lst.write_text("- 1\n- 2\n")
    with pytest.raises(InputError, match="must be a mapping"):
        load_vehicle(lst)


def test_discrete_autopilot_seam(booster):
    """A designed discrete law per schedule point replaces the PD law; shapes are checked."""
    pd = pd_schedule(booster.model)
    raw = booster.to_mapping()
    ap = raw["autopilot"]
    del ap["pd"]
    # one autopilot state: a first-order rate filter x+ = 0.5 x + 0.5 q feeding the pitch gimbal
    ap["discrete"] = [{"time_s": 0.0, "a": [[0.5]], "b": [[0, 0, 0, 0, 0.5, 0]],
                       "c": [[-1.0], [0.0], [0.0]], "d": pd[0]["d"].tolist()}]
    v = Vehicle.from_mapping(raw)
    sched = discrete_schedule(v.model)
    assert sched[0]["a"].shape == (1, 1) and sched[0]["b"].shape == (1, 6)
    b = compile_batch([v], 3)
    assert b.ap_m.shape[-1] == 1 + 6 + 3 + 18
    bad = copy.deepcopy(raw)
    bad["autopilot"]["discrete"][0]["b"] = [[0, 0, 0]]
    with pytest.raises(InputError) as ei:
        compile_batch([Vehicle.from_mapping(bad)], 3)
    assert ei.value.field == "autopilot.discrete[0].b"


def test_pd_gains_follow_rigid_body(booster):
    """PD gains give the rigid body s^2 + 2 zeta wn s + wn^2: Kp T l / I = wn^2 at every point."""
    pd = booster.model.autopilot.pd
    for pt in pd_schedule(booster.model):
        rp = rigid_parameters_at(booster.model, pt["time_s"])
        kp = -pt["d"][0, 1]
        kd = -pt["d"][0, 4]
        g = rp["thrust_vac_n"] * rp["control_arm_m"] / rp["iyy_kg_m2"]
        assert kp * g == pytest.approx(pd.bandwidth_rad_s**2, rel=1e-12)
        assert kd * g == pytest.approx(2 * pd.damping_ratio * pd.bandwidth_rad_s, rel=1e-12)
        assert np.all(pt["d"][:, 1:3][2] == 0.0)  # roll torque does not read pitch/yaw errors


def test_vehicle_yaml_loader_matches_pure_python():
    """The vehicle loader's YAML parser (libyaml's, where PyYAML has it) builds the mapping
    PyYAML's pure-Python SafeLoader builds, for every bundled vehicle and campaign file."""
    import yaml

    from delta_sim.vehicle import loader

    files = sorted((ROOT / "vehicles").glob("*.yaml")) + sorted((ROOT / "configs").glob("*.yaml"))
    assert len(files) > 5
    for f in files:
        text = f.read_text()
        assert yaml.load(text, Loader=loader._SAFE_LOADER) == yaml.load(text, Loader=yaml.SafeLoader), f.name
    if yaml.__with_libyaml__:
        assert loader._SAFE_LOADER is yaml.CSafeLoader
