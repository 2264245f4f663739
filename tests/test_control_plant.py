"""Linearised plant: rigid body, slosh coupling, actuator, roll (delta_sim.control.plant).

The plant point is the representative ~140 t / 2.3 MN / 3.7 m booster at T = 30 s of
:mod:`delta_sim.control.reference` (documented there), not the vehicle file, so these tests
hold the physics independently of the vehicle model.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from delta_sim.control.plant import (
    PlantPoint, SloshModePoint, pitch_plant, rigid_body_pitch, rigid_body_pitch_matrices,
    roll_plant, tvc_actuator,
)
from delta_sim.control.reference import representative_plant_point
from delta_sim.errors import InputError
from delta_sim.slosh.modal import tank_modes


@pytest.fixture(scope="module")
def pp() -> PlantPoint:
    return representative_plant_point()


def test_aerodynamic_instability_root_is_sqrt_mu_alpha(pp):
    """Without drift coupling (V -> inf at fixed q) and pitch damping the slosh-free rigid body
    is theta'' = mu_alpha theta: roots +-sqrt(mu_alpha) and the neutral drift (Greensite Ch. 1)."""
    p = replace(pp.without_slosh(), velocity_m_s=1e12, cmq_per_rad=0.0)
    lam = np.sort(np.linalg.eigvals(rigid_body_pitch_matrices(p)[0]).real)
    r = math.sqrt(pp.mu_alpha)
    assert pp.mu_alpha > 0.0  # c.p. forward of the c.m.: unstable
    np.testing.assert_allclose(lam, [-r, 0.0, r], atol=1e-9)


def test_rigid_body_with_drift_matches_hand_characteristic_polynomial(pp):
    """(I s^2 - M_q s - l_cp N_a)(M s + N_a/V) + l_cp (N_a/V)(T - D_A + N_a) = 0, from the
    module's two rigid-body equations written out by hand (docs/control.md)."""
    p = pp.without_slosh()
    I, M, Na, V = p.inertia_pitch_kg_m2, p.mass_kg, p.normal_force_slope_n_per_rad, p.velocity_m_s
    lcp, Mq, NaV = p.cp_arm_m, p.pitch_damping_n_m_s, Na / V
    T_minus_DA = p.mass_kg * p.axial_accel_m_s2
    poly = np.polymul([I, -Mq, -lcp * Na], [M, NaV])
    poly = np.polyadd(poly, [lcp * NaV * (T_minus_DA + Na)])
    expected = np.sort_complex(np.roots(poly))
    got = np.sort_complex(np.linalg.eigvals(rigid_body_pitch_matrices(p)[0]))
    np.testing.assert_allclose(got, expected, rtol=1e-9, atol=1e-12)
    assert np.max(got.real) > 0.0  # the aerodynamic divergence survives the drift coupling


def test_light_slosh_mass_oscillates_at_eq1_frequency_with_its_damping(pp):
    """A slosh mass 1e-6 of the vehicle barely loads the body: the open-loop root is the tank's
    own Eq 1 frequency with its damping ratio (to O(m/M))."""
    light = tuple(replace(m, mass_kg=m.mass_kg * 1e-6) for m in pp.slosh)
    A, _ = rigid_body_pitch_matrices(replace(pp, slosh=light))
    lam = np.linalg.eigvals(A)
    for m in pp.slosh:
        k = np.argmin(np.abs(lam - complex(-m.zeta * m.omega_rad_s, m.omega_rad_s * math.sqrt(1 - m.zeta**2))))
        assert abs(lam[k]) == pytest.approx(m.omega_rad_s, rel=1e-5)
        assert -lam[k].real / abs(lam[k]) == pytest.approx(m.zeta, rel=1e-3)


def test_plant_slosh_frequency_is_eq1_of_the_tank(pp):
    """The representative point's slosh data are Eqs 1-6 at the fill and a_x (cross-check with
    delta_sim.slosh.modal, which evaluates Eq 1 independently)."""
    m = pp.slosh[0]
    h = (70.0e3 - 16.4e3) / (1141.0 * math.pi * 1.85**2)
    tm = tank_modes(1.85, h, pp.axial_accel_m_s2)
    eq1 = math.sqrt(pp.axial_accel_m_s2 / 1.85 * 1.8411837813 * math.tanh(1.8411837813 * h / 1.85))
    assert m.omega_rad_s == pytest.approx(eq1, rel=1e-9)
    assert m.x_m == pytest.approx(14.0 + tm.first.mass_height_m, rel=1e-12)


