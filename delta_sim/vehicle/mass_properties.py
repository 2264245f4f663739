"""Mass properties that follow the propellant: tank fill, slosh parameters, rigid body.

Each tank is an upright flat-bottomed cylinder on the body axis. From the liquid mass m_L
the fill height is ``h = m_L / (rho pi a^2)``; the first antisymmetric mode then has
(paper Eqs 1 and 3, with Eq 28-29 for a smooth wall)::

    omega^2 = (gbar / a) eps1 tanh(eps1 h / a)                      (Eq 1)
    m_s     = 2 m_L tanh(eps1 h / a) / ((eps1 h / a)(eps1^2 - 1))   (Eq 3)
    l_s     = (2 a / eps1) tanh(eps1 h / (2 a))                      (replaces Eq 4)

(l_s from the liquid's moment in potential flow; Eq 4 as printed is wrong by up to 2x:
docs/models.md)

and the slosh mass rests at ``h - l_s`` above the bottom. ``frequency_scale`` multiplies
omega and ``mass_scale`` multiplies m_s (Monte Carlo dispersions, m_s capped at m_L). The
non-sloshing liquid ``m_0 = m_L - m_s`` is part of the rigid body, placed so that the
liquid's centre of mass stays at ``h / 2`` (as :func:`delta_sim.slosh.modal.tank_modes`);
its pitch/yaw inertia about its own centre is that of a solid cylinder of height h
(``m_0 (3 a^2 + h^2) / 12``) and its roll inertia is zero (an inviscid, irrotational
liquid in an axisymmetric tank is not spun up by the tank's roll). docs/vehicle.md
discusses these choices.

The compiled functions here are the ones the 6-DoF right-hand side calls, so the Python
helpers at the bottom (used by autopilot design and tests) give exactly the flight values.
"""

from __future__ import annotations

import math

import numpy as np

from delta_sim._jit import kernel
from delta_sim.kernel_interface import (
    ST_CM_H, ST_DAMP_FACTOR, ST_FILL, ST_INERTIA_PER_KG, ST_LENGTH, ST_MASS_H, ST_MASS_VOL,
    ST_SURFACE_R, ST_VOLUME,
)
from delta_sim.slosh.damping import SMOOTH_WALL_COEFF
from delta_sim.slosh.modal import EPSILON_1
from delta_sim.vehicle.propulsion import table_bracket_from

#: (eps1^2 - 1), Eq 3's denominator factor
_EPS2M1 = EPSILON_1 * EPSILON_1 - 1.0
#: constants of tank_fill_rates (multiplications instead of divisions)
_TWO_OVER_EPS2M1 = 2.0 / _EPS2M1
_ONE_12TH = 1.0 / 12.0
_ONE_6TH = 1.0 / 6.0
#: fill heights below this fraction of the radius are floored (an empty tank, avoids 0/0)
H_MIN_REL = 1.0e-4
#: smallest axial acceleration used in Eqs 1 and 28, m/s^2 (Eq 1 degenerates at 0 g)
GBAR_MIN = 1.0e-3


@kernel
def tank_fill(radius_m, bottom_x_m, density_kg_m3, liquid_kg, mass_scale, sloshing):
    """Fill and mode-1 mechanical analog of one tank (Eqs 3-4).

    Returns ``(h_m, m_s_kg, x_s_m, m_0_kg, x_0_m, i0_pitch_kg_m2, tanh_term)``: fill height,
    slosh mass, station of the slosh mass at rest, fixed liquid mass, its station, its pitch
    inertia about its own centre of mass, and ``tanh(eps1 h / a)`` (reused by Eq 1).
    ``sloshing`` False puts all the liquid in the rigid body.
    """
    a = radius_m
    m = max(liquid_kg, 0.0)
    h = max(m / (density_kg_m3 * math.pi * a * a), H_MIN_REL * a)
    x = EPSILON_1 * h / a
    th = math.tanh(x)
    if sloshing:
        ms = min(mass_scale * 2.0 * m * th / (x * _EPS2M1), m)  # Eq 3
    else:
        ms = 0.0
    # the slosh mass rests l_s = (2a/eps1) tanh(eps1 h / 2a) below the surface (the depth
    # that reproduces the liquid's moment; slosh.modal.moment_matching_depth, docs/models.md)
    hs = h - 2.0 * a / EPSILON_1 * math.tanh(0.5 * x)
    m0 = m - ms
    # m0 x0 + ms hs = m h / 2 (the liquid's centre of mass stays at mid-height)
    if m0 > 0.0:
        h0 = (0.5 * m * h - ms * hs) / m0
    else:
        h0 = 0.5 * h
    i0 = m0 * (3.0 * a * a + h * h) / 12.0
    return h, ms, bottom_x_m + hs, m0, bottom_x_m + h0, i0, th


