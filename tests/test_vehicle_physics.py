"""The compiled vehicle-side functions agree with the library's reference implementations."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from delta_sim._jit import kernel
from delta_sim.dynamics.vehicle_rhs import (
    affine_coefficients, atan2_fast, axial_rate, geodetic_fast, sin_cos, tank_forcing,
)
from delta_sim.environment.earth import ecef_to_geodetic, geodetic_to_ecef
from delta_sim.environment.wind import wind_en
from delta_sim.slosh.damping import smooth_wall_damping
from delta_sim.slosh.modal import tank_modes
from delta_sim.slosh.models import BAUER, BAUER_EQ20, MODEL_IDS, bauer_shared, slosh_accel, slosh_axial
from delta_sim.vehicle import load_vehicle
from delta_sim.vehicle.aero import aero_coefficients, aero_table
from delta_sim.vehicle.arrays import nominal_tank_masses
from delta_sim.vehicle.mass_properties import (
    slosh_frequency, smooth_wall_coefficient, smooth_wall_zeta, smooth_wall_zeta_fast, tank_fill,
    tank_fill_py,
)
from delta_sim.vehicle.propulsion import (
    G0, burnout_time, flow_fractions, table_bracket, table_bracket_from, table_interp2_from, throttle_integral,
    throttle_table,
)

BOOSTER = Path(__file__).resolve().parents[1] / "vehicles" / "representative_booster.yaml"


@pytest.mark.parametrize("h_over_a", [0.2, 0.7, 1.5, 6.0, 13.0])
def test_tank_fill_matches_eqs_3_4_of_slosh_modal(h_over_a):
    """Compiled Eqs 3-4 and the fixed-mass placement equal slosh.modal.tank_modes (round-off)."""
    a, rho = 1.83, 1141.0
    h = h_over_a * a
    m_l = rho * math.pi * a * a * h
    tm = tank_modes(a, h, 12.0, liquid_mass_kg=m_l)
    f = tank_fill_py(a, 3.0, rho, m_l)
    assert f["fill_height_m"] == pytest.approx(h, rel=1e-13)
    assert f["slosh_mass_kg"] == pytest.approx(tm.first.mass_kg, rel=1e-12)
    assert f["slosh_x_m"] == pytest.approx(3.0 + tm.first.mass_height_m, rel=1e-12)
    assert f["fixed_mass_kg"] == pytest.approx(tm.fixed_mass_kg, rel=1e-12)
    assert f["fixed_x_m"] == pytest.approx(3.0 + tm.fixed_mass_height_m, rel=1e-12)
    # the liquid's centre of mass stays at mid-height
    cm = (f["slosh_mass_kg"] * f["slosh_x_m"] + f["fixed_mass_kg"] * f["fixed_x_m"]) / m_l
    assert cm == pytest.approx(3.0 + 0.5 * h, rel=1e-12)
    # Eq 1 with the tanh term tank_fill returns
    th = tank_fill(a, 3.0, rho, m_l, 1.0, True)[6]
    assert slosh_frequency(a, th, 12.0, 1.0) == pytest.approx(tm.first.omega_rad_s, rel=1e-13)
    assert slosh_frequency(a, th, 12.0, 1.1) == pytest.approx(1.1 * tm.first.omega_rad_s, rel=1e-13)
    # no slosh: all the liquid is rigid, at mid-height
    r = tank_fill_py(a, 3.0, rho, m_l, sloshing=False)
    assert r["slosh_mass_kg"] == 0.0 and r["fixed_x_m"] == pytest.approx(3.0 + 0.5 * h)


@pytest.mark.parametrize("nu, a, g", [(1.7e-7, 1.83, 13.8), (1.0e-6, 0.0760, 9.81), (2.2e-6, 1.83, 45.0)])
def test_smooth_wall_damping_eqs_28_29(nu, a, g):
    assert smooth_wall_zeta(nu, a, g) == pytest.approx(smooth_wall_damping(nu, a, g), rel=1e-13)
    fast = smooth_wall_zeta_fast(2.0 * math.pi / smooth_wall_coefficient(nu, a), math.sqrt(g))
    assert fast == pytest.approx(smooth_wall_damping(nu, a, g), rel=1e-13)


def test_burnout_consumes_the_usable_propellant():
    m = load_vehicle(BOOSTER).model
    t_bo = burnout_time(m)
    left = nominal_tank_masses(m, t_bo)
    # the first tank to run dry is at its residual, the others above theirs
    margins = {n: left[n] - t.residual_kg for n, t in m.tanks.items()}
    assert min(margins.values()) == pytest.approx(0.0, abs=1e-3)
    assert all(v > -1e-3 for v in margins.values())
    assert sum(flow_fractions(m).values()) == pytest.approx(1.0, rel=1e-15)
    mdot = m.engines.thrust_vac_n / (m.engines.isp_vac_s * G0)
    tab = throttle_table(m)
    assert throttle_integral(tab, 130.0) == pytest.approx(125.0 + 5 * (1 + 0.75) / 2, rel=1e-13)
    used = sum(t.load_kg for t in m.tanks.values()) - sum(left.values())
    assert used == pytest.approx(mdot * throttle_integral(tab, t_bo), rel=1e-12)


def test_single_pass_geodetic_matches_the_environment_reference():
    """One Bowring pass (hot loop) against environment.earth's four passes: < 1 mm in height."""
    worst = 0.0
    for lat in np.radians([-89.9, -60.0, -28.5, 0.0, 15.0, 28.5, 45.0, 75.0, 89.9]):
        for alt in (-1000.0, 0.0, 10.0, 30e3, 120e3, 400e3, 1000e3):
            x, y, z = geodetic_to_ecef(lat, 0.3, alt)
            sl, cl, h = geodetic_fast(x, y, z)
            lat_r, _, h_r = ecef_to_geodetic(x, y, z)
            worst = max(worst, abs(h - h_r))
            assert math.atan2(sl, cl) == pytest.approx(lat_r, abs=1e-9)
    assert worst < 1e-3


