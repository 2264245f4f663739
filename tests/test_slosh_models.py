"""The five slosh models: conservation, small-amplitude limit, split damping (Eqs 13-27).

Tolerances. Fixed-step RK4 applied to a harmonic oscillator multiplies the energy by
|R(i w h)|^2 = 1 - (w h)^6 / 72 + O((w h)^8) per step (R is RK4's stability polynomial), so
after n steps the relative energy drift is about n (w h)^6 / 72. The nonlinear models at the
amplitudes used here (r <= 0.3 a) stay within a small factor of that; tests allow 5x.
"""

import math

import numpy as np
import pytest

from delta_sim.slosh import models as sm
from delta_sim.slosh.registry import MODELS
from delta_sim.slosh.excitation import (
    N_PARAMS,
    P_ALPHA,
    P_GBAR,
    P_OMEGA,
    P_OMEGA_F,
    P_RADIUS,
    P_X0,
    P_ZETA_R,
    P_ZETA_T,
    integrate_base_excited,
)

A = 0.1519  # Hutton's tank radius, m
G = 9.80665
C_S = 1.8411837813 * math.tanh(1.8411837813 * 2.0)  # h/a = 2
OMEGA = math.sqrt(G / A * C_S)
ALL = tuple(m.id for m in MODELS)  # every model of the registry, in id order


def params(zeta_r=0.0, zeta_t=0.0, x0=0.0, eta=1.0, alpha=2 / 3, n=1):
    p = np.zeros((n, N_PARAMS))
    p[:, P_OMEGA] = OMEGA
    p[:, P_GBAR] = G
    p[:, P_ZETA_R] = zeta_r
    p[:, P_ZETA_T] = zeta_t
    p[:, P_ALPHA] = alpha
    p[:, P_RADIUS] = A
    p[:, P_X0] = x0
    p[:, P_OMEGA_F] = eta * OMEGA
    return p


def energy(model, s, alpha=2 / 3):
    return np.array([sm.slosh_energy(model, *row, OMEGA, G, alpha, A) for row in s])


@pytest.mark.parametrize("model", ALL, ids=lambda m: sm.MODEL_NAMES[m])
def test_free_undamped_energy_and_axial_angular_momentum_conserved(model):
    steps_per_period = 200
    periods = 200
    dt = 2 * math.pi / OMEGA / steps_per_period
    # A non-planar, non-circular start at 0.3 a: exercises every nonlinear term.
    x0 = np.array([[0.3 * A, 0.0, 0.0, 0.15 * A * OMEGA]])
    hist, status = integrate_base_excited(model, params(), x0, dt, steps_per_period * periods, 50)
    assert status[0] == 0
    s = hist[0]
    e = energy(model, s)
    n_steps = steps_per_period * periods
    bound = 5 * n_steps * (OMEGA * dt) ** 6 / 72
    assert np.max(np.abs(e / e[0] - 1)) < bound
    lz = s[:, 0] * s[:, 3] - s[:, 1] * s[:, 2]
    assert np.max(np.abs(lz / lz[0] - 1)) < bound
    # the state really moved through large amplitudes (not a trivial pass)
    assert np.max(np.hypot(s[:, 0], s[:, 1])) > 0.29 * A


@pytest.mark.parametrize("model", ALL[1:], ids=lambda m: sm.MODEL_NAMES[m])
def test_small_amplitude_limit_is_the_linear_spring_mass(model):
    # Forced near resonance with a tiny base motion: every nonlinear term is O((r/L)^2) ~ 1e-9
    # relative, so the models must agree with the spring-mass to ~1e-6 of the response.
    dt = 2 * math.pi / OMEGA / 100
    x0 = np.array([[1e-6 * A, 0.5e-6 * A, 0.0, 0.0]])
    p = params(zeta_r=0.01, zeta_t=0.01, x0=1e-6 * A, eta=0.97)
    ref, _ = integrate_base_excited(sm.SPRING, p, x0, dt, 100 * 60, 10)
    got, _ = integrate_base_excited(model, p, x0, dt, 100 * 60, 10)
    scale = np.max(np.abs(ref[0, :, :2]))
    assert scale > 5e-6 * A  # resonant growth happened
    np.testing.assert_allclose(got[0], ref[0], rtol=0, atol=1e-6 * scale * OMEGA)