@kernel(inline=True)
def tank_fill_shaped(table, n_rows, bottom_x_m, density_kg_m3, liquid_kg, mass_scale, sloshing):
    """Fill and mode-1 mechanical analog of a shaped tank from its modal table.

    ``table[:n_rows]``: rows of :data:`delta_sim.kernel_interface.SHAPE_TABLE` (increasing
    volume; built by :mod:`delta_sim.vehicle.tank_tables` from the potential-flow solution),
    interpolated linearly in the liquid volume ``liquid_kg / density`` and held at the end
    rows outside the table. Returns ``(h_m, m_s_kg, x_s_m, m_0_kg, x_0_m, i0_pitch_kg_m2,
    pendulum_length_m, surface_radius_m, damping_factor)`` in the order and meaning of
    :func:`tank_fill` (stations measured from ``bottom_x_m``, the tank's lowest point), with the
    pendulum length ``L`` (omega = sqrt(gbar / L) replaces Eq 1), the free-surface radius and
    the smooth-wall damping factor in place of Eq 1's tanh term. ``mass_scale`` multiplies the
    slosh mass (capped at the liquid mass) and the fixed mass takes the rest, at the height
    that keeps the liquid's centre of mass, as :func:`tank_fill` does. Above the last row the
    end row is held; below the first (a drained tank's residual) the slosh mass is scaled with
    the liquid volume.
    """
    m, v, lo, hi, w = shaped_bracket(table, n_rows, density_kg_m3, liquid_kg, -1)
    return shaped_fill_at(table, lo, hi, w, m, v, bottom_x_m, density_kg_m3, mass_scale, sloshing)


@kernel(inline=True)
def shaped_bracket(table, n_rows, density_kg_m3, liquid_kg, guess):
    """``(m, v, lo, hi, w)``: the liquid mass floored at 0, its volume and the table segment
    and weight it lies at, tried first at the segment ``guess`` (the RHS: the previous fill's;
    -1 for none; :func:`delta_sim.vehicle.propulsion.table_bracket_from`); shared by
    :func:`shaped_fill_at` and :func:`shaped_rates_at` (the RHS brackets each tank once per
    fill)."""
    m = max(liquid_kg, 0.0)
    v = m / density_kg_m3
    lo, hi, w = table_bracket_from(v, table, n_rows, guess)  # ST_VOLUME is the table's first column
    return m, v, lo, hi, w


@kernel(inline=True)
def shaped_fill_at(table, lo, hi, w, m, v, bottom_x_m, density_kg_m3, mass_scale, sloshing):
    """:func:`tank_fill_shaped` from :func:`shaped_bracket`'s results."""
    a = table[lo]
    b = table[hi]
    h = a[ST_FILL] + w * (b[ST_FILL] - a[ST_FILL])
    mv = a[ST_MASS_VOL] + w * (b[ST_MASS_VOL] - a[ST_MASS_VOL])
    hs = a[ST_MASS_H] + w * (b[ST_MASS_H] - a[ST_MASS_H])
    ln = a[ST_LENGTH] + w * (b[ST_LENGTH] - a[ST_LENGTH])
    hc = a[ST_CM_H] + w * (b[ST_CM_H] - a[ST_CM_H])
    ipk = a[ST_INERTIA_PER_KG] + w * (b[ST_INERTIA_PER_KG] - a[ST_INERTIA_PER_KG])
    sr = a[ST_SURFACE_R] + w * (b[ST_SURFACE_R] - a[ST_SURFACE_R])
    df = a[ST_DAMP_FACTOR] + w * (b[ST_DAMP_FACTOR] - a[ST_DAMP_FACTOR])
    # below the first row the tabulated slosh volume is scaled with the liquid (held fraction)
    if v < table[0, ST_VOLUME]:
        mv *= v / table[0, ST_VOLUME]
    ms = min(mass_scale * mv * density_kg_m3, m) if sloshing else 0.0
    m0 = m - ms
    # the fixed mass keeps the liquid's centre of mass hc (whatever mass_scale does)
    if m0 > 0.0:
        h0 = (m * hc - ms * hs) / m0
    else:
        h0 = hc
    return h, ms, bottom_x_m + hs, m0, bottom_x_m + h0, m0 * ipk, ln, sr, df