def _ulps(a, b):
    """|a - b| in units in the last place of b (elementwise)."""
    return np.abs(a - b) / np.spacing(np.abs(b))


def test_fast_trigonometry_is_within_2_ulp_of_libm():
    """The RHS's own sin/cos (gimbal angles) and atan2 (angles of attack and sideslip):
    Taylor series inside their ranges, libm outside; within 2 ulp of libm on 2e5 random
    arguments each (1 ulp measured), across the switch-over (|x| = 0.25 rad, |y| = x / 4)
    and beyond it."""
    rng = np.random.default_rng(15)
    x = np.concatenate([rng.uniform(-0.3, 0.3, 100_000), rng.uniform(-1e-3, 1e-3, 50_000),
                        rng.uniform(-3.0, 3.0, 50_000)])
    sc = np.array([sin_cos(float(v)) for v in x])
    assert _ulps(sc[:, 0], np.sin(x)).max() <= 2.0
    assert _ulps(sc[:, 1], np.cos(x)).max() <= 2.0
    u = np.concatenate([rng.uniform(1.0, 3000.0, 150_000), rng.uniform(-3000.0, 3000.0, 50_000)])
    y = u * np.concatenate([rng.uniform(-0.3, 0.3, 100_000), rng.uniform(-1e-4, 1e-4, 50_000),
                            rng.uniform(-5.0, 5.0, 50_000)])
    at = np.array([atan2_fast(float(a), float(b)) for a, b in zip(y, u)])
    ref = np.arctan2(y, u)
    assert _ulps(at, ref).max() <= 2.0
    # both branches were exercised, and the series answers most of the flight-like ones
    inside = (u > 0) & (np.abs(y) <= 0.25 * u)
    assert 0.5 < inside.mean() < 0.9
    for a, b in ((0.0, 1.0), (-0.0, 1.0), (0.0, -1.0), (-0.0, -1.0), (1e-300, 1.0), (-1e-300, 1.0),
                 (math.inf, math.inf), (-math.inf, math.inf), (1.0, math.inf), (-1.0, math.inf)):
        assert math.copysign(1.0, atan2_fast(a, b)) == math.copysign(1.0, math.atan2(a, b))
        assert atan2_fast(a, b) == math.atan2(a, b)


def test_wind_interpolation_equals_environment_wind_en():
    """The RHS's wind lookup (each call starting from the previous call's segment, as in
    flight) against environment.wind.wind_en."""
    v = load_vehicle(BOOSTER).model.wind
    tab = np.column_stack([v.altitude_m, v.east_m_s, v.north_m_s]).astype(float)
    alt = np.asarray(v.altitude_m, dtype=float)
    e_t, n_t = np.asarray(v.east_m_s, float), np.asarray(v.north_m_s, float)
    seg = -1
    for h in np.concatenate([[-100.0, 0.0, 30000.0, 5e4], np.linspace(0, 30000, 97)]):
        *ours, seg = table_interp2_from(h, tab, len(alt), 1, 2, seg)
        ref = wind_en(h, alt, e_t, n_t)
        assert ours[0] == pytest.approx(ref[0], rel=1e-14, abs=1e-14)
        assert ours[1] == pytest.approx(ref[1], rel=1e-14, abs=1e-14)