def test_bauer_split_collapses_exactly_to_eq20_when_dampings_equal():
    dt = 2 * math.pi / OMEGA / 100
    x0 = np.array([[1e-3, 2e-3, 0.0, 0.0]])
    p = params(zeta_r=0.004, zeta_t=0.004, x0=0.0054 * A, eta=1.01)
    a, _ = integrate_base_excited(sm.BAUER_EQ20, p, x0, dt, 20000, 20)
    b, _ = integrate_base_excited(sm.BAUER, p, x0, dt, 20000, 20)
    np.testing.assert_array_equal(a, b)  # bit for bit


def _eq20_reference(y, z, yd, zd, uy, uz, zeta, alpha):
    """Eq 20 solved with a dense 2x2 solve (independent of the kernel's Sherman-Morrison)."""
    d = np.array([y, z])
    v = np.array([yd, zd])
    k2 = OMEGA**4 / G**2
    M = np.eye(2) + k2 * np.outer(d, d)
    r2 = d @ d
    rhs = (-2 * OMEGA * zeta * v - OMEGA**2 * d - k2 * (v @ v + 2 * OMEGA * zeta * (d @ v)) * d
           - OMEGA**2 * alpha / A**2 * r2 * d + np.array([uy, uz]))
    return np.linalg.solve(M, rhs)


def test_bauer_kernel_matches_eq20_written_out():
    rng = np.random.default_rng(7)
    for _ in range(50):
        y, z = rng.uniform(-0.4 * A, 0.4 * A, 2)
        yd, zd = rng.uniform(-0.4 * A * OMEGA, 0.4 * A * OMEGA, 2)
        uy, uz = rng.normal(0, 0.5, 2)
        got = sm.slosh_accel(sm.BAUER_EQ20, y, z, yd, zd, uy, uz, OMEGA, G, 0.01, 0.01, 2 / 3, A)
        np.testing.assert_allclose(got, _eq20_reference(y, z, yd, zd, uy, uz, 0.01, 2 / 3),
                                   rtol=1e-12, atol=1e-12)


def _energy_rate(model, state, u, zeta_r, zeta_t, h=1e-7):
    """dE/dt along the flow by a central difference of E (independent of the kernel's algebra)."""
    y, z, yd, zd = state
    ydd, zdd = sm.slosh_accel(model, y, z, yd, zd, u[0], u[1], OMEGA, G, zeta_r, zeta_t, 2 / 3, A)
    f = np.array([yd, zd, ydd, zdd])
    ep = sm.slosh_energy(model, *(np.asarray(state) + h * f), OMEGA, G, 2 / 3, A)
    em = sm.slosh_energy(model, *(np.asarray(state) - h * f), OMEGA, G, 2 / 3, A)
    return (ep - em) / (2 * h)