@kernel
def tank_fill_rates(radius_m, density_kg_m3, liquid_kg, mass_scale, sloshing, h, ms, hs, m0, h0, th):
    """Rates of :func:`tank_fill` with the liquid mass m_L, from its results (fill height h,
    slosh mass ``ms`` at height ``hs`` and fixed mass ``m0`` at height ``h0`` above the bottom,
    the tanh term ``th``): ``(dm_0, ds_0, dj_0, ds_L, d2s_L)``, the derivatives per kg of liquid
    of the fixed mass, its first moment ``m_0 h_0`` and its pitch second moment
    ``i_0 + m_0 h_0^2`` about the tank bottom, and the first and second derivatives of the whole
    liquid's first moment ``s_L = m_0 h_0 + m_s h_s`` (``m_L h / 2`` whatever the slosh split,
    so ``ds_L`` is the free surface's height, where draining removes liquid; ``m_L h_s`` when
    the slosh mass is capped at the liquid). For the variable-mass terms
    (docs/vehicle_variable_mass.md); tests/test_variable_mass_flight.py checks them against
    central differences of :func:`tank_fill`. Uses ``tanh(x/2) = th / (1 + sqrt(1 - th^2))``.
    """
    a = radius_m
    dml = 1.0 if liquid_kg > 0.0 else 0.0
    m = max(liquid_kg, 0.0)
    inv_area = 1.0 / (density_kg_m3 * math.pi * a * a)  # (few divisions: this runs per fill)
    dh = dml * inv_area if m * inv_area > H_MIN_REL * a else 0.0
    k = EPSILON_1 / a
    x = k * h
    dx = k * dh
    ix = 1.0 / x
    dth = (1.0 - th * th) * dx
    if sloshing and ms < m:  # Eq 3, m_s = 2 k m th / (x (eps1^2 - 1))
        dms = mass_scale * _TWO_OVER_EPS2M1 * ix * (dml * th + m * (dth - th * dx * ix))
    elif sloshing:  # capped at the liquid mass
        dms = dml
    else:
        dms = 0.0
    t2 = th / (1.0 + math.sqrt(max(1.0 - th * th, 0.0)))
    dhs = dh * t2 * t2  # hs = h - (2a/eps1) tanh(x/2), dx = eps1 dh / a
    dm0 = dml - dms
    if m0 > 0.0:  # the fixed mass keeps the liquid's centre at h / 2: s_L = m h / 2
        dsl = 0.5 * (dml * h + m * dh)
        d2sl = dml * dh
    else:  # slosh mass capped at the liquid: s_L = m hs, d^2 hs/dm^2 = dh t2 (1 - t2^2) dx
        dsl = dms * hs + ms * dhs
        d2sl = 2.0 * dms * dhs + ms * dh * t2 * (1.0 - t2 * t2) * dx
    ds0 = dsl - dms * hs - ms * dhs if m0 > 0.0 else dm0 * h0
    di0 = dm0 * (3.0 * a * a + h * h) * _ONE_12TH + m0 * h * dh * _ONE_6TH
    dj0 = di0 + (2.0 * h0 * ds0 - h0 * h0 * dm0 if m0 > 0.0 else h0 * h0 * dm0)
    return dm0, ds0, dj0, dsl, d2sl