def test_table_lookup_from_a_guessed_segment_is_the_bisection_bit_for_bit():
    """The RHS's table lookups start from the previous evaluation's segment
    (``table_bracket_from``); whatever the guess (right, wrong, out of range), the answer is
    the bisection's, bit for bit: x inside segments, on rows, beyond both ends, NaN; tables
    of 1 to 40 strictly increasing rows."""
    rng = np.random.default_rng(11)
    for n in (1, 2, 3, 8, 40):
        tab = np.column_stack([np.cumsum(rng.uniform(0.1, 2.0, n)), rng.normal(size=n)])
        xs = np.concatenate([rng.uniform(tab[0, 0] - 1.0, tab[-1, 0] + 1.0, 60), tab[:, 0],
                             [np.nan, -np.inf, np.inf]])
        for x in xs:
            ref = table_bracket(float(x), tab, n)
            for guess in range(-2, n + 2):
                got = table_bracket_from(float(x), tab, n, guess)
                assert got[:2] == ref[:2], (n, x, guess)
                assert np.array_equal(got[2], ref[2], equal_nan=True), (n, x, guess)


def test_aero_table_interpolation_equals_numpy():
    m = load_vehicle(BOOSTER).model
    tab = aero_table(m)
    for mach in np.linspace(-0.1, 9.0, 53):
        ca, cna, xcp = aero_coefficients(mach, tab, tab.shape[0])
        assert ca == pytest.approx(np.interp(mach, tab[:, 0], tab[:, 1]), rel=1e-14)
        assert cna == pytest.approx(np.interp(mach, tab[:, 0], tab[:, 2]), rel=1e-14)
        assert xcp == pytest.approx(np.interp(mach, tab[:, 0], tab[:, 3]), rel=1e-14)


@pytest.mark.parametrize("name", list(MODEL_IDS))
def test_affine_coefficients_equal_probing_the_kernels(name):
    """The closed-form N and c of the coupled mass matrix equal the kernels' response to unit u
    and unit delta_ddot (the kernels are affine in both), and x_dot is d/dt of slosh_axial's x."""
    model = MODEL_IDS[name]
    om, gb, zr, zt, al, a = 4.0, 14.0, 0.01, 0.002, 0.6667, 1.83
    rng = np.random.default_rng(3)
    for _ in range(5):
        y, z, yd, zd = rng.normal(0.0, [0.2, 0.2, 0.5, 0.5])
        a0 = np.array(slosh_accel(model, y, z, yd, zd, 0.0, 0.0, om, gb, zr, zt, al, a))
        c1 = np.array(slosh_accel(model, y, z, yd, zd, 1.0, 0.0, om, gb, zr, zt, al, a)) - a0
        c2 = np.array(slosh_accel(model, y, z, yd, zd, 0.0, 1.0, om, gb, zr, zt, al, a)) - a0
        n11, n12, n21, n22, cy, cz = affine_coefficients(model, y, z, om, gb)
        assert np.allclose([n11, n21], c1, rtol=0, atol=1e-12)
        assert np.allclose([n12, n22], c2, rtol=0, atol=1e-12)
        # linearity in u: a random u is a0 + N u
        u = rng.normal(0.0, 3.0, 2)
        au = np.array(slosh_accel(model, y, z, yd, zd, u[0], u[1], om, gb, zr, zt, al, a))
        assert np.allclose(au, a0 + np.array([[n11, n12], [n21, n22]]) @ u, rtol=0, atol=1e-11)
        x0 = slosh_axial(model, y, z, yd, zd, 0.0, 0.0, om, gb)[1]
        x1 = slosh_axial(model, y, z, yd, zd, 1.0, 0.0, om, gb)[1]
        x2 = slosh_axial(model, y, z, yd, zd, 0.0, 1.0, om, gb)[1]
        assert x1 - x0 == pytest.approx(cy, abs=1e-12)
        assert x2 - x0 == pytest.approx(cz, abs=1e-12)
        # x_dot by central difference of x along the straight path (y + yd t, z + zd t)
        e = 1e-6
        xp = slosh_axial(model, y + yd * e, z + zd * e, yd, zd, 0.0, 0.0, om, gb)[0]
        xm = slosh_axial(model, y - yd * e, z - zd * e, yd, zd, 0.0, 0.0, om, gb)[0]
        assert axial_rate(model, y, z, yd, zd, om, gb) == pytest.approx((xp - xm) / (2 * e), rel=1e-6, abs=1e-12)


