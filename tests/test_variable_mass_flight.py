"""The variable-mass terms on the production path (the compiled RHS flown by
:func:`delta_sim.api.simulate`), docs/vehicle_variable_mass.md:

(a) a spinning, coning, burning body in free space loses angular momentum exactly as its jet
    carries it away (the exhaust's angular-momentum flux integrated from the recorded flight);
(b) ``dynamics.variable_mass: false`` flies today's results (a stored reference from the
    commit before the terms existed);
(c) the jet-damping moment on a pitching, burning vehicle has the sign and size of its closed
    form ``-mdot ((x_e - c)^2 + r_n^2 / 4) q`` (plus the inertia-loss term ``-I_dot q``).

Regenerate (b)'s reference only on the commit whose results it must hold (the stored one is
from efd1a1e, main before the variable-mass terms), with that commit's code first on the path:
``PYTHONPATH=<that checkout> python tests/test_variable_mass_flight.py --regenerate``.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

from delta_sim.api import simulate
from delta_sim.environment.earth import OMEGA_EARTH, WGS84_A
from delta_sim.vehicle import Vehicle, load_vehicle
from delta_sim.vehicle.propulsion import G0, flow_fractions

DATA = Path(__file__).resolve().parent / "data"
OFF_VEHICLE = DATA / "variable_mass_off_vehicle.yaml"
OFF_REFERENCE = DATA / "variable_mass_off_reference.npz"
#: slosh models of the stored reference (every vehicle model of efd1a1e)
OFF_MODELS = ("none", "spring", "pendulum", "spherical", "bauer_eq20", "bauer", "bauer_split")

# ---- (a) and (c): a small burning body, far from everything -----------------------------------
ALT0 = 1.0e6            # m: above the atmosphere (US76 pressure ~1e-8 Pa)
X_EXIT = -0.5           # m: the exit (= gimbal) station, aft of both tanks
A_EXIT = 0.2            # m^2: exit disc radius sqrt(A / pi) = 0.252 m
THRUST, ISP = 6.0e4, 300.0


def _free_body(variable_mass: bool = True, rates=(2.0, 0.3, -0.2)) -> Vehicle:
    """A 1000 kg structure and two flat-bottomed tanks (1000 kg LOX over 430 kg fuel) on the
    axis, one fixed engine (60 kN, 300 s: 20 kg/s, throttled down by 1/15 per second),
    no autopilot, no aerodynamic coefficients,
    no J2 and a gravitational parameter of 1e-20 m^3/s^2 (g ~ 1e-34 m/s^2): free space. It
    starts at rest in inertial space (the NED velocity cancels the Earth's rotation) with the
    given body rates; the structure is not axisymmetric (pitch 1500, yaw 1400 kg m^2), so a
    spinning body cones."""
    r = WGS84_A + ALT0
    tank = {"zeta_r": 0.01, "zeta_t": 0.01, "alpha_s": 0.6667, "radius_m": 0.5}
    mapping = {
        "name": "free_burning_body",
        "initial_state": {"latitude_deg": 0.0, "longitude_deg": 0.0, "altitude_m": ALT0,
                          "velocity_ned_m_s": [0.0, -OMEGA_EARTH * r, 0.0],
                          "body_rates_rad_s": list(rates)},
        "dry": {"mass_kg": 1000.0, "cg_x_m": 1.5, "inertia_roll_kg_m2": 200.0,
                "inertia_pitch_kg_m2": 1500.0, "inertia_yaw_kg_m2": 1400.0},
        "tanks": {
            "lox": {"propellant": "oxidizer", "barrel_length_m": 2.0, "bottom_x_m": 2.0,
                    "density_kg_m3": 1141.0, "load_kg": 1000.0, **tank},
            "fuel": {"propellant": "fuel", "barrel_length_m": 1.5, "bottom_x_m": 0.3,
                     "density_kg_m3": 820.0, "load_kg": 430.0, **tank},
        },
        "engines": {"thrust_vac_n": THRUST, "isp_vac_s": ISP, "nozzle_exit_area_m2": A_EXIT,
                    "mixture_ratio": 2.33, "gimbal_x_m": X_EXIT, "gimbal_limit_deg": 5.0,
                    "gimbal_rate_limit_deg_s": 20.0, "actuator_bandwidth_rad_s": 30.0,
                    "throttle": [{"time_s": 0.0, "throttle": 1.0}, {"time_s": 6.0, "throttle": 0.6}]},
        "aero": {"reference_area_m2": 1.0, "reference_length_m": 1.0, "mach": [0.0], "ca": [0.0],
                 "cn_alpha_per_rad": [0.0], "xcp_m": [0.0]},
        "environment": {"j2": 0.0, "gm_m3_s2": 1.0e-20},
        "dynamics": {"variable_mass": variable_mass},
    }
    return Vehicle.from_mapping(mapping, source="free burning body")


def _dcm(ch):
    """Body -> ECI rotation matrices (n, 3, 3) from the recorded quaternions."""
    q0, q1, q2, q3 = (ch[f"q{i}"] for i in range(4))
    n = np.sqrt(q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3)
    q0, q1, q2, q3 = q0 / n, q1 / n, q2 / n, q3 / n
    return np.stack([
        np.stack([1 - 2 * (q2 * q2 + q3 * q3), 2 * (q1 * q2 - q0 * q3), 2 * (q1 * q3 + q0 * q2)], -1),
        np.stack([2 * (q1 * q2 + q0 * q3), 1 - 2 * (q1 * q1 + q3 * q3), 2 * (q2 * q3 - q0 * q1)], -1),
        np.stack([2 * (q1 * q3 - q0 * q2), 2 * (q2 * q3 + q0 * q1), 1 - 2 * (q1 * q1 + q2 * q2)], -1),
    ], -2)


def _momentum_budget(vehicle, t_end=3.0, dt=0.002):
    """Fly ``vehicle`` and return (H_body(t) - H_body(0), -integral of the exhaust's flux, the
    body's initial spin angular momentum |I w|), about the fixed point R(0), ECI, kg m^2/s.

    Computed from the recorded channels with formulas independent of the RHS: the body's
    linear momentum m V + C q (q = sum_k mdot_k (x_e - x_surface,k) x_b: the liquid flows from
    each free surface to the exit, as a flat cylinder drains), its angular momentum about its
    c.m. C I w, and what the exhaust carries away per second (each parcel leaves the exit disc
    with the disc's velocity plus u_e = -T / mdot along body x, and the disc's spin J_e w):
    mdot [(R + C rho_e) x (V + C (w x rho_e + u_e)) + C J_e w]."""
    res = simulate(vehicle, slosh_model="none", autopilot="file", duration_s=t_end, dt_s=dt,
                   output_rate_hz=1.0 / dt)
    assert res.status == "ok", res.message
    ch = res.channels
    C = _dcm(ch)
    R = np.stack([ch["eci_x_m"], ch["eci_y_m"], ch["eci_z_m"]], -1)
    R = R - R[0]
    V = np.stack([ch["eci_vx_m_s"], ch["eci_vy_m_s"], ch["eci_vz_m_s"]], -1)
    w = np.stack([ch["roll_rate_rad_s"], ch["pitch_rate_rad_s"], ch["yaw_rate_rad_s"]], -1)
    inertia = np.stack([ch["inertia_roll_kg_m2"], ch["inertia_pitch_kg_m2"], ch["inertia_yaw_kg_m2"]], -1)
    m, c, mdot, thrust = ch["rigid_mass_kg"], ch["cg_x_m"], ch["mass_flow_kg_s"], ch["thrust_n"]
    model = vehicle.model
    fr = flow_fractions(model)
    q_int = sum(fr[k] * mdot * (X_EXIT - (t.bottom_x_m + ch[f"tank.{k}.fill_height_m"]))
                for k, t in model.tanks.items())
    xb = np.array([1.0, 0.0, 0.0])
    P = m[:, None] * V + C[:, :, 0] * q_int[:, None]
    H = np.cross(R, P) + np.einsum("nij,nj->ni", C, inertia * w)
    rho = (X_EXIT - c)[:, None] * xb
    u_e = -(thrust / mdot)[:, None] * xb
    r2 = A_EXIT / math.pi
    je_w = w * np.array([0.5 * r2, 0.25 * r2, 0.25 * r2])
    v_exit = V + np.einsum("nij,nj->ni", C, np.cross(w, rho) + u_e)
    r_exit = R + np.einsum("nij,nj->ni", C, rho)
    flux = mdot[:, None] * (np.cross(r_exit, v_exit) + np.einsum("nij,nj->ni", C, je_w))
    n = len(res.t_s) - 1
    assert n % 2 == 0 and np.allclose(np.diff(res.t_s), dt)
    carried = dt / 3.0 * (flux[0] + flux[-1] + 4.0 * flux[1:-1:2].sum(0) + 2.0 * flux[2:-1:2].sum(0))
    spin0 = float(np.linalg.norm(inertia[0] * w[0]))
    return H[-1] - H[0], -carried, spin0, ch


def test_free_burning_body_loses_angular_momentum_as_its_jet_carries_it_away():
    """3 s of a 2 rad/s spin with coning (w0 = (2, 0.3, -0.2) rad/s), 57 kg of 1430 kg
    burned at a falling throttle: the body's angular momentum about a fixed point changes by
    exactly what the exhaust carries away (its flux integrated by Simpson's rule on every
    step), to 1e-5 of the body's initial spin angular momentum |I w0| = 1129 kg m^2/s.
    Measured: 1.2e-7 at h = 2 ms and 1.8e-7 at 4 ms, i.e. 6e-11 of the flux itself (2300x the
    spin, nearly all its orbital part about the fixed point): the floor is round-off in those
    orbital terms. With the switch off (today's equations) the budget misses by 2.7 |I w0|."""
    drop, carried, spin0, ch = _momentum_budget(_free_body())
    assert np.linalg.norm(carried) > 1000.0 * spin0   # a large flux is balanced, not a small one
    assert np.linalg.norm(drop - carried) < 1e-5 * spin0, (drop, carried)
    # the body does lose spin: |I w| falls (jet damping)
    spin = np.linalg.norm(np.stack([ch["inertia_roll_kg_m2"] * ch["roll_rate_rad_s"],
                                    ch["inertia_pitch_kg_m2"] * ch["pitch_rate_rad_s"],
                                    ch["inertia_yaw_kg_m2"] * ch["yaw_rate_rad_s"]], -1), axis=1)
    assert spin[-1] < spin[0]
    drop_off, carried_off, _, _ = _momentum_budget(_free_body(variable_mass=False))
    assert np.linalg.norm(drop_off - carried_off) > 1.0 * spin0


def _off_reference_flights() -> dict:
    """The flights (b) compares: the frozen booster, 4 s, the file's PD autopilot, 10 Hz."""
    v = load_vehicle(OFF_VEHICLE)
    keep = None
    out = {}
    for model in OFF_MODELS:
        res = simulate(v, slosh_model=model, autopilot="file", duration_s=4.0, output_rate_hz=10.0)
        if keep is None:  # state channels, mass properties, commands and errors
            keep = [k for k in res.channels if k.startswith(("eci_", "q", "tank.", "gimbal_", "roll_",
                                                             "pitch_", "yaw_", "attitude_error_"))
                    or k in ("mass_kg", "cg_x_m", "inertia_pitch_kg_m2", "altitude_m", "thrust_n")]
            keep = [k for k in keep if not k.startswith("tank.") or k.split(".")[2] in
                    ("liquid_mass_kg", "y_m", "z_m", "ydot_m_s", "zdot_m_s", "force_y_n", "force_z_n")]
        for k in keep:
            out[f"{model}:{k}"] = res.channels[k]
    return out


def _with_switch(path, on: bool) -> Vehicle:
    m = load_vehicle(path).to_mapping()
    m["dynamics"] = {"variable_mass": on}
    return Vehicle.from_mapping(m, source=str(path))


def test_switch_off_flies_the_results_from_before_the_terms():
    """Every slosh model: the frozen booster with ``variable_mass: false`` reproduces the
    stored flights of efd1a1e (main before the terms). Measured on the machine that stored
    them: bit for bit until issue 15's shorter chains of operations (docs/vehicle.md section 8)
    moved the round-off: now within 3.1e-11 of each channel's scale (the worst: the geodetic
    altitude, 2e-9 m of the 74 m climbed, a difference of two 6.4e6 m lengths; then the yaw
    rate, a 6e-7 rad/s channel, at 5e-12); then issue 15's contracted multiply-adds and
    series atan2 (delta_sim._jit, vehicle_rhs.atan2_fast) moved it again: within 2.7e-10, the
    worst now the yaw attitude error, 2e-16 rad (the round-off of a quaternion component of
    order 1) of a 7.5e-7 rad channel, and the altitude at 3e-11 as before. Asserted to 1e-9
    of each channel's scale, so that round-off does not fail it, while any variable-mass term
    leaking into the off path (the c.m. drift alone is ~1e-3 of the position change in 4 s)
    does. With the switch on the same flights differ from the reference by far more."""
    ref = np.load(OFF_REFERENCE)
    import delta_sim.api as api

    def fly(on):
        v = _with_switch(OFF_VEHICLE, on)
        return {m: api.simulate(v, slosh_model=m, autopilot="file", duration_s=4.0, output_rate_hz=10.0)
                for m in OFF_MODELS}

    def worst(runs):
        out = 0.0
        for key in ref.files:
            model, name = key.split(":", 1)
            a, b = ref[key], runs[model].channels[name]
            assert a.shape == b.shape, key
            if name.startswith("eci_") and name[4] in "xyz":   # positions: their change
                a, b = a - a[0], b - a[0]
            scale = max(float(np.max(np.abs(a))), 1e-30)
            out = max(out, float(np.max(np.abs(a - b))) / scale)
        return out

    assert worst(fly(False)) <= 1e-9
    assert worst(fly(True)) > 1e-6


def test_jet_damping_moment_of_a_pitching_burning_vehicle():
    """The compiled RHS at lift-off fill, pitching at q = 0.1 rad/s: the pitch acceleration
    with the switch on minus off, times I_yy, is the jet damping ``-mdot ((x_e - c)^2 +
    r_n^2 / 4) q`` (Thomson 1961; the exit disc's r_n^2/4) plus the inertia loss ``-I_dot q``,
    with mdot = T / (Isp g0) and I_dot from the mass helpers (rigid_parameters_at, a forward
    difference along the nominal burn), to 1e-6. It opposes q, is 1.4x what is left after
    the inertia-loss term gives some back, and the roll and yaw accelerations are untouched."""
    from delta_sim.dynamics.vehicle_rhs import vehicle_rhs
    from delta_sim.kernel_interface import RATE, diag_size, ws_size
    from delta_sim.sim import model_id
    from delta_sim.vehicle.arrays import compile_batch, rigid_parameters_at

    q = 0.1
    acc = {}
    for on in (True, False):
        v = _free_body(on, rates=(0.0, q, 0.0))
        b = compile_batch([v], model_id("none"))
        x = b.x0[0].copy()
        ds, dg, ws = np.zeros_like(x), np.zeros(diag_size(2)), np.zeros(ws_size(2))
        vehicle_rhs(model_id("none"), 0.0, x, b.P[0], b.TP[0], b.TT[0], b.aero[0], b.thr[0], b.wind[0],
                    0.0, 0.0, 0.0, ds, dg, ws)
        acc[on] = ds[RATE:RATE + 3].copy()
    model = _free_body().model
    rp = rigid_parameters_at(model, 0.0)
    mdot = THRUST / (ISP * G0)
    le = X_EXIT - rp["cg_x_m"]
    m_jet = -mdot * (le * le + 0.25 * A_EXIT / math.pi) * q
    h = 0.01  # three-point forward difference at lift-off (the burn starts at t = 0)
    iyy = [rigid_parameters_at(model, j * h)["iyy_kg_m2"] for j in range(3)]
    idot = (-3.0 * iyy[0] + 4.0 * iyy[1] - iyy[2]) / (2.0 * h)
    assert idot < 0.0
    moment = (acc[True][1] - acc[False][1]) * rp["iyy_kg_m2"]
    assert moment == pytest.approx(m_jet - idot * q, rel=1e-6)
    assert moment < 0.0 and m_jet < 0.0                 # damping: opposes the pitch rate
    assert abs(m_jet) > 1.2 * abs(m_jet - idot * q)     # the inertia loss gives part of it back
    assert acc[True][0] == acc[False][0] and acc[True][2] == acc[False][2]


def test_switch_is_validated_and_defaults_on():
    """``dynamics.variable_mass`` defaults to true; a non-boolean or an unknown key in the
    block is an InputError naming the field."""
    from delta_sim.errors import InputError
    from delta_sim.kernel_interface import P_VARIABLE_MASS
    from delta_sim.sim import model_id
    from delta_sim.vehicle.arrays import compile_batch

    m = _free_body().to_mapping()
    m.pop("dynamics", None)
    v = Vehicle.from_mapping(m)
    assert v.model.dynamics.variable_mass is True
    assert compile_batch([v], model_id("none")).P[0, P_VARIABLE_MASS] == 1.0
    assert compile_batch([_free_body(False)], model_id("none")).P[0, P_VARIABLE_MASS] == 0.0
    for bad, field in (({"variable_mass": "maybe"}, "dynamics.variable_mass"), ({"jet": True}, "dynamics.jet")):
        m["dynamics"] = bad
        with pytest.raises(InputError) as ei:
            Vehicle.from_mapping(m, source="x.yaml")
        assert ei.value.field == field


def _moments(fill_out, xb):
    """(m_0, m_0 h_0, i_0 + m_0 h_0^2, whole liquid's first moment) about the bottom xb."""
    h, ms, xs, m0, x0, i0 = fill_out[:6]
    e = x0 - xb
    return np.array([m0, m0 * e, i0 + m0 * e * e, m0 * e + ms * (xs - xb)])


def _check_rates(fill, rates, loads, xb, rel):
    """``rates(m)`` (dm_0, ds_0, dj_0, ds_L, d2s_L) against central differences of ``fill(m)``."""
    worst = 0.0
    for m in loads:
        d = 1e-4 * m
        mp, mm, m00 = _moments(fill(m + d), xb), _moments(fill(m - d), xb), _moments(fill(m), xb)
        fd = np.concatenate([(mp - mm) / (2 * d), [(mp[3] - 2 * m00[3] + mm[3]) / (d * d)]])
        got = np.array(rates(m, fill(m)))
        err = np.abs(got[:4] - fd[:4]) / np.maximum(np.abs(fd[:4]), 1e-9)
        worst = max(worst, float(err.max()))
        assert np.all(np.abs(got[:4] - fd[:4]) <= rel * np.abs(fd[:4]) + 1e-9), (m, got, fd)
        assert abs(got[4] - fd[4]) <= 1e-3 * abs(fd[4]) + 1e-9, (m, got, fd)  # + round-off of the 2nd difference
    return worst


def test_fill_rates_are_the_derivatives_of_the_fill():
    """tank_fill_rates / tank_fill_shaped_rates (the c.m. and inertia rates of the
    variable-mass terms) are the derivatives of the fill functions the RHS uses: central
    differences of tank_fill over fills from 2 % to 98 % of the barrel, with and without slosh,
    mass_scale 1 and 1.7 (the slosh mass capped at the liquid below ~3 % with 1.7); and of the
    table fill of a shaped tank between its rows, below the first row and above the last
    (measured agreement 3e-9 relative, 3e-7 where the cap sets in; asserted 1e-6; the second
    derivative of the liquid's first moment to 1e-3)."""
    from delta_sim.vehicle.mass_properties import (
        tank_fill, tank_fill_rates, tank_fill_shaped, tank_fill_shaped_rates,
    )

    a, xb, rho = 1.83, 19.5, 1141.0
    cap = rho * math.pi * a * a * 25.0
    loads = np.linspace(0.02, 0.98, 25) * cap
    for sl in (True, False):
        for scale in (1.0, 1.7):
            def fill(m, sl=sl, scale=scale):
                return tank_fill(a, xb, rho, m, scale, sl)

            def rates(m, f, sl=sl, scale=scale):
                return tank_fill_rates(a, rho, m, scale, sl, f[0], f[1], f[2] - xb, f[3], f[4] - xb, f[6])

            _check_rates(fill, rates, loads, xb, 1e-6)
    # a modal table in the SHAPE_TABLE layout with smooth, non-linear columns (what the rates
    # differentiate is the interpolation, not the potential-flow physics behind the numbers),
    # 41 rows like tank_tables.N_ROWS, the first row above zero volume
    from delta_sim.kernel_interface import (
        SHAPE_TABLE, ST_CM_H, ST_DAMP_FACTOR, ST_FILL, ST_INERTIA_PER_KG, ST_LENGTH, ST_MASS_H,
        ST_MASS_VOL, ST_SURFACE_R, ST_VOLUME,
    )
    u = np.linspace(0.02, 1.0, 41)
    table = np.zeros((41, SHAPE_TABLE.size))
    table[:, ST_VOLUME] = 60.0 * u ** 1.3
    table[:, ST_FILL] = 24.0 * u
    table[:, ST_SURFACE_R] = 1.83 * np.sqrt(u * (2.0 - u))
    table[:, ST_MASS_VOL] = 6.0 * u / (0.2 + u)
    table[:, ST_MASS_H] = 24.0 * u - 1.0 + 0.9 * np.exp(-5.0 * u)
    table[:, ST_LENGTH] = 0.9 * (1.0 - np.exp(-3.0 * u))
    table[:, ST_CM_H] = 12.0 * u + 0.5 * u * u
    table[:, ST_INERTIA_PER_KG] = 0.8 + 48.0 * u * u
    table[:, ST_DAMP_FACTOR] = 1.0
    vols = table[:, ST_VOLUME]
    xb, rho = 19.5, 1141.0
    cand = np.concatenate([[0.5 * vols[0]], np.linspace(0.05, 0.99, 40) * vols[-1], [1.02 * vols[-1]]]) * rho
    loads = [m for m in cand if np.min(np.abs(vols - m / rho)) > 1e-3 * m / rho]
    assert len(loads) > 20
    for sl in (True, False):
        def fill(m, sl=sl):
            return tank_fill_shaped(table, table.shape[0], xb, rho, m, 1.0, sl)

        def rates(m, f, sl=sl):
            return tank_fill_shaped_rates(table, table.shape[0], rho, m, 1.0, sl, f[1], f[2] - xb, f[3], f[4] - xb)

        _check_rates(fill, rates, loads, xb, 1e-6)


if __name__ == "__main__" and "--regenerate" in sys.argv:
    np.savez_compressed(OFF_REFERENCE, **_off_reference_flights())
    print("wrote", OFF_REFERENCE)