def test_free_free_slosh_frequency_is_raised_by_the_vehicle_recoil(pp):
    """No thrust, no aero: a spring-mass in a free rigid body oscillates at
    w_c^2 = w^2 / (1 - m/M - m l^2 / I) (Schur complement of the mass matrix: the slosh mass
    sees the body's reduced mass at its station). Exact for this model."""
    m = pp.slosh[0]
    p = replace(pp, thrust_n=1e-9, axial_accel_m_s2=1e-15, q_pa=0.0, slosh=(m,))
    lam = np.linalg.eigvals(rigid_body_pitch_matrices(replace(p, slosh=(replace(m, zeta=0.0),)))[0])
    l = m.x_m - p.cm_x_m
    wc = m.omega_rad_s / math.sqrt(1.0 - m.mass_kg / p.mass_kg - m.mass_kg * l * l / p.inertia_pitch_kg_m2)
    assert np.max(np.abs(lam.imag)) == pytest.approx(wc, rel=1e-7)
    assert wc > 1.04 * m.omega_rad_s  # a 10 t mass in a 116 t vehicle: a 5 % shift


def test_thrusting_free_body_slosh_frequency_includes_the_offset_effect(pp):
    """Thrust but no aerodynamics, gimbal fixed, one undamped tank. Eliminating the cyclic z
    (the a_x theta terms of the z and eta equations cancel), the theta and eta equations
    I thdd + m l etadd = a_x m eta, m l thdd + m (1 - m/M) etadd = -k eta give exactly
    w_c^2 = (w^2 + a_x m l / I) / (1 - m/M - m l^2 / I): the offset effect of Eq 7 stiffens a
    forward slosh mass. A sign error in either a_x coupling changes this number. (The slosh
    mass is put 5 m forward of the c.m., where the offset effect is large.)"""
    m = replace(pp.slosh[0], zeta=0.0, x_m=pp.cm_x_m + 5.0)
    p = replace(pp, q_pa=0.0, cmq_per_rad=0.0, slosh=(m,))
    lam = np.linalg.eigvals(rigid_body_pitch_matrices(p)[0])
    l = m.x_m - p.cm_x_m
    I, M, ax = p.inertia_pitch_kg_m2, p.mass_kg, p.axial_accel_m_s2
    wc2 = (m.omega_rad_s**2 + ax * m.mass_kg * l / I) / (1.0 - m.mass_kg / M - m.mass_kg * l * l / I)
    assert np.max(np.abs(lam.imag)) == pytest.approx(math.sqrt(wc2), rel=1e-9)
    # conservative (no aerodynamics, no damping): the slosh pair is purely oscillatory and the
    # rigid-body drift roots are zero (a double root: numerically split by ~sqrt(eps))
    osc = lam[np.abs(lam.imag) > 1e-6]
    assert len(osc) == 2 and np.max(np.abs(osc.real)) < 1e-12 * math.sqrt(wc2)
    assert np.max(np.abs(lam[np.abs(lam.imag) <= 1e-6])) < 1e-7
    assert ax * m.mass_kg * l / I > 1e-3 * m.omega_rad_s**2  # 0.2 % of w^2: visible at 1e-9


def test_gimbal_sign_and_control_effectiveness(pp):
    """Positive gimbal angle gives a nose-up pitch acceleration mu_c = T l_g / I (slosh frozen)
    and a lateral force -T delta."""
    A, B = rigid_body_pitch_matrices(pp.without_slosh())
    assert B[1, 0] == pytest.approx(pp.thrust_n * pp.gimbal_arm_m / pp.inertia_pitch_kg_m2, rel=1e-12)
    assert B[2, 0] == pytest.approx(-pp.thrust_n / pp.mass_kg, rel=1e-12)


def test_named_signals_and_actuator_bandwidth(pp):
    plant = pitch_plant(pp)
    assert list(plant.input_labels) == ["delta_cmd_rad", "v_wind_pitch_m_s"]
    assert {"theta_meas_rad", "q_meas_rad_s", "alpha_pitch_rad", "eta_lox_m"} <= set(plant.output_labels)
    act = tvc_actuator(pp)
    np.testing.assert_allclose(np.linalg.eigvals(act.A), [-pp.actuator_bandwidth_rad_s])
    act2 = tvc_actuator(replace(pp, actuator_damping=0.7))
    assert np.abs(np.linalg.eigvals(act2.A)) == pytest.approx([30.0, 30.0])
    yaw = rigid_body_pitch(pp, axis="yaw")
    assert yaw.state_labels[:3] == ["psi_rad", "r_rad_s", "ydot_m_s"]


def test_roll_plant_is_inertia_with_effector_lag(pp):
    r = roll_plant(pp)
    np.testing.assert_allclose(np.sort(np.linalg.eigvals(r.A).real), [-20.0, 0.0, 0.0], atol=1e-12)
    # DC: torque -> roll acceleration 1 / I_x
    assert r.A[1, 2] == pytest.approx(1.0 / pp.inertia_roll_kg_m2)


def test_bad_plant_points_raise_input_error(pp):
    with pytest.raises(InputError, match="gimbal_x_m"):
        rigid_body_pitch_matrices(replace(pp, gimbal_x_m=pp.cm_x_m + 1.0))
    with pytest.raises(InputError, match="slosh_damping"):
        pp.with_slosh_damping(1.5)
    with pytest.raises(InputError, match="slosh.lox"):
        rigid_body_pitch_matrices(replace(pp, slosh=(SloshModePoint("lox", 1.0, -1.0, 0.01, 10.0),)))