@kernel(inline=True)
def tank_fill_shaped_rates(table, n_rows, density_kg_m3, liquid_kg, mass_scale, sloshing, ms, hs, m0, h0):
    """:func:`tank_fill_rates` of :func:`tank_fill_shaped`: the same five derivatives, from
    the slopes of the table segment the liquid volume lies in (the exact derivatives of the
    linear interpolation; zero where the end rows are held, the first row's slosh volume
    scaled with the liquid below it) and the fill's results (heights above the lowest point).
    The liquid's first moment is ``m_L h_c(v)``."""
    m, v, lo, hi, w = shaped_bracket(table, n_rows, density_kg_m3, liquid_kg, -1)
    return shaped_rates_at(table, lo, hi, w, m, v, liquid_kg, density_kg_m3, mass_scale, sloshing, ms, hs, m0, h0)


@kernel(inline=True)
def shaped_rates_at(table, lo, hi, w, m, v, liquid_kg, density_kg_m3, mass_scale, sloshing, ms, hs, m0, h0):
    """:func:`tank_fill_shaped_rates` from :func:`shaped_bracket`'s results."""
    dml = 1.0 if liquid_kg > 0.0 else 0.0
    dv = dml / density_kg_m3
    a = table[lo]
    b = table[hi]
    hc = a[ST_CM_H] + w * (b[ST_CM_H] - a[ST_CM_H])
    ipk = a[ST_INERTIA_PER_KG] + w * (b[ST_INERTIA_PER_KG] - a[ST_INERTIA_PER_KG])
    if hi != lo:
        iv = 1.0 / (b[ST_VOLUME] - a[ST_VOLUME])
        s_mv = (b[ST_MASS_VOL] - a[ST_MASS_VOL]) * iv
        s_hs = (b[ST_MASS_H] - a[ST_MASS_H]) * iv
        s_hc = (b[ST_CM_H] - a[ST_CM_H]) * iv
        s_ipk = (b[ST_INERTIA_PER_KG] - a[ST_INERTIA_PER_KG]) * iv
    else:
        s_mv = table[0, ST_MASS_VOL] / table[0, ST_VOLUME] if v < table[0, ST_VOLUME] else 0.0
        s_hs = 0.0
        s_hc = 0.0
        s_ipk = 0.0
    if sloshing and ms < m:
        dms = mass_scale * density_kg_m3 * s_mv * dv
    elif sloshing:
        dms = dml
    else:
        dms = 0.0
    dhs = s_hs * dv
    dm0 = dml - dms
    if m0 > 0.0:  # the fixed mass keeps the liquid's centre: s_L = m h_c(v)
        dsl = dml * hc + m * s_hc * dv
        d2sl = 2.0 * dml * s_hc * dv
    else:  # slosh mass capped at the liquid: s_L = m h_s(v)
        dsl = dms * hs + ms * dhs
        d2sl = 2.0 * dms * dhs
    ds0 = dsl - dms * hs - ms * dhs if m0 > 0.0 else dm0 * h0
    di0 = dm0 * ipk + m0 * s_ipk * dv
    dj0 = di0 + (2.0 * h0 * ds0 - h0 * h0 * dm0 if m0 > 0.0 else h0 * h0 * dm0)
    return dm0, ds0, dj0, dsl, d2sl


@kernel
def slosh_frequency(radius_m, tanh_term, gbar_m_s2, frequency_scale):
    """Eq 1 for the first mode, rad/s, times ``frequency_scale``; gbar floored at GBAR_MIN."""
    g = max(gbar_m_s2, GBAR_MIN)
    return frequency_scale * math.sqrt(g / radius_m * EPSILON_1 * tanh_term)


def smooth_wall_coefficient(viscosity_m2_s: float, radius_m: float) -> float:
    """The acceleration-independent factor of Eq 28, ``5.23 nu^(1/2) a^(-3/4)`` (SI)."""
    return SMOOTH_WALL_COEFF * math.sqrt(viscosity_m2_s) * radius_m ** -0.75