@pytest.mark.parametrize("name", list(MODEL_IDS))
def test_the_couplings_tank_forcing_is_the_public_kernels_bit_for_bit(name):
    """tank_forcing (the flight's coupling) computes the Bauer factors once and passes them to
    the kernels' ``*_with`` forms; its results are the public kernels' (the analysis tools'),
    each computing its own, bit for bit, for every model."""
    model = MODEL_IDS[name]
    om, gb, zr, zt, al, a = 4.0, 14.0, 0.01, 0.002, 0.6667, 1.83
    rng = np.random.default_rng(11)
    for _ in range(20):
        y, z, yd, zd = rng.normal(0.0, [0.2, 0.2, 0.5, 0.5])
        # body rates (0, 0, 1), the c.m. and the rest station at 0: px is the kernels' rise,
        # and g0y = y - 2 x_dot exactly (one rounding either way)
        (a0y, a0z, x0a, n11, n12, n21, n22, cy, cz, px, _, g0y, _) = tank_forcing(
            model, y, z, yd, zd, om, gb, zr, zt, al, a, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, False)
        assert (a0y, a0z) == slosh_accel(model, y, z, yd, zd, 0.0, 0.0, om, gb, zr, zt, al, a)
        assert (px, x0a) == slosh_axial(model, y, z, yd, zd, 0.0, 0.0, om, gb)
        assert (n11, n12, n21, n22, cy, cz) == affine_coefficients(model, y, z, om, gb)
        assert g0y == y - 2.0 * axial_rate(model, y, z, yd, zd, om, gb)


@kernel
def _bauer_factors_as_the_kernels_had_them(y, z, omega, gbar):
    """k and Sherman-Morrison's factor as slosh_accel, slosh_axial and affine_coefficients
    computed them before bauer_shared (issue 15, fifteenth pass)."""
    w2 = omega * omega
    k2 = (w2 / gbar) ** 2
    r2 = y * y + z * z
    return omega * omega / gbar, k2 / (1.0 + k2 * r2)


def test_bauer_shared_factors_are_the_kernels_former_ones_bit_for_bit():
    """Computing the factors once changed no bit of a flight: bauer_shared's (k, c) are the
    expressions each kernel evaluated for itself, over states, frequencies and gravities."""
    rng = np.random.default_rng(5)
    for _ in range(200):
        y, z = rng.normal(0.0, 0.3, 2)
        om, gb = rng.uniform(0.5, 8.0), rng.uniform(0.2, 60.0)
        for model in (BAUER, BAUER_EQ20):
            assert bauer_shared(model, y, z, om, gb) == _bauer_factors_as_the_kernels_had_them(y, z, om, gb)
    for name in ("spring", "pendulum", "spherical"):
        assert bauer_shared(MODEL_IDS[name], 0.1, 0.2, 4.0, 14.0) == (0.0, 0.0)


def test_burnout_memo_follows_every_input_it_reads():
    """burnout_time is memoised on the values it reads: a vehicle with another thrust, residual
    or throttle point gets its own solve, never a stale one (the memo serves a campaign's two
    asks per vehicle)."""
    import copy

    import yaml

    from delta_sim.vehicle import Vehicle
    from delta_sim.vehicle.propulsion import _solve_burnout

    raw = yaml.safe_load(BOOSTER.read_text())
    t0 = burnout_time(Vehicle.from_mapping(raw).model)
    assert t0 == _solve_burnout(Vehicle.from_mapping(raw).model)
    edits = [lambda r: r["engines"].update(thrust_vac_n=float(r["engines"]["thrust_vac_n"]) * 1.01),
             lambda r: next(iter(r["tanks"].values())).update(residual_kg=2500.0),
             lambda r: r["engines"]["throttle"][-1].update(throttle=0.6)]
    for edit in edits:
        r = copy.deepcopy(raw)
        edit(r)
        m = Vehicle.from_mapping(r).model
        assert burnout_time(m) == _solve_burnout(m) != t0


def test_pd_schedule_points_are_the_rigid_parameters_of_their_times():
    """The schedule's gains come from the rigid body at each point's time (NominalBurn holds the
    burn's invariants once per model): the pitch gain at every point equals the one rebuilt
    here from the primitives (the structure lump, the throttle integral, each tank's fill
    built afresh), bit for bit."""
    from delta_sim.vehicle.arrays import pd_schedule, structure_lump
    from delta_sim.vehicle.mass_properties import rigid_body_py
    from delta_sim.vehicle.tank_tables import fill_of

    m = load_vehicle(BOOSTER).model
    pd = m.autopilot.pd
    pts = pd_schedule(m)
    assert len(pts) > 20
    mdot = m.engines.thrust_vac_n / (m.engines.isp_vac_s * G0)
    fr = flow_fractions(m)
    tab = throttle_table(m)
    for p in pts[::7]:
        t = p["time_s"]
        used = mdot * throttle_integral(tab, float(t))
        fills = [fill_of(tk, tk.load_kg - fr[n] * used, sloshing=False) for n, tk in m.tanks.items()]
        mass, x, _, iyy = rigid_body_py(*structure_lump(m), fills)
        thrust = float(np.interp(t, tab[:, 0], tab[:, 1])) * m.engines.thrust_vac_n
        g = iyy / (thrust * (x - m.engines.gimbal_x_m))
        assert p["d"][0, 1] == -(g * pd.bandwidth_rad_s * pd.bandwidth_rad_s)
