"""Tank modal parameters (paper Eqs 1-6) and damping (Eqs 28-29)."""

import json
import math

import numpy as np
import pytest
from scipy.optimize import brentq
from scipy.special import jvp

from delta_sim.cli import main
from delta_sim.errors import InputError
from delta_sim.slosh.damping import (
    damping_ratio_from_log_decrement,
    ring_baffle_damping,
    smooth_wall_damping,
    smooth_wall_log_decrement,
)
from delta_sim.slosh.modal import bessel_roots, tank_modes


def test_bessel_roots_are_zeros_of_j1_prime_and_match_eq2():
    roots = bessel_roots(4)
    # Independent evaluation: bracket each root of J1'(x) and solve with Brent's method.
    brackets = [(1.0, 3.0), (4.0, 6.0), (7.5, 9.5), (10.5, 12.5)]
    for r, (lo, hi) in zip(roots, brackets):
        assert r == pytest.approx(brentq(lambda x: jvp(1, x), lo, hi, xtol=1e-14), abs=1e-12)
    # Eq 2 prints four significant decimals.
    np.testing.assert_allclose(roots, [1.841, 5.332, 8.536, 11.706], atol=6e-4)


def test_eqs_1_to_6_against_direct_evaluation():
    a, h, g = 1.7, 2.9, 23.0
    tm = tank_modes(a, h, g, liquid_mass_kg=1.0e5, n_modes=3)
    for m in tm.modes:
        e = m.epsilon
        th = math.tanh(e * h / a)
        assert m.omega_rad_s == pytest.approx(math.sqrt(g / a * e * th), rel=1e-14)  # Eq 1
        assert m.mass_fraction == pytest.approx(2 * th / (e * h / a * (e**2 - 1)), rel=1e-14)  # Eq 3
        assert m.l_eq4_m == pytest.approx(a / e * th, rel=1e-14)  # Eq 4 as printed
        assert m.l_m == pytest.approx(2 * a / e * math.tanh(e * h / (2 * a)), rel=1e-14)  # replaces it
        assert m.L_m == pytest.approx(a / e / th, rel=1e-14)  # Eq 5
        assert m.pivot_m == pytest.approx(h - m.l_m + m.L_m, rel=1e-14)  # Eq 6
        # Consistency of Eqs 1 and 5: a pendulum of length L in g has omega^2 = g / L.
        assert m.omega_rad_s**2 == pytest.approx(g / m.L_m, rel=1e-13)
    assert tm.c_s == pytest.approx(tm.modes[0].epsilon * math.tanh(tm.modes[0].epsilon * h / a))


def test_fixed_plus_sloshing_mass_preserve_liquid_mass_and_centre():
    mL, h = 2.5e5, 6.0
    tm = tank_modes(1.8, h, 30.0, liquid_mass_kg=mL, n_modes=4)
    total = tm.fixed_mass_kg + sum(m.mass_kg for m in tm.modes)
    assert total == pytest.approx(mL, rel=1e-13)
    moment = tm.fixed_mass_kg * tm.fixed_mass_height_m + sum(m.mass_kg * m.mass_height_m for m in tm.modes)
    assert moment / mL == pytest.approx(h / 2, rel=1e-13)
    assert 0.0 < tm.fixed_mass_kg < mL


def test_shallow_limit_mass_fractions_sum_to_one():
    # h/a -> 0: m_n/m_L -> 2/(eps_n^2 - 1), and sum_n 2/(eps_n^2 - 1) = 1 (the whole liquid sloshes).
    tm = tank_modes(1.0, 1e-6, 9.81, n_modes=200)
    assert sum(m.mass_fraction for m in tm.modes) == pytest.approx(1.0, abs=2e-3)
    assert tm.modes[0].mass_fraction == pytest.approx(2 / (tm.modes[0].epsilon ** 2 - 1), rel=1e-9)


@pytest.mark.parametrize(
    "kwargs, field",
    [
        (dict(radius_m=-1.0, fill_height_m=1.0, accel_m_s2=9.8), "radius_m"),
        (dict(radius_m=1.0, fill_height_m=0.0, accel_m_s2=9.8), "fill_height_m"),
        (dict(radius_m=1.0, fill_height_m=1.0, accel_m_s2=float("nan")), "accel_m_s2"),
        (dict(radius_m=1.0, fill_height_m=3.0, accel_m_s2=9.8, barrel_length_m=2.0), "fill_height_m"),
    ],
)
def test_invalid_tank_inputs_name_the_field(kwargs, field):
    with pytest.raises(InputError) as err:
        tank_modes(**kwargs)
    assert err.value.field == field
    assert isinstance(err.value, ValueError)