@pytest.mark.parametrize("model", (sm.SPHERICAL, sm.BAUER), ids=lambda m: sm.MODEL_NAMES[m])
def test_split_damping_power_is_radial_plus_tangential(model):
    """dE/dt = u . v - 2 w [zeta_r (1 + c r^2) rdot^2 + zeta_t r^2 thetadot^2] (Eqs 22-27).

    c r^2 is the squared slope of the surface the mass moves on (k^2 r^2 for the paraboloid,
    r^2 / (L^2 - r^2) for the sphere): radial damping acts on the meridional velocity along
    the surface, tangential damping on the azimuthal velocity.
    """
    rng = np.random.default_rng(3)
    zr, zt = 0.037, 0.00184
    for _ in range(20):
        # r >= 0.1 a, |v| <= 0.42 a omega: Eq 26's projector is reproduced to (tau |v| / r)^2 < 2e-7
        rr, th = rng.uniform(0.1 * A, 0.3 * A), rng.uniform(0, 2 * math.pi)
        y, z = rr * math.cos(th), rr * math.sin(th)
        yd, zd = rng.uniform(-0.3 * A * OMEGA, 0.3 * A * OMEGA, 2)
        u = rng.normal(0, 0.3, 2)
        r2 = y * y + z * z
        rdot = (y * yd + z * zd) / math.sqrt(r2)
        thdot = (y * zd - z * yd) / r2
        if model == sm.BAUER:
            c = (OMEGA**2 / G) ** 2
        else:
            L = G / OMEGA**2
            c = 1 / (L * L - r2)
        expect = u @ [yd, zd] - 2 * OMEGA * (zr * (1 + c * r2) * rdot**2 + zt * r2 * thdot**2)
        got = _energy_rate(model, (y, z, yd, zd), u, zr, zt)
        assert got == pytest.approx(expect, rel=1e-6, abs=1e-9)


def test_free_planar_decay_through_axis_depends_only_on_zeta_r():
    dt = 2 * math.pi / OMEGA / 200
    x0 = np.array([[0.2 * A, 0.0, 0.0, 0.0]])
    a, _ = integrate_base_excited(sm.BAUER, params(zeta_r=0.02, zeta_t=0.0005), x0, dt, 200 * 30, 10)
    b, _ = integrate_base_excited(sm.BAUER, params(zeta_r=0.02, zeta_t=0.05), x0, dt, 200 * 30, 10)
    c, _ = integrate_base_excited(sm.BAUER, params(zeta_r=0.01, zeta_t=0.0005), x0, dt, 200 * 30, 10)
    # The mass crosses the axis 60 times. On a straight path through the axis the regularised
    # projector of Eq 26 is exactly radial, so zeta_t leaves no trace beyond round-off.
    np.testing.assert_allclose(a[0], b[0], rtol=0, atol=1e-10 * 0.2 * A * OMEGA)
    assert np.max(np.abs(a[0, :, 0] - c[0, :, 0])) > 0.05 * A
    assert np.max(np.abs(a[0, :, 1])) == 0.0  # planar stays planar


def test_circular_swirl_loses_energy_only_through_zeta_t():
    # Free circular orbit of the Bauer model: Omega_c^2 = omega^2 (1 + alpha r^2 / a^2).
    r = 0.25 * A
    om_c = OMEGA * math.sqrt(1 + 2 / 3 * r**2 / A**2)
    x0 = np.array([[r, 0.0, 0.0, r * om_c]])
    dt = 2 * math.pi / OMEGA / 200
    n = 200 * 50
    hist, _ = integrate_base_excited(sm.BAUER, params(zeta_r=0.05, zeta_t=0.0), x0, dt, n, 100)
    e = energy(sm.BAUER, hist[0])
    # RK4 drift bound plus the projector's leak of zeta_r into the azimuthal direction,
    # (tau Omega_c)^2 zeta_r with tau = TAU_REL / omega, acting for the whole run.
    leak = 2 * (sm.TAU_REL * om_c / OMEGA) ** 2 * 0.05 * OMEGA * n * dt
    assert np.max(np.abs(e / e[0] - 1)) < 5 * n * (om_c * dt) ** 6 / 72 + leak
    rad = np.hypot(hist[0, :, 0], hist[0, :, 1])
    assert np.max(np.abs(rad / r - 1)) < 1e-6
    hist2, _ = integrate_base_excited(sm.BAUER, params(zeta_r=0.05, zeta_t=0.002), x0, dt, n, 100)
    e2 = energy(sm.BAUER, hist2[0])
    assert e2[-1] < 0.9 * e2[0]


