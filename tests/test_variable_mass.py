"""Variable-mass terms (delta_sim.dynamics.variable_mass, the compiled kernels the flight core
calls): a spinning, burning body in free space, integrated here with those kernels, loses
angular momentum exactly as the jet carries it away; the roll law of a body burning at the
axis; the terms off break the identity. The same identity on the production path (the
compiled RHS): tests/test_variable_mass_flight.py."""

from __future__ import annotations

import math

import numpy as np
import pytest

from delta_sim.dynamics.variable_mass import (
    exit_disc_inertia_per_mass,
    feed_flow_force,
    feed_flow_moment,
    jet_coriolis_force,
    jet_damping_moment,
    on_axis_terms,
)
from delta_sim.integrate import rk4_step

# Model: rigid structure (mass MS, c.m. XS, inertia IS about its own c.m.) + a propellant
# charge centred at the exit station XE (its inertia per mass KP about its centre; burned at
# the exit, so no internal flow) leaving through a disc of radius RN with speed U along -x.
MS, XS, IS = 1000.0, np.array([0.0, 0.0, 0.0]), np.diag([200.0, 1500.0, 1400.0])
MP0, KP = 800.0, np.diag([0.9, 0.6, 0.6])
XE = np.array([-2.0, 0.25, 0.0])  # off-axis: the c.m. drifts laterally through the structure
RN, MDOT, U = 0.3, 30.0, 2000.0


def _mass_props(t, xp=XE):
    """m, c.m. c (structure axes), inertia about c, dc/dt; propellant charge centred at xp."""
    mp = MP0 - MDOT * t
    m = MS + mp
    c = (MS * XS + mp * xp) / m
    ds, dp = XS - c, xp - c
    eye = np.eye(3)
    inertia = IS + MS * (ds @ ds * eye - np.outer(ds, ds)) + mp * (KP + dp @ dp * eye - np.outer(dp, dp))
    cdot = MDOT * (c - xp) / m
    return m, c, inertia, cdot


def _disc(rn):
    """J_e of (VM4) as a matrix."""
    jx, jt = exit_disc_inertia_per_mass(rn)
    return np.diag([jx, jt, jt])


def _skew(w):
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def _rhs(t, x, args, out):
    """x = [R (3), V (3), C (9, row-major, body->inertial), omega (3), H_jet (3)]; (VM1-VM4)."""
    moment_on, force_on, xp, feed_moment_on = args
    C = x[6:15].reshape(3, 3)
    w = x[15:18]
    m, c, inertia, cdot = _mass_props(t, xp)
    h = 1e-4
    idot = (_mass_props(t + h, xp)[2] - _mass_props(t - h, xp)[2]) / (2 * h)
    rho = XE - c
    rho_p = xp - c
    u_e = np.array([-U, 0.0, 0.0])
    f_b = -MDOT * u_e + (np.add(jet_coriolis_force(*w, MDOT, *rho), feed_flow_force(*w, MDOT, *rho, *rho_p))
                         if force_on else 0.0)
    m_b = -MDOT * np.cross(rho, u_e) - idot @ w
    if feed_moment_on:
        m_b = m_b + feed_flow_moment(*w, MDOT, *rho, *rho_p, *cdot, m)
    if moment_on:
        m_b = m_b + jet_damping_moment(*w, MDOT, *rho, RN)
    out[0:3] = x[3:6] + C @ cdot
    out[3:6] = C @ f_b / m
    out[6:15] = (C @ _skew(w)).ravel()
    out[15:18] = np.linalg.solve(inertia, m_b - np.cross(w, inertia @ w))
    # what the exhaust carries away about the inertial origin: its orbital angular momentum
    # (exit position x exit velocity) and the spin of the exit disc, per unit mass
    r_exit = x[0:3] + C @ rho
    v_exit = x[3:6] + C @ (np.cross(w, rho) + u_e)
    out[18:21] = MDOT * (np.cross(r_exit, v_exit) + C @ (_disc(RN) @ w))


def _total_h(t, x, xp=XE):
    """Body (rigid contents + the internal feed flow p -> e, momentum q = mdot (e - p) and
    angular momentum mdot rho_p x rho_e about the c.m.) + exhaust, about the origin."""
    m, c, inertia, _ = _mass_props(t, xp)
    C = x[6:15].reshape(3, 3)
    q = MDOT * (XE - xp)
    h_int = MDOT * np.cross(xp - c, XE - c)
    return (np.cross(x[0:3], m * x[3:6] + C @ q) + C @ (inertia @ x[15:18] + h_int) + x[18:21])


def _fly(moment_on=True, force_on=True, t_end=5.0, h=0.01, xp=XE, feed_moment_on=True):
    x = np.zeros(21)
    x[0:3] = [10.0, -20.0, 5.0]           # off the origin: orbital terms matter
    x[3:6] = [100.0, 50.0, -30.0]
    x[6:15] = np.eye(3).ravel()
    x[15:18] = [2.0, 0.3, -0.2]           # spinning and coning
    ks = [np.empty(21) for _ in range(5)]
    h0 = _total_h(0.0, x, xp)
    n = int(round(t_end / h))
    worst = 0.0
    for j in range(n):
        rk4_step.py_func(_rhs, j * h, x, h, (moment_on, force_on, xp, feed_moment_on), *ks)
        worst = max(worst, float(np.linalg.norm(_total_h((j + 1) * h, x, xp) - h0)))
    spin0 = float(np.linalg.norm(_mass_props(0.0, xp)[2] @ np.array([2.0, 0.3, -0.2])))
    return x, h0, worst, spin0