@kernel
def smooth_wall_zeta(viscosity_m2_s, radius_m, gbar_m_s2):
    """Eqs 28-29: smooth-wall damping ratio of the first mode (gbar floored at GBAR_MIN):
    ``delta = 5.23 nu^(1/2) a^(-3/4) g^(-1/4)``, ``zeta = [1 + (2 pi / delta)^2]^(-1/2)``."""
    g = max(gbar_m_s2, GBAR_MIN)
    d = SMOOTH_WALL_COEFF * math.sqrt(viscosity_m2_s) * radius_m ** -0.75 / math.sqrt(math.sqrt(g))
    r = 2.0 * math.pi / d
    return 1.0 / math.sqrt(1.0 + r * r)


@kernel
def smooth_wall_zeta_fast(two_pi_over_coefficient, gbar_sqrt):
    """:func:`smooth_wall_zeta` from precomputed pieces (the hot loop shares ``g^(1/2)``
    between tanks): ``(2 pi / delta)^2 = (2 pi / coefficient)^2 g^(1/2)`` with ``coefficient`` =
    :func:`smooth_wall_coefficient`, then Eq 29. The caller floors g at GBAR_MIN. (The square
    of ``g^(1/4)`` rather than ``g^(1/4)`` itself: one square root fewer on the flight's chain
    of dependent operations, docs/vehicle.md section 8.)"""
    c = two_pi_over_coefficient
    return 1.0 / math.sqrt(1.0 + c * c * gbar_sqrt)


def tank_fill_py(radius_m: float, bottom_x_m: float, density_kg_m3: float, liquid_kg: float,
                 mass_scale: float = 1.0, sloshing: bool = True) -> dict:
    """:func:`tank_fill` as a dict with named, unit-suffixed entries (Python helper)."""
    h, ms, xs, m0, x0, i0, th = tank_fill(float(radius_m), float(bottom_x_m), float(density_kg_m3),
                                          float(liquid_kg), float(mass_scale), bool(sloshing))
    return {"fill_height_m": h, "slosh_mass_kg": ms, "slosh_x_m": xs, "fixed_mass_kg": m0,
            "fixed_x_m": x0, "fixed_inertia_pitch_kg_m2": i0, "tanh_eps_h_a": th}


def rigid_body_py(struct_mass_kg, struct_cg_x_m, struct_ixx, struct_iyy, tanks_fill):
    """Rigid body (structure + fixed liquid of every tank) from :func:`tank_fill_py` dicts.

    Returns ``(mass_kg, cg_x_m, ixx_kg_m2, iyy_kg_m2)`` about the rigid centre of mass.
    """
    m = struct_mass_kg + sum(t["fixed_mass_kg"] for t in tanks_fill)
    x = (struct_mass_kg * struct_cg_x_m + sum(t["fixed_mass_kg"] * t["fixed_x_m"] for t in tanks_fill)) / m
    iyy = struct_iyy + struct_mass_kg * (struct_cg_x_m - x) ** 2
    for t in tanks_fill:
        iyy += t["fixed_inertia_pitch_kg_m2"] + t["fixed_mass_kg"] * (t["fixed_x_m"] - x) ** 2
    return m, x, float(struct_ixx), iyy


def combine_lumps(lumps) -> tuple[float, float, float, float]:
    """Combine rigid lumps ``(mass, cg_x, ixx, iyy)`` (parallel-axis theorem along x)."""
    m = sum(l[0] for l in lumps)
    x = sum(l[0] * l[1] for l in lumps) / m
    ixx = sum(l[2] for l in lumps)
    iyy = sum(l[3] + l[0] * (l[1] - x) ** 2 for l in lumps)
    return m, x, ixx, iyy


__all__ = ["tank_fill", "tank_fill_shaped", "tank_fill_rates", "tank_fill_shaped_rates", "shaped_bracket",
           "shaped_fill_at", "shaped_rates_at", "slosh_frequency", "smooth_wall_zeta", "smooth_wall_zeta_fast", "smooth_wall_coefficient", "tank_fill_py", "rigid_body_py",
           "combine_lumps", "GBAR_MIN", "H_MIN_REL", "np"]