def test_spherical_pendulum_outside_its_hemisphere_is_nan_not_clipped():
    """On and outside the hemisphere (r >= L) every spherical kernel answers NaN, the RHS's
    as the model's: on the boundary to the last bit too (slosh.models.sphere_s2 compares
    before it subtracts: fused, L^2 - r^2 there would be L^2's rounding error, of either
    sign); just inside it they answer finite values."""
    from delta_sim.dynamics.vehicle_rhs import affine_coefficients, axial_rate

    L = G / OMEGA**2
    for r in (L, L * (1.0 + 2.0**-40), 1.5 * L):
        for y, z in ((r, 0.0), (0.0, -r), (0.6 * r, -0.8 * r)):
            if math.hypot(y, z) < L:  # 0.6 L, 0.8 L rounded inside
                continue
            assert all(math.isnan(v) for v in sm.slosh_accel(sm.SPHERICAL, y, z, 0, 0, 0, 0, OMEGA, G, 0, 0, 0, A))
            assert all(math.isnan(v) for v in sm.slosh_axial(sm.SPHERICAL, y, z, 0, 0, 0, 0, OMEGA, G))
            assert math.isnan(sm.slosh_energy(sm.SPHERICAL, y, z, 0, 0, OMEGA, G, 0, A))
            assert all(math.isnan(v) for v in affine_coefficients(sm.SPHERICAL, y, z, OMEGA, G))
            assert math.isnan(axial_rate(sm.SPHERICAL, y, z, 0.1, 0.1, OMEGA, G))
    inside = L * (1.0 - 1e-12)
    assert all(math.isfinite(v) for v in sm.slosh_accel(sm.SPHERICAL, inside, 0.0, 0, 0, 0, 0, OMEGA, G, 0, 0, 0, A))
    assert all(math.isfinite(v) for v in affine_coefficients(sm.SPHERICAL, inside, 0.0, OMEGA, G))
    hist, status = integrate_base_excited(
        sm.SPHERICAL, params(), np.array([[0.9 * L, 0.0, 3 * OMEGA * L, 0.0]]), 1e-3, 2000, 1
    )
    assert status[0] == 1


def test_tank_force_is_spring_force_for_linear_model():
    y, z, yd, zd = 0.01, -0.02, 0.03, 0.04
    uy, uz = 0.2, -0.1
    zeta = 0.01
    ydd, zdd = sm.slosh_accel(sm.SPRING, y, z, yd, zd, uy, uz, OMEGA, G, zeta, zeta, 0, A)
    fx, fy, fz = sm.slosh_tank_force(sm.SPRING, 3.0, y, z, yd, zd, ydd, zdd, uy, uz, OMEGA, G)
    k, c = 3.0 * OMEGA**2, 2 * 3.0 * zeta * OMEGA
    assert fy == pytest.approx(k * y + c * yd, rel=1e-12)
    assert fz == pytest.approx(k * z + c * zd, rel=1e-12)
    assert fx == pytest.approx(-3.0 * G)


def test_bauer_axial_motion_follows_the_paraboloid():
    # x = k r^2 / 2: check xdd against a finite difference of x along a trajectory.
    dt = 1e-4
    x0 = np.array([[0.1 * A, 0.05 * A, 0.0, 0.1 * A * OMEGA]])
    hist, _ = integrate_base_excited(sm.BAUER_EQ20, params(zeta_r=0.01), x0, dt, 400, 1)
    s = hist[0]
    xs = []
    xdds = []
    for row in s:
        ydd, zdd = sm.slosh_accel(sm.BAUER_EQ20, *row, 0.0, 0.0, OMEGA, G, 0.01, 0.01, 2 / 3, A)
        x, xdd = sm.slosh_axial(sm.BAUER_EQ20, *row, ydd, zdd, OMEGA, G)
        xs.append(x)
        xdds.append(xdd)
    xs = np.array(xs)
    fd = (xs[2:] - 2 * xs[1:-1] + xs[:-2]) / dt**2
    np.testing.assert_allclose(fd, np.array(xdds)[1:-1], rtol=1e-4, atol=1e-6)
    assert xs[0] == pytest.approx(0.5 * OMEGA**2 / G * (0.1**2 + 0.05**2) * A**2)