def test_burning_body_loses_angular_momentum_as_the_jet_carries_it():
    """Body + exhaust angular momentum about a fixed point is constant to RK4 accuracy
    over a 3 s burn (90 kg of 1800 kg) while the exhaust carries away more than the body's
    initial total: the residual is RK4 truncation (halving the step divides it by ~16;
    measured 5e-7 -> 3e-8 of the body's initial spin angular momentum I omega). With the
    jet damping moment off, or the jet Coriolis force off, the identity fails by 2e-2 and
    1 of the spin within 1 s."""
    x, h0, worst, spin0 = _fly(t_end=3.0)
    assert np.linalg.norm(x[18:21]) > np.linalg.norm(h0)
    worst_half = _fly(t_end=3.0, h=0.005)[2]
    assert worst_half < worst / 8.0
    assert worst_half < 1e-7 * spin0
    for off in ({"moment_on": False}, {"force_on": False}):
        worst_off = _fly(**off, t_end=1.0)[2]
        assert worst_off > 1e-2 * spin0, off


def test_tank_away_from_the_exit_with_its_feed_flow():
    """Propellant drawn from a tank 3 m forward of and 0.3 m beside the exit (so the c.m.
    drifts through the structure along and across): with the feed-flow force and moment
    (VM5-VM6) the identity still holds to RK4 accuracy over 1 s (measured 8e-7 -> 5e-8 ->
    3e-9 of the spin for h = 10, 5, 2.5 ms); without the feed-flow force, or its moment, it
    fails (measured 12 and ~1e-2 of the spin)."""
    xp = np.array([1.0, -0.05, 0.3])
    x, h0, worst, spin0 = _fly(t_end=1.0, xp=xp)
    worst_half = _fly(t_end=1.0, h=0.005, xp=xp)[2]
    assert worst_half < worst / 8.0
    assert worst_half < 2e-7 * spin0
    assert _fly(t_end=1.0, xp=xp, force_on=False)[2] > 1.0 * spin0
    assert _fly(t_end=1.0, xp=xp, feed_moment_on=False)[2] > 1e-3 * spin0


def test_jet_damping_moment_axial_exit_closed_form():
    """rho_e = (-l, 0, 0): M = -mdot (r_n^2/2 p, (l^2 + r_n^2/4) q, (l^2 + r_n^2/4) r)."""
    w = np.array([0.7, -0.2, 0.4])
    m = jet_damping_moment(*w, 50.0, -6.0, 0.0, 0.0, 0.5)
    np.testing.assert_allclose(m, -50.0 * np.array([0.125 * 0.7, (36 + 0.0625) * -0.2, (36 + 0.0625) * 0.4]),
                               rtol=1e-14)


def test_on_axis_reduction_is_the_general_terms_on_the_axis():
    """The RHS's :func:`on_axis_terms` (exit, feed station and c.m. rate on body x) equals
    the general forms' sums at those arguments, to round-off, over random rates, flows and
    stations (the internal flow's moment is zero there)."""
    rng = np.random.default_rng(5)
    for _ in range(200):
        w = rng.normal(0.0, 0.5, 3)
        mdot = rng.uniform(1.0, 3000.0)
        le, lp = rng.uniform(-40.0, -1.0), rng.uniform(-30.0, 30.0)
        rn, cdx, m = rng.uniform(0.1, 1.5), rng.normal(0.0, 0.05), rng.uniform(1e4, 5e5)
        f = np.add(jet_coriolis_force(*w, mdot, le, 0.0, 0.0), feed_flow_force(*w, mdot, le, 0.0, 0.0, lp, 0.0, 0.0))
        mo = np.add(jet_damping_moment(*w, mdot, le, 0.0, 0.0, rn),
                    feed_flow_moment(*w, mdot, le, 0.0, 0.0, lp, 0.0, 0.0, cdx, 0.0, 0.0, m))
        red = np.array(on_axis_terms(*w, mdot, le, lp, rn))
        scale_f = mdot * np.abs(w).max() * (abs(le) + abs(lp))
        scale_m = mdot * np.abs(w).max() * (le * le + rn * rn)
        np.testing.assert_allclose(red[:3], f, rtol=0, atol=1e-14 * scale_f)
        np.testing.assert_allclose(red[3:], mo, rtol=0, atol=1e-14 * scale_m)


def test_roll_law_of_a_body_burning_at_the_axis():
    """Pure roll, exit on the axis: d(I_x p)/dt = -mdot k_e^2 p with I_x = I0 - mdot k_p^2 t,
    so p = p0 (I_x / I0)^-(1 - k_e^2 / k_p^2) (k_e^2 = r_n^2 / 2): spin-up when the propellant's
    radius of gyration exceeds the exit's (Thomson 1961). Integrated (VM3-VM4) vs closed form."""
    i0, kp2, rn, mdot = 500.0, 0.9, 0.3, 20.0
    ke2 = rn * rn / 2

    def rhs(t, x, args, out):
        ix = i0 - mdot * kp2 * t
        m_jet = jet_damping_moment(x[0], 0.0, 0.0, mdot, -1.5, 0.0, 0.0, rn)[0]
        out[0] = (m_jet - (-mdot * kp2) * x[0]) / ix

    x = np.array([3.0])
    ks = [np.empty(1) for _ in range(5)]
    for j in range(2000):
        rk4_step.py_func(rhs, j * 0.01, x, 0.01, (), *ks)
    ratio = (i0 - mdot * kp2 * 20.0) / i0
    assert x[0] == pytest.approx(3.0 * ratio ** -(1 - ke2 / kp2), rel=1e-10)
    assert x[0] > 3.0 * 1.2  # spun up
    assert math.isfinite(x[0])