def test_smooth_wall_damping_eqs_28_29():
    nu, a, g = 1.0e-6, 0.1519, 9.80665
    d = smooth_wall_log_decrement(nu, a, g)
    assert d == pytest.approx(5.23 * math.sqrt(nu) * a**-0.75 * g**-0.25, rel=1e-14)
    z = smooth_wall_damping(nu, a, g)
    assert z == pytest.approx(1 / math.sqrt(1 + (2 * math.pi / d) ** 2), rel=1e-14)
    # Eq 29 is the exact linear-oscillator relation: exp(-2 pi zeta / sqrt(1 - zeta^2)) = exp(-delta).
    for zeta in (1e-3, 0.05, 0.3):
        delta = 2 * math.pi * zeta / math.sqrt(1 - zeta**2)
        assert damping_ratio_from_log_decrement(delta) == pytest.approx(zeta, rel=1e-12)
    # The paper's Hutton-tank value is 0.184 % (water, 5.98 in radius); water at 20 C gives
    # 0.193 %; 0.184 % corresponds to nu = 0.91e-6 m^2/s (water at about 24 C).
    assert 100 * z == pytest.approx(0.193, abs=0.002)
    assert 100 * smooth_wall_damping(0.909e-6, a, g) == pytest.approx(0.184, abs=0.001)


def test_ring_baffle_damping_miles():
    R, w, d, eta = 1.5, 0.15, 0.3, 0.05
    alpha = 2 * w / R - (w / R) ** 2
    expect = 2.83 * math.exp(-4.60 * d / R) * alpha**1.5 * math.sqrt(eta / R)
    assert ring_baffle_damping(R, w, d, eta) == pytest.approx(expect, rel=1e-14)
    # deeper baffle damps less
    assert ring_baffle_damping(R, w, 2 * d, eta) < ring_baffle_damping(R, w, d, eta)
    with pytest.raises(InputError, match="wave_amplitude_m"):
        ring_baffle_damping(R, w, d, 2 * d)


def test_cli_tank_json(capsys):
    rc = main(["tank", "--radius", "0.1519", "--fill-height", "0.3", "--accel", "9.80665",
               "--liquid-mass", "21.7", "--modes", "2", "--json"])
    assert rc == 0
    doc = json.loads(capsys.readouterr().out)
    assert len(doc["modes"]) == 2
    m = doc["modes"][0]
    for key in ("n", "epsilon", "omega_rad_s", "freq_hz", "mass_fraction", "l_m", "L_m", "pivot_m"):
        assert key in m
    assert m["freq_hz"] == pytest.approx(m["omega_rad_s"] / (2 * math.pi))
    assert doc["zeta_smooth_wall"] == pytest.approx(smooth_wall_damping(1e-6, 0.1519, 9.80665))
    assert doc["fixed_mass_kg"] + sum(x["mass_kg"] for x in doc["modes"]) == pytest.approx(21.7)


@pytest.mark.parametrize(
    "argv, flag",
    [
        (["--radius", "-1", "--fill-height", "1", "--accel", "9.8"], "--radius"),
        (["--radius", "1", "--fill-height", "0", "--accel", "9.8"], "--fill-height"),
        (["--radius", "1", "--fill-height", "1", "--accel", "-9.8"], "--accel"),
        (["--radius", "1", "--fill-height", "1", "--accel", "9.8", "--viscosity", "0"], "--viscosity"),
        (["--radius", "1", "--fill-height", "1", "--accel", "9.8", "--modes", "0"], "--modes"),
        (["--radius", "x", "--fill-height", "1", "--accel", "9.8"], "--radius"),
    ],
)
def test_cli_tank_bad_input_one_line_exit_2(argv, flag, capsys):
    rc = main(["tank", *argv])
    err = capsys.readouterr().err
    assert rc == 2
    assert flag in err
    assert err.count("\n") == 1 and "Traceback" not in err


def _potential_flow_mode_loads(a, h, eps):
    """Force and moment on the tank per unit modal acceleration of mode ``eps``, by quadrature.

    Linear potential flow in a flat-bottomed cylinder (radius a, depth h, bottom at x = 0):
    the mode's potential is ``c J1(k r) cos(theta) cosh(k x) / cosh(k h) * d(eta)/dt`` with
    k = eps / a, J1'(eps) = 0, and c the Fourier-Bessel coefficient of r (so that eta is the
    displacement of the spring mass relative to the tank). The pressure -rho dPhi/dt acts on
    the wall (lateral force, moment arm x) and on the bottom (moment from its antisymmetric
    part). Returned per rho (kg/m^3) and per m/s^2 of eta_ddot: (force, moment about the
    bottom centre), both by numerical quadrature, independent of the closed forms."""
    from scipy.integrate import quad
    from scipy.special import j1

    k = eps / a
    c = 2.0 * a / ((eps**2 - 1.0) * j1(eps))
    wall_f = quad(lambda x: math.cosh(k * x) / math.cosh(k * h), 0.0, h, epsabs=0, epsrel=1e-12, limit=200)[0]
    wall_m = quad(lambda x: x * math.cosh(k * x) / math.cosh(k * h), 0.0, h, epsabs=0, epsrel=1e-12, limit=200)[0]
    bottom_m = quad(lambda r: r * r * j1(k * r), 0.0, a, epsabs=0, epsrel=1e-12, limit=200)[0] / math.cosh(k * h)
    # int_0^2pi cos^2 = pi; wall element a dtheta dx, bottom element r dr dtheta, arm y = r cos
    force = math.pi * a * c * j1(eps) * wall_f
    moment = math.pi * (a * c * j1(eps) * wall_m + c * bottom_m)
    return force, moment


@pytest.mark.parametrize("h_over_a", [0.05, 0.3, 1.0, 2.0, 5.0])
def test_slosh_mass_depth_from_the_potential_flow_moment(h_over_a):
    """Decision record for Eq 4 (docs/models.md): the spring mass m_n at depth l below the
    surface, with the model's free-surface offset moment m g eta (= m L (eta_dd + u) through
    the mode's equation), gives the tank the moment m_n (h - l + L_n) per unit eta_dd. Matching
    the liquid's moment (quadrature above) fixes l = (2a/eps) tanh(eps h / 2a)
    (moment_matching_depth, = Dodge 2000), not Eq 4's (a/eps) tanh(eps h / a); the two agree
    in the shallow limit and differ by 2 in the deep one. The force fixes Eq 3's mass."""
    from delta_sim.slosh.modal import moment_matching_depth

    a = 1.7
    h = h_over_a * a
    tm = tank_modes(a, h, 9.80665, liquid_mass_kg=1.0, n_modes=3)
    rho = 1.0 / (math.pi * a * a * h)
    for m in tm.modes:
        force, moment = _potential_flow_mode_loads(a, h, m.epsilon)
        assert rho * force == pytest.approx(m.mass_kg, rel=1e-10)  # Eq 3 from the wall force
        depth = h + m.L_m - moment / force  # h - l + L = moment / m
        assert depth == pytest.approx(moment_matching_depth(a, h, m.epsilon), rel=1e-9, abs=1e-12)
        assert m.l_m == pytest.approx(depth, rel=1e-9, abs=1e-12)
    first = tm.modes[0]
    ratio = first.l_m / first.l_eq4_m  # 1 when shallow, 2 when deep
    if h_over_a <= 0.05:
        assert ratio == pytest.approx(1.0, abs=0.01)
    if h_over_a >= 5.0:
        assert ratio == pytest.approx(2.0, rel=1e-3)  # tanh(eps h / 2a) -> 1 slower


def test_fixed_mass_at_the_liquid_centre_is_what_the_potential_flow_moment_requires():
    """The rigid part of the liquid's moment (uniform acceleration u of the tank: wall
    -m_L u h/2 and bottom -rho pi a^4 u / 4) equals the model's, fixed mass at m_0 x_0 plus
    spring masses at (h - l + L) each, exactly when m_0 x_0 + sum m_n (h - l) = m_L h / 2 (our
    placement, for any l): the difference is sum m_n L_n = m_L a^2 / (4 h), i.e. the Bessel
    identity sum 1 / (eps^2 (eps^2 - 1)) = 1/8, checked here with 400 roots."""
    from scipy.special import jnp_zeros

    e = jnp_zeros(1, 400)
    assert float(np.sum(1.0 / (e**2 * (e**2 - 1.0)))) == pytest.approx(0.125, abs=2e-6)
    a, h = 1.7, 3.4
    tm = tank_modes(a, h, 9.80665, liquid_mass_kg=1.0, n_modes=400)
    assert sum(m.mass_kg * m.L_m for m in tm.modes) == pytest.approx(a * a / (4 * h), rel=1e-5)
