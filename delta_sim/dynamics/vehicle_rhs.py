"""Right-hand side of the coupled 6-DoF boost vehicle with loosely coupled slosh tanks.

One compiled function, :func:`vehicle_rhs`, of one vehicle's state (layout:
:mod:`delta_sim.kernel_interface`) and parameter arrays (:mod:`delta_sim.vehicle.arrays`).

Bodies
------
* The **rigid body**: structure (dry first stage + upper lump) plus every tank's
  non-sloshing liquid ``m_0`` (paper Sec 2: "the portion of the equivalent liquid mass that
  is not in motion is lumped into the rigid-body mass"). Its centre of mass is the reference
  point; mass, c.m. and inertia follow the propellant (:mod:`delta_sim.vehicle.mass_properties`).
* One **slosh mass** ``m_s`` per tank (Eq 3), a particle at ``rho = (x_s + x(delta) - x_cg,
  y, z)`` from the rigid c.m. (``x(delta)`` the rise along the Bauer paraboloid or the
  spherical pendulum's sphere, :func:`delta_sim.slosh.models.slosh_axial`).

Coupling (Eq 21 and the tank force)
-----------------------------------
With ``a_b`` the rigid body's non-gravitational (specific-force) acceleration and ``wd``
its angular acceleration, the slosh particle's inertial acceleration is
``A_s = A_cm + wd x rho + w x (w x rho) + 2 w x rho_dot + rho_ddot``. Its equation of motion
``m_s A_s = m_s g - F`` (F: the force the particle exerts on the tank) gives

    F = m_s (g_app - rho_ddot),   g_app = -a_b - wd x rho - w x (w x rho) - 2 w x rho_dot

which is the lead's kernel rule ``F = m (g_app - a_rel)``; Eq 21's ``u`` is the lateral part
of ``g_app``: ``u = {-a_b + rho x wd + w x (rho x w) - 2 w x rho_dot}_{2,3}`` (the paper's
signs, since ``rho x wd = -wd x rho`` and ``w x (rho x w) = -w x (w x rho)``). ``rho_dot``
includes the axial rate ``x_dot`` of the paraboloid rise. The axial component uses the
*true* ``g_app,x`` (not the model's ``-gbar``): then the internal forces are exactly
equal and opposite, and the linear and angular momentum of vehicle + slosh masses are
conserved for every model (tests/test_coupling_conservation.py). The model parameter
``gbar`` (Eqs 1, 16, 28) is the quasi-steady axial acceleration ``F_ext,x / m_total``
(the paper's "quasi-steady axial acceleration", text after Eq 7).

Algebraic loop: exact coupled mass matrix
-----------------------------------------
Every kernel is affine in u: ``delta_ddot = a0 + N u`` (N = the inverse paraboloid metric,
Sherman-Morrison, identity for the linear models) and ``x_ddot = x0 + c . delta_ddot``. a0
and x0 come from the kernels at u = 0, N and c in closed form (:func:`affine_coefficients`,
checked against probing the kernels with unit inputs), so
``F_k = m_k (S_k g_app - r0_k)`` with ``S = I - R`` (R maps g_app to rho_ddot). Inserting in

    m_r a_b = F_ext + sum F_k,      I wd = M_ext - w x I w + sum rho_k x F_k

gives a 6 x 6 linear system in (a_b, wd), solved by its 3 x 3 blocks (:func:`solve6_coupled`,
which skips the structurally zero a10, a20, a30) in every RHS evaluation. No lag, no
iteration; the residual is round-off (tests/test_coupling_conservation.py). For the linear
models ``S = diag(1, 0, 0)``: the lateral tank force ``m (w^2 delta + 2 zeta w delta_dot)``
does not depend on the body's acceleration, and the slosh mass is carried rigidly along x.

Variable-mass terms (docs/vehicle_variable_mass.md, switch ``dynamics.variable_mass``,
``P_VARIABLE_MASS``; default on)
----------------------------------------------------------------------------------------
With the switch on, ``vel`` is the velocity of the structure's point at the rigid c.m. (V of
VM1) and the c.m. moves through the structure at ``cdot`` along body x:

* ``dR/dt = V + C cdot`` (VM2);
* the rigid body's force gains the jet's and the feed flow's Coriolis forces
  ``-mdot w x rho_e - mdot w x (rho_e - rho_p)`` (VM1, VM5) and ``-qdot``, the rate of the
  internal flow's momentum ``q = sum_k mdot_k (x_e - x_p,k)`` (throttle changes, falling
  surfaces); its moment gains the jet damping ``-mdot [rho_e x (w x rho_e) + J_e w]`` (VM4),
  the inertia loss ``-I_dot w`` (VM3) and the feed flow's moment (VM6, zero here: every
  station lies on the axis);
* each slosh mass's forcing gains ``+ w x cdot`` (``a_b`` is the rate of V; the structure
  point at the c.m. accelerates at ``a_b - w x cdot``).

``rho_e``: the exit (the gimbal station, a disc of the nozzle exit area) from the rigid c.m.;
``x_p,k``: where tank k's liquid is removed (the derivative of the liquid's first moment
with its mass: the free surface of a flat cylinder); ``cdot``, ``I_dot``: the rigid body's,
from the derivatives of the fill functions (:func:`tank_fill_rates`,
:func:`tank_fill_shaped_rates`, checked against differences of the fills). The formulas
are the kernels of :mod:`delta_sim.dynamics.variable_mass` (one copy). With the switch off
none of this is evaluated and the flight is bit for bit the one before these terms
(tests/test_variable_mass_flight.py).

Not modelled (docs/vehicle.md): the variable-mass effects of the slosh masses themselves
(their mass and rest station follow the fill; the exchange with the fixed liquid carries no
momentum), gravity gradient across the vehicle, elasticity.
"""

from __future__ import annotations

import math

import numpy as np

from delta_sim._jit import kernel
from delta_sim.dynamics.kinematics import quat_derivative, quat_to_dcm
from delta_sim.dynamics.variable_mass import on_axis_terms
from delta_sim.environment.atmosphere import us76
from delta_sim.environment.earth import WGS84_A, WGS84_F
from delta_sim.environment.gravity import gravity_j2
from delta_sim.kernel_interface import (
    CP_A, CP_AB, CP_BAD, CP_BSUM, CP_CDX, CP_DCM, CP_G, CP_MDOT, CP_SIZE, CP_VMASS, CP_W, CP_WD, CP_XCG,
    CT_A0, CT_ACC, CT_ALPHA, CT_BLOCK, CT_C, CT_G0, CT_GAPP, CT_GBAR, CT_MS, CT_N, CT_OMEGA, CT_RADIUS,
    CT_RHO, CT_X0, CT_XS, CT_Y, CT_YD, CT_Z, CT_ZD, CT_ZR, CT_ZT, DG_AERO_FX, DG_AERO_FY, DG_AERO_FZ,
    DG_AERO_L, DG_AERO_M, DG_AERO_N, DG_AIRSPEED, DG_ALPHA, DG_ALT, DG_BAD_TANK, DG_BETA, DG_CA, DG_CLAT,
    DG_CNA, DG_GBAR, DG_IXX, DG_IYY, DG_IZZ, DG_MACH, DG_MASS, DG_MDOT, DG_PRES, DG_QBAR, DG_RHO,
    DG_RIGID_MASS, DG_SLAT, DG_SOS, DG_SPEED_INERTIAL, DG_SPEED_REL, DG_TANK0, DG_TEMP, DG_THRUST, DG_XCG,
    DG_XCP, DT_BLOCK, DT_FX, DT_FY, DT_FZ, DT_H, DT_IN_BARREL, DT_MASS, DT_OMEGA, DT_SURFACE_R, DT_UY,
    DT_UZ, DT_XS, DT_ZR, DT_ZT, D_CMD_PITCH, D_CMD_ROLL, D_CMD_YAW, GIMBAL_PITCH, GIMBAL_YAW, LANES, POS,
    P_ACT_BW, P_AERO, P_A_EXIT, P_B_REF, P_CD, P_CLP, P_CLR, P_CMQ, P_CNP, P_CNR, P_DAMP_WRT_AIR,
    P_EARTH_RATE, P_GIMBAL_LIM, P_GIMBAL_RATE, P_GM, P_GRAVITY, P_ISP_G0, P_IXX_S, P_IXY_S, P_IYY_S,
    P_IYZ_S, P_IZX_S, P_IZZ_S, P_J2, P_L_REF, P_M_S, P_N_AERO, P_N_TANKS, P_N_THR, P_N_WIND, P_RE,
    P_ROLL_BW, P_ROLL_LIM, P_S_REF, P_THRUST, P_T_VAC, P_VARIABLE_MASS, P_V_FLOOR, P_X_GIMBAL, P_X_S,
    QUAT, RATE, ROLL_TORQUE, TANK0, TANK_BLOCK, TP_ALPHA, TP_BARREL_HI, TP_BARREL_LO, TP_BOTTOM_X,
    TP_DENSITY, TP_FLOW_FRAC, TP_FSCALE, TP_GBAR_FIX, TP_MSCALE, TP_N_ROWS, TP_OMEGA_FIX, TP_RADIUS,
    TP_SHAPED, TP_SW_COEF, TP_ZETA_R, TP_ZETA_T, T_MASS, T_Y, T_YD, T_Z, T_ZD, VEL, WM_AERO_SEG, WM_BLOCK,
    WM_CDX, WM_IDOT, WM_IYY, WM_IZZ, WM_LP, WM_MDDOT, WM_MR, WM_MS, WM_MX, WM_QDOT, WM_T, WM_THROTTLE,
    WM_TVALID, WM_VALID, WM_WIND_SEG, WM_XCG, WT_BLOCK, WT_D2SL, WT_DAMPF, WT_DJ0, WT_DM0, WT_DS0, WT_DSL,
    WT_GBAR, WT_H, WT_I0, WT_IN_BARREL, WT_LENGTH, WT_M0, WT_MKEY, WT_MS, WT_OMEGA, WT_SEG, WT_SURF_R,
    WT_TH, WT_X0POS, WT_XS, WT_ZR, WT_ZT, W_TANK0, coupling_size, diag_size, ws_size,
)
from delta_sim.slosh.models import (BAUER, BAUER_EQ20, PENDULUM, SPHERICAL, bauer_shared, slosh_accel_with,
                                    slosh_axial_with, sphere_s2)
from delta_sim.vehicle.aero import aero_coefficients_from
from delta_sim.vehicle.mass_properties import (
    GBAR_MIN, shaped_bracket, shaped_fill_at, shaped_rates_at, slosh_frequency, smooth_wall_zeta_fast,
    tank_fill, tank_fill_rates,
)
from delta_sim.vehicle.propulsion import table_interp, table_interp2_from, table_slope, thrust_and_flow

#: slosh model id meaning "no slosh": all liquid is part of the rigid body
MODEL_NONE = -1

__all__ = ["vehicle_rhs", "vehicle_rhs_full", "vehicle_rhs_lanes", "diag_size", "ws_size", "coupling_size",
           "MODEL_NONE", "RHS_FULL", "RHS_STAGE"]

#: ``mode`` of :func:`vehicle_rhs`: derivatives and every diagnostic (recorded samples, and the
#: default), or derivatives only (the RK4 stages: the DG_* and per-tank DT_* entries are left
#: alone, except DG_BAD_TANK)
RHS_FULL = 1
RHS_STAGE = 0


#: reciprocals of the Taylor denominators of :func:`sin_cos` (a multiplication instead of a
#: division: the 26 divisions were ~10 % of the RHS's samples; both forms are within 1 ulp
#: of libm)
_RS6, _RS20, _RS42, _RS72, _RS110, _RS156 = (1.0 / 6.0, 1.0 / 20.0, 1.0 / 42.0, 1.0 / 72.0,
                                             1.0 / 110.0, 1.0 / 156.0)
_RC12, _RC30, _RC56, _RC90, _RC132, _RC182 = (1.0 / 12.0, 1.0 / 30.0, 1.0 / 56.0, 1.0 / 90.0,
                                              1.0 / 132.0, 1.0 / 182.0)


@kernel
def sin_cos(x):
    """(sin x, cos x) to double precision; Taylor polynomials for |x| < 0.25 rad (gimbal
    angles: the remainders x^15/15! and x^16/16! are below 1e-21), libm beyond. The libm pair
    was 18 % of the RHS (numba calls sin and cos separately). Within 1 ulp of libm sin/cos
    (checked on 2e5 random angles in [-0.25, 0.25])."""
    if abs(x) < 0.25:
        x2 = x * x
        s = x * (1.0 - x2 * _RS6 * (1.0 - x2 * _RS20 * (1.0 - x2 * _RS42 * (1.0 - x2 * _RS72 * (
            1.0 - x2 * _RS110 * (1.0 - x2 * _RS156))))))
        c = 1.0 - x2 * 0.5 * (1.0 - x2 * _RC12 * (1.0 - x2 * _RC30 * (1.0 - x2 * _RC56 * (
            1.0 - x2 * _RC90 * (1.0 - x2 * _RC132 * (1.0 - x2 * _RC182))))))
        return s, c
    return math.sin(x), math.cos(x)


#: the Taylor coefficients (-1)^k / (2k + 1), k = 1..12, of :func:`atan2_fast`
_AT3, _AT5, _AT7, _AT9, _AT11, _AT13, _AT15, _AT17, _AT19, _AT21, _AT23, _AT25 = (
    -1.0 / 3.0, 1.0 / 5.0, -1.0 / 7.0, 1.0 / 9.0, -1.0 / 11.0, 1.0 / 13.0, -1.0 / 15.0,
    1.0 / 17.0, -1.0 / 19.0, 1.0 / 21.0, -1.0 / 23.0, 1.0 / 25.0)


@kernel
def atan2_fast(y, x):
    """``atan2(y, x)`` to double precision; the Taylor series of ``atan(y / x)`` where
    ``0 < |y| <= x / 4`` (the angles of attack and sideslip of powered flight: the first term
    left out, ``(y/x)^27 / 27``, is below 1e-17 of the sum), libm elsewhere (also for y = +-0,
    whose sign libm keeps, and x = inf). libm's atan2 was ~6 % of a booster flight's
    instructions (two calls per RHS evaluation, ~140 instructions each); this is ~20. Within
    1 ulp of libm on random angles (tests/test_vehicle_physics.py)."""
    if 0.0 < x < math.inf and 0.0 < abs(y) <= 0.25 * x:
        t = y / x
        t2 = t * t
        p = _AT23 + t2 * _AT25
        p = _AT21 + t2 * p
        p = _AT19 + t2 * p
        p = _AT17 + t2 * p
        p = _AT15 + t2 * p
        p = _AT13 + t2 * p
        p = _AT11 + t2 * p
        p = _AT9 + t2 * p
        p = _AT7 + t2 * p
        p = _AT5 + t2 * p
        p = _AT3 + t2 * p
        return t + t * (t2 * p)
    return math.atan2(y, x)


@kernel
def affine_coefficients(model, y, z, omega, gbar):
    """``(N11, N12, N21, N22, c_y, c_z)``: how the kernels respond to u and to delta_ddot.

    :func:`slosh_accel` is ``a0 + N u`` and :func:`slosh_axial`'s acceleration is
    ``x0 + c . delta_ddot``, with (docs/models.md, Sherman-Morrison on the metric
    ``I + c_m delta delta^T``)::

        linear models:  N = I,                               c = 0
        Bauer:          N = I - k^2 delta delta^T/(1 + k^2 r^2), c = k delta,  k = omega^2/gbar
        spherical:      N = I - delta delta^T / L^2,          c = delta / sqrt(L^2 - r^2)

    (spherical: c_m = 1/(L^2 - r^2), so c_m / (1 + c_m r^2) = 1/L^2). Closed forms instead of
    probing the kernels with unit inputs (tests/test_coupling_conservation.py checks that they
    agree to round-off with ``slosh_accel(u = e_y) - slosh_accel(u = 0)`` etc.).
    """
    kb, cb = bauer_shared(model, y, z, omega, gbar)
    return affine_coefficients_with(model, y, z, omega, gbar, kb, cb)


@kernel
def affine_coefficients_with(model, y, z, omega, gbar, kb, cb):
    """:func:`affine_coefficients` given :func:`delta_sim.slosh.models.bauer_shared`'s ``(kb, cb)``."""
    if model == BAUER_EQ20 or model == BAUER:
        return 1.0 - cb * y * y, -cb * y * z, -cb * y * z, 1.0 - cb * z * z, kb * y, kb * z
    if model == SPHERICAL:
        L = gbar / (omega * omega)
        c = 1.0 / (L * L)
        s2 = sphere_s2(L, y * y + z * z)
        if s2 <= 0.0:
            return math.nan, math.nan, math.nan, math.nan, math.nan, math.nan
        si = 1.0 / math.sqrt(s2)
        return 1.0 - c * y * y, -c * y * z, -c * y * z, 1.0 - c * z * z, y * si, z * si
    return 1.0, 0.0, 0.0, 1.0, 0.0, 0.0


@kernel
def axial_rate(model, y, z, yd, zd, omega, gbar):
    """Rate of the axial rise x(delta) of :func:`slosh_axial`, m/s.

    Bauer: ``x = k r^2 / 2`` so ``x_dot = k delta . delta_dot`` (k = omega^2 / gbar, Eq 16);
    spherical pendulum: ``x = L - sqrt(L^2 - r^2)`` so ``x_dot = delta . delta_dot / sqrt(L^2 - r^2)``;
    linear models: 0.
    """
    kb, _ = bauer_shared(model, y, z, omega, gbar)
    return axial_rate_with(model, y, z, yd, zd, omega, gbar, kb)


@kernel
def axial_rate_with(model, y, z, yd, zd, omega, gbar, kb):
    """:func:`axial_rate` given :func:`delta_sim.slosh.models.bauer_shared`'s ``kb``."""
    dv = y * yd + z * zd
    if model == BAUER_EQ20 or model == BAUER:
        return kb * dv
    if model == SPHERICAL:
        L = gbar / (omega * omega)
        s2 = sphere_s2(L, y * y + z * z)
        if s2 <= 0.0:
            return math.nan
        return dv / math.sqrt(s2)
    return 0.0


_E2 = WGS84_F * (2.0 - WGS84_F)
_B = WGS84_A * (1.0 - WGS84_F)
_EP2 = _E2 / (1.0 - _E2)
_OMF2 = (1.0 - WGS84_F) * (1.0 - WGS84_F)


@kernel
def geodetic_fast(x, y, z):
    """(sin lat, cos lat, alt_m) of an ECEF point: ONE pass of Bowring's formula, no trig.

    ``tan beta = z / ((1 - f) p)``, ``tan lat = (z + e'^2 b sin^3 beta) / (p - e^2 a cos^3 beta)``,
    ``h = p cos lat + z sin lat - a sqrt(1 - e^2 sin^2 lat)`` (Bowring 1976, the formula
    :func:`delta_sim.environment.earth.ecef_to_geodetic` iterates four times). One pass is
    enough for flight: against the iterated reference the height differs by < 1 mm from
    -1 km to 1000 km at all latitudes (tests/test_flight_physics.py); it costs four square
    roots instead of ~20 transcendental calls (the hot loop's largest single cost). Written
    for a short chain of dependent operations (docs/vehicle.md section 8): ``sin beta`` and
    ``cos beta`` as ``z / q`` and ``(1 - f) p / q`` with ``q = |((1 - f) p, z)|`` (no
    ``tan beta`` first), and the last square root ``sqrt(1 - e^2 sin^2 lat) =
    sqrt(rr^2 - e^2 num^2) / rr`` taken beside ``rr`` rather than after ``sin lat``.
    """
    p2 = x * x + y * y
    p = math.sqrt(p2)
    q = math.sqrt(_OMF2 * p2 + z * z)  # |((1 - f) p, z)|: cos and sin of beta without tan
    iq = 1.0 / q
    sb = z * iq
    cb = (1.0 - WGS84_F) * p * iq
    num = z + _EP2 * _B * sb * sb * sb
    den = p - _E2 * WGS84_A * cb * cb * cb
    rr2 = num * num + den * den
    irr = 1.0 / math.sqrt(rr2)
    sl = num * irr
    cl = den * irr
    # h = p cos + z sin - a sqrt(1 - e^2 sin^2), with sqrt(1 - e^2 sin^2) = sqrt(rr^2 - e^2 num^2) / rr:
    # the two square roots in parallel
    alt = (p * den + z * num - WGS84_A * math.sqrt(rr2 - _E2 * num * num)) * irr
    return sl, cl, alt


@kernel(inline=True)
def solve6_coupled(A, b):
    """Solve the coupled 6 x 6 system ``A x = b`` (row-major scalars); returns x (6-tuple).

    ``A`` is the Eq 21 mass matrix of :func:`vehicle_rhs`, whose entries a10, a20 and a30
    are structurally zero (the first column of ``S_k`` is e_x and ``(K S)_00 = 0``): they
    are not passed. In 3 x 3 blocks ``A = [[A11, A12], [A21, A22]]`` (translation,
    rotation), by the Schur complement of A11::

        A11^-1 : 1 / a00 and the 2 x 2 inverse of rows/columns 1-2 (A11 is block triangular)
        Y = A11^-1 A12,  c = A11^-1 b1,  S = A22 - A21 Y,  x2 = adj(S) (b2 - A21 c) / det(S),
        x1 = c - Y x2

    Three divisions, two of them independent, where Gaussian elimination had six in a row on
    the RHS's chain of dependent operations (docs/vehicle.md section 8: -4.6 % of a flight's
    time; the results agree with the elimination's to round-off). The matrix is the rigid
    body's mass matrix diag(m_r, m_r, m_r) (+) I (the rigid inertia tensor: I_xx, I_yy, I_zz
    and the products, positive definite by validation) plus slosh terms of order m_s,
    m_s |rho| and m_s |rho|^2 that are small against the diagonal they are added to (m_s <<
    m_r; the slosh particles' inertia about the c.m. is a fraction of I): A11 and S stay
    near diagonal and well conditioned, and the residual of the solve is round-off
    (tests/test_coupling_conservation.py).

    ``A``: the 33 entries (a00, a01, a02, a03, a04, a05, a11, ..., a15, a21, ..., a25, a31, ...,
    a35, a40, ..., a45, a50, ..., a55) as one tuple, ``b`` the 6; two tuple arguments, so that
    numba inlines the solve into the RHS (its inliner refuses a 39-argument call), which
    removes the call's argument traffic.
    """
    (a00, a01, a02, a03, a04, a05, a11, a12, a13, a14, a15, a21, a22, a23, a24, a25, a31, a32, a33,
     a34, a35, a40, a41, a42, a43, a44, a45, a50, a51, a52, a53, a54, a55) = A
    b0, b1, b2, b3, b4, b5 = b
    # A11^-1 (block triangular: 1 / a00 and the 2 x 2 inverse of rows/cols 1-2, in parallel)
    inv0 = 1.0 / a00
    idd = 1.0 / (a11 * a22 - a12 * a21)
    d11 = a22 * idd
    d12 = -a12 * idd
    d21 = -a21 * idd
    d22 = a11 * idd
    # Y = A11^-1 A12, y = A11^-1 b1
    y13 = d11 * a13 + d12 * a23
    y14 = d11 * a14 + d12 * a24
    y15 = d11 * a15 + d12 * a25
    y23 = d21 * a13 + d22 * a23
    y24 = d21 * a14 + d22 * a24
    y25 = d21 * a15 + d22 * a25
    y03 = (a03 - a01 * y13 - a02 * y23) * inv0
    y04 = (a04 - a01 * y14 - a02 * y24) * inv0
    y05 = (a05 - a01 * y15 - a02 * y25) * inv0
    c1 = d11 * b1 + d12 * b2
    c2 = d21 * b1 + d22 * b2
    c0 = (b0 - a01 * c1 - a02 * c2) * inv0
    # Schur complement S = A22 - A21 Y (a30 = 0), r = b2 - A21 y
    s33 = a33 - (a31 * y13 + a32 * y23)
    s34 = a34 - (a31 * y14 + a32 * y24)
    s35 = a35 - (a31 * y15 + a32 * y25)
    s43 = a43 - (a40 * y03 + a41 * y13 + a42 * y23)
    s44 = a44 - (a40 * y04 + a41 * y14 + a42 * y24)
    s45 = a45 - (a40 * y05 + a41 * y15 + a42 * y25)
    s53 = a53 - (a50 * y03 + a51 * y13 + a52 * y23)
    s54 = a54 - (a50 * y04 + a51 * y14 + a52 * y24)
    s55 = a55 - (a50 * y05 + a51 * y15 + a52 * y25)
    r3 = b3 - (a31 * c1 + a32 * c2)
    r4 = b4 - (a40 * c0 + a41 * c1 + a42 * c2)
    r5 = b5 - (a50 * c0 + a51 * c1 + a52 * c2)
    # S^-1 r by the adjugate (one division)
    m33 = s44 * s55 - s45 * s54
    m34 = s35 * s54 - s34 * s55
    m35 = s34 * s45 - s35 * s44
    m43 = s45 * s53 - s43 * s55
    m44 = s33 * s55 - s35 * s53
    m45 = s35 * s43 - s33 * s45
    m53 = s43 * s54 - s44 * s53
    m54 = s34 * s53 - s33 * s54
    m55 = s33 * s44 - s34 * s43
    ids = 1.0 / (s33 * m33 + s34 * m43 + s35 * m53)
    x3 = (m33 * r3 + m34 * r4 + m35 * r5) * ids
    x4 = (m43 * r3 + m44 * r4 + m45 * r5) * ids
    x5 = (m53 * r3 + m54 * r4 + m55 * r5) * ids
    x0 = c0 - (y03 * x3 + y04 * x4 + y05 * x5)
    x1 = c1 - (y13 * x3 + y14 * x4 + y15 * x5)
    x2 = c2 - (y23 * x3 + y24 * x4 + y25 * x5)
    return x0, x1, x2, x3, x4, x5


@kernel(inline=True)
def tank_forcing(model, y, z, yd, zd, om, gb, zr, zt, al, a_t, x_s, xcg, wx, wy, wz, cdx, vmass):
    """A tank's slosh kernels at u = 0 and the forcing of its mass by the body's rotation.

    ``(a0y, a0z, x0a, n11, n12, n21, n22, cy, cz, px, g0x, g0y, g0z)``: the kernels' relative
    acceleration at u = 0 (:func:`slosh_accel`, :func:`slosh_axial`), their affine coefficients
    (:func:`affine_coefficients`), the particle's station ``px = x_s + x(delta) - x_cg`` from the
    rigid c.m. (its lateral ones are y, z) and ``g0 = -w x (w x rho) - 2 w x rho_dot`` (``+ w x
    cdot`` with the variable-mass terms): the part of ``g_app`` that does not depend on the
    body's acceleration (module docstring). ``x_s``: the slosh mass's rest station; ``xcg``:
    the rigid c.m.'s; ``cdx``: the rate of the c.m. along body x (``vmass``: the terms are on).
    """
    kb, cb = bauer_shared(model, y, z, om, gb)  # once for the four kernels
    a0y, a0z = slosh_accel_with(model, y, z, yd, zd, 0.0, 0.0, om, gb, zr, zt, al, a_t, kb, cb)
    x_rise, x0a = slosh_axial_with(model, y, z, yd, zd, 0.0, 0.0, om, gb, kb)
    n11, n12, n21, n22, cy, cz = affine_coefficients_with(model, y, z, om, gb, kb, cb)
    xdot = axial_rate_with(model, y, z, yd, zd, om, gb, kb)
    px = x_s + x_rise - xcg
    py = y
    pz = z
    # g0 = -w x (w x rho) - 2 w x rho_dot
    wpx = wy * pz - wz * py
    wpy = wz * px - wx * pz
    wpz = wx * py - wy * px
    g0x = -(wy * wpz - wz * wpy) - 2.0 * (wy * zd - wz * yd)
    g0y = -(wz * wpx - wx * wpz) - 2.0 * (wz * xdot - wx * zd)
    g0z = -(wx * wpy - wy * wpx) - 2.0 * (wx * yd - wy * xdot)
    if vmass:
        # + w x cdot: the rigid body's a_b is the rate of V, the velocity of the structure
        # point at the moving c.m.; that point's own acceleration is a_b - w x cdot
        g0y += wz * cdx
        g0z -= wy * cdx
    return a0y, a0z, x0a, n11, n12, n21, n22, cy, cz, px, g0x, g0y, g0z


@kernel(inline=True)
def tank_coupling_add(Z, m, stride, ms, px, py, pz, g0x, g0y, g0z, a0y, a0z, x0a, n11, n12, n21, n22, cy, cz):
    """Add one tank's terms to the 6 x 6 system in lane ``m`` of the exchange ``Z`` (COUPLING's
    ``a``, the 33 entries in :func:`solve6_coupled`'s order, and ``bsum``; lanes ``stride``
    apart), in place (module docstring): ``F_k = m_k (S_k g_app - r0_k)`` with ``g_app = g0 -
    a_b + rho x wd``, ``S = I - R``, ``K = [rho x]``::

        A11 += m S,  A12 -= m S K,  A21 += m K S,  A22 -= m K S K,  b1 += m f,  b2 += m K f

    with ``f = S g0 - r0``. ``ms``: the slosh mass; ``(px, py, pz)``: rho; the rest from
    :func:`tank_forcing`. (In place rather than 39-element tuples in and out: numba's inlining
    and typing of the tuples were most of the batch kernel's compilation.)
    """
    # rho_ddot = r0 + R g_app ; R = [[0, cy n11 + cz n21, cy n12 + cz n22], [0, n11, n12], [0, n21, n22]]
    r01 = a0y
    r02 = a0z
    r00 = x0a + cy * a0y + cz * a0z
    # S = I - R (row-major)
    s00 = 1.0
    s01 = -(cy * n11 + cz * n21)
    s02 = -(cy * n12 + cz * n22)
    s11 = 1.0 - n11
    s12 = -n12
    s21 = -n21
    s22 = 1.0 - n22
    # f = S g0 - r0 ; F_k = m (S (g0 - a_b + K wd) - r0),  K = [rho x]
    f0 = s00 * g0x + s01 * g0y + s02 * g0z - r00
    f1 = s11 * g0y + s12 * g0z - r01
    f2 = s21 * g0y + s22 * g0z - r02
    # SK = S K with K = [[0, -pz, py], [pz, 0, -px], [-py, px, 0]]
    sk00 = s01 * pz - s02 * py
    sk01 = -s00 * pz + s02 * px
    sk02 = s00 * py - s01 * px
    sk10 = s11 * pz - s12 * py
    sk11 = s12 * px
    sk12 = -s11 * px
    sk20 = s21 * pz - s22 * py
    sk21 = s22 * px
    sk22 = -s21 * px
    # KS = K S
    ks01 = -pz * s11 + py * s21
    ks02 = -pz * s12 + py * s22
    ks10 = pz * s00
    ks11 = pz * s01 - px * s21
    ks12 = pz * s02 - px * s22
    ks20 = -py * s00
    ks21 = -py * s01 + px * s11
    ks22 = -py * s02 + px * s12
    # KSK = K (S K)
    ksk00 = -pz * sk10 + py * sk20
    ksk01 = -pz * sk11 + py * sk21
    ksk02 = -pz * sk12 + py * sk22
    ksk10 = pz * sk00 - px * sk20
    ksk11 = pz * sk01 - px * sk21
    ksk12 = pz * sk02 - px * sk22
    ksk20 = -py * sk00 + px * sk10
    ksk21 = -py * sk01 + px * sk11
    ksk22 = -py * sk02 + px * sk12
    # A11 += m S ; A12 -= m S K ; A21 += m K S ; A22 -= m K S K (entry: its index in solve6_coupled's order)
    o = CP_A * stride + m
    Z[o] += ms * s00  # a00
    Z[o + stride] += ms * s01  # a01
    Z[o + 2 * stride] += ms * s02  # a02
    Z[o + 6 * stride] += ms * s11  # a11
    Z[o + 7 * stride] += ms * s12  # a12
    Z[o + 11 * stride] += ms * s21  # a21
    Z[o + 12 * stride] += ms * s22  # a22
    Z[o + 3 * stride] -= ms * sk00  # a03
    Z[o + 4 * stride] -= ms * sk01  # a04
    Z[o + 5 * stride] -= ms * sk02  # a05
    Z[o + 8 * stride] -= ms * sk10  # a13
    Z[o + 9 * stride] -= ms * sk11  # a14
    Z[o + 10 * stride] -= ms * sk12  # a15
    Z[o + 13 * stride] -= ms * sk20  # a23
    Z[o + 14 * stride] -= ms * sk21  # a24
    Z[o + 15 * stride] -= ms * sk22  # a25
    # (K S)_00 = -pz S_10 + py S_20 = 0: S's first column is e_x
    Z[o + 16 * stride] += ms * ks01  # a31
    Z[o + 17 * stride] += ms * ks02  # a32
    Z[o + 21 * stride] += ms * ks10  # a40
    Z[o + 22 * stride] += ms * ks11  # a41
    Z[o + 23 * stride] += ms * ks12  # a42
    Z[o + 27 * stride] += ms * ks20  # a50
    Z[o + 28 * stride] += ms * ks21  # a51
    Z[o + 29 * stride] += ms * ks22  # a52
    Z[o + 18 * stride] -= ms * ksk00  # a33
    Z[o + 19 * stride] -= ms * ksk01  # a34
    Z[o + 20 * stride] -= ms * ksk02  # a35
    Z[o + 24 * stride] -= ms * ksk10  # a43
    Z[o + 25 * stride] -= ms * ksk11  # a44
    Z[o + 26 * stride] -= ms * ksk12  # a45
    Z[o + 30 * stride] -= ms * ksk20  # a53
    Z[o + 31 * stride] -= ms * ksk21  # a54
    Z[o + 32 * stride] -= ms * ksk22  # a55
    # b1 += m f ; b2 += m K f
    q = CP_BSUM * stride + m
    Z[q] += ms * f0
    Z[q + stride] += ms * f1
    Z[q + 2 * stride] += ms * f2
    Z[q + 3 * stride] += ms * (-pz * f1 + py * f2)
    Z[q + 4 * stride] += ms * (pz * f0 - px * f2)
    Z[q + 5 * stride] += ms * (-py * f0 + px * f1)


@kernel(inline=True)
def actuator_rates(P, cmd_p, cmd_y, cmd_r, dlp, dly, trl):
    """Rates of the gimbal angles (rad/s) and of the roll torque (N m/s): first-order lags
    toward the held commands ``cmd_p``, ``cmd_y`` (clamped at the gimbal limit; the rate
    clamped at the gimbal rate limit) and ``cmd_r`` (clamped at the roll limit); ``dlp``,
    ``dly``, ``trl`` the present gimbal angles and roll torque.

    The only place where the commands enter :func:`vehicle_rhs`: the propagator relies on
    it when it reuses a recorded evaluation as the next step's first stage after the flight
    computer has changed the commands (:func:`delta_sim.dynamics.propagate.propagate`)."""
    lim = P[P_GIMBAL_LIM]
    rl = P[P_GIMBAL_RATE]
    bw = P[P_ACT_BW]
    tl = P[P_ROLL_LIM]
    return (min(max(bw * (min(max(cmd_p, -lim), lim) - dlp), -rl), rl),
            min(max(bw * (min(max(cmd_y, -lim), lim) - dly), -rl), rl),
            P[P_ROLL_BW] * (min(max(cmd_r, -tl), tl) - trl))


@kernel(refcount=False, llvm_inline=True)
def rhs_environment(s, P, wind, ws, nt):
    """The first part of :func:`vehicle_rhs`: the position on the rotating Earth, the
    atmosphere and the wind. Returns (sin and cos of the geodetic latitude, the geodetic
    altitude, US76's temperature, pressure, density and speed of sound, the wind's ECI
    components): the ``env`` of :func:`rhs_forces`."""
    wm = W_TANK0 + WT_BLOCK * nt
    rx = s[POS]
    ry = s[POS + 1]
    rz = s[POS + 2]

    # ---- position on the rotating Earth, atmosphere, wind ---------------------------------
    # first: US76 calls libm's exp and log, and every floating-point value live across a call
    # is saved to the stack and reloaded (x86-64 has no callee-saved vector registers), so
    # the fewer values exist here the better (with the mass properties, gravity and the
    # rotation matrix computed after it: -0.7 % of a flight's instructions, bit for bit)
    # geodetic altitude and the local east/north depend only on (p, z) and the direction of
    # (x, y): they are the same in ECI and ECEF axes, so no rotation to ECEF is needed here
    sl, cl, alt = geodetic_fast(rx, ry, rz)
    temp, p_amb, rho, a_snd = us76(alt)
    nw = int(P[P_N_WIND])
    wix = 0.0
    wiy = 0.0
    wiz = 0.0
    if nw > 0:
        # the same linear interpolation with held ends as environment.wind.wind_en, with a
        # bisection instead of np.searchsorted (which cost 12 % of this function; equality
        # with wind_en is tested in tests/test_flight_physics.py)
        w_e, w_n, seg = table_interp2_from(alt, wind, nw, 1, 2, int(ws[wm + WM_WIND_SEG]))
        ws[wm + WM_WIND_SEG] = seg
        pe = math.sqrt(rx * rx + ry * ry)
        so = ry / pe
        co = rx / pe
        # east = (-sin lon, cos lon, 0), north = (-sin lat cos lon, -sin lat sin lon, cos lat),
        # lon measured in the axes of r (ECI here): wind (east, north) -> ECI
        wix = -so * w_e - sl * co * w_n
        wiy = co * w_e - sl * so * w_n
        wiz = cl * w_n
    return sl, cl, alt, temp, p_amb, rho, a_snd, wix, wiy, wiz


@kernel(refcount=False, llvm_inline=True)
def rhs_mass(model, s, P, TP, TT, ws, full, nt):
    """The second part of :func:`vehicle_rhs`: the tanks' fill (their workspace entries) and
    the rigid body's mass properties, or the previous call's when every tank's liquid mass is
    bitwise the same (RHS_STAGE only). Returns (rigid mass, slosh mass, rigid c.m. station,
    pitch and yaw inertia, whether the memo held): the ``mass`` of :func:`rhs_forces`."""
    wm = W_TANK0 + WT_BLOCK * nt
    # ---- mass properties: tank fill, slosh analog (Eqs 3-4), rigid body ---------------------
    same = not full and ws[wm + WM_VALID] == 1.0
    if same:
        for k in range(nt):
            if s[TANK0 + TANK_BLOCK * k + T_MASS] != ws[W_TANK0 + WT_BLOCK * k + WT_MKEY]:
                same = False
    if same:
        m_r = ws[wm + WM_MR]
        mx = ws[wm + WM_MX]
        ms_tot = ws[wm + WM_MS]
        xcg = ws[wm + WM_XCG]
        iyy = ws[wm + WM_IYY]
        izz = ws[wm + WM_IZZ]
    else:
        sloshing = model >= 0
        vm_on = P[P_VARIABLE_MASS] != 0.0
        m_r = P[P_M_S]
        mx = m_r * P[P_X_S]
        ms_tot = 0.0
        for k in range(nt):
            w0 = W_TANK0 + WT_BLOCK * k
            ml = s[TANK0 + TANK_BLOCK * k + T_MASS]
            xb = TP[k, TP_BOTTOM_X]
            r0 = r1 = r2 = r3 = r4 = 0.0
            if TP[k, TP_SHAPED] > 0.0:  # domed or spherical: the tank's modal table
                tt = TT[k]
                mc, vl, lo, hi, wt = shaped_bracket(tt, int(TP[k, TP_N_ROWS]), TP[k, TP_DENSITY], ml,
                                                    int(ws[w0 + WT_SEG]))
                ws[w0 + WT_SEG] = lo
                h, ms, xs, m0, x0p, i0, ln, sr, dfac = shaped_fill_at(
                    tt, lo, hi, wt, mc, vl, xb, TP[k, TP_DENSITY], TP[k, TP_MSCALE], sloshing)
                th = 0.0
                if vm_on:  # the fill's rates per kg of liquid (variable-mass terms), same segment
                    r0, r1, r2, r3, r4 = shaped_rates_at(
                        tt, lo, hi, wt, mc, vl, ml, TP[k, TP_DENSITY], TP[k, TP_MSCALE], sloshing,
                        ms, xs - xb, m0, x0p - xb)
            else:  # flat-bottomed cylinder: Eqs 1-4 in closed form
                h, ms, xs, m0, x0p, i0, th = tank_fill(TP[k, TP_RADIUS], xb, TP[k, TP_DENSITY],
                                                     ml, TP[k, TP_MSCALE], sloshing)
                ln = 0.0
                sr = TP[k, TP_RADIUS]
                dfac = 1.0
                if vm_on:
                    r0, r1, r2, r3, r4 = tank_fill_rates(
                        TP[k, TP_RADIUS], TP[k, TP_DENSITY], ml, TP[k, TP_MSCALE], sloshing, h, ms,
                        xs - xb, m0, x0p - xb, th)
            if vm_on:
                ws[w0 + WT_DM0] = r0
                ws[w0 + WT_DS0] = r1
                ws[w0 + WT_DJ0] = r2
                ws[w0 + WT_DSL] = r3
                ws[w0 + WT_D2SL] = r4
            ws[w0 + WT_LENGTH] = ln
            ws[w0 + WT_SURF_R] = sr
            ws[w0 + WT_DAMPF] = dfac
            ws[w0 + WT_IN_BARREL] = 1.0 if TP[k, TP_BARREL_LO] <= h <= TP[k, TP_BARREL_HI] else 0.0
            ws[w0 + WT_MS] = ms
            ws[w0 + WT_H] = h
            ws[w0 + WT_XS] = xs
            ws[w0 + WT_M0] = m0
            ws[w0 + WT_X0POS] = x0p
            ws[w0 + WT_I0] = i0
            ws[w0 + WT_TH] = th
            ws[w0 + WT_MKEY] = ml
            m_r += m0
            mx += m0 * x0p
            ms_tot += ms
        xcg = mx / m_r
        e0 = P[P_X_S] - xcg
        # the lumps and the fixed liquid sit on the x axis: pitch and yaw gain the same
        # parallel-axis terms (and the products of inertia none)
        iyy = P[P_IYY_S] + P[P_M_S] * e0 * e0
        izz = P[P_IZZ_S] + P[P_M_S] * e0 * e0
        for k in range(nt):
            w0 = W_TANK0 + WT_BLOCK * k
            e = ws[w0 + WT_X0POS] - xcg
            iyy += ws[w0 + WT_I0] + ws[w0 + WT_M0] * e * e
            izz += ws[w0 + WT_I0] + ws[w0 + WT_M0] * e * e
        ws[wm + WM_MR] = m_r
        ws[wm + WM_MX] = mx
        ws[wm + WM_MS] = ms_tot
        ws[wm + WM_XCG] = xcg
        ws[wm + WM_IYY] = iyy
        ws[wm + WM_IZZ] = izz
        # a NaN mass never matches its key, so the memo needs no further guard
        ws[wm + WM_VALID] = 1.0
    return m_r, ms_tot, xcg, iyy, izz, same


@kernel(refcount=False, llvm_inline=True)
def rhs_forces(t, s, P, TP, aero, thr, diag, ws, full, Z, lane, stride, env, mass, nt):
    """The third part of :func:`vehicle_rhs`: gravity, the rotation, the aerodynamic, thrust
    and variable-mass forces and moments on the rigid body, written into lane ``lane`` of the
    coupled core's exchange ``Z`` (COUPLING, entry f at ``Z[f * stride + lane]``) as the
    rigid body's part of the 6 x 6 system, and, when ``full``, the diagnostics DG_* (except
    DG_BAD_TANK). ``env``, ``mass``: :func:`rhs_environment`'s and :func:`rhs_mass`'s
    results. Returns the apparent gravity of the thrust and drag, fx / (total mass)."""
    wm = W_TANK0 + WT_BLOCK * nt
    sl, cl, alt, temp, p_amb, rho, a_snd, wix, wiy, wiz = env
    m_r, ms_tot, xcg, iyy, izz, same = mass
    rx = s[POS]
    ry = s[POS + 1]
    rz = s[POS + 2]
    vx = s[VEL]
    vy = s[VEL + 1]
    vz = s[VEL + 2]
    q0 = s[QUAT]
    q1 = s[QUAT + 1]
    q2 = s[QUAT + 2]
    q3 = s[QUAT + 3]
    wx = s[RATE]
    wy = s[RATE + 1]
    wz = s[RATE + 2]
    dlp = s[GIMBAL_PITCH]
    dly = s[GIMBAL_YAW]
    trl = s[ROLL_TORQUE]
    we = P[P_EARTH_RATE]
    ixx = P[P_IXX_S]

    # ---- gravity (J2), the body -> ECI rotation -----------------------------------------------
    if P[P_GRAVITY] != 0.0:
        gx, gy, gz = gravity_j2(rx, ry, rz, P[P_GM], P[P_J2], P[P_RE])
    else:
        gx = 0.0
        gy = 0.0
        gz = 0.0
    c11, c12, c13, c21, c22, c23, c31, c32, c33 = quat_to_dcm(q0, q1, q2, q3)
    # ---- aerodynamics -------------------------------------------------------------------------
    vrx = vx + we * ry - wix
    vry = vy - we * rx - wiy
    vrz = vz - wiz
    ub = c11 * vrx + c21 * vry + c31 * vrz
    vb = c12 * vrx + c22 * vry + c32 * vrz
    wb = c13 * vrx + c23 * vry + c33 * vrz
    v2 = ub * ub + vb * vb + wb * wb
    vm = math.sqrt(v2)
    qbar = 0.5 * rho * v2
    mach = vm / a_snd
    ca, cna, xcp, seg = aero_coefficients_from(mach, aero, int(P[P_N_AERO]), int(ws[wm + WM_AERO_SEG]))
    ws[wm + WM_AERO_SEG] = seg
    alpha = atan2_fast(wb, ub)
    beta = atan2_fast(vb, ub)
    qs = qbar * P[P_S_REF] * P[P_AERO]
    fax = -qs * ca
    fay = -qs * cna * beta
    faz = -qs * cna * alpha
    if P[P_CD] != 0.0 and vm > 0.0:  # drag along the air-relative velocity (the NESC sphere)
        kd = qs * P[P_CD] / vm
        fax -= kd * ub
        fay -= kd * vb
        faz -= kd * wb
    lcp = xcp - xcg
    # rate damping (aero.py): q S c (c / 2V) C_mq q, q S b (b / 2V) (C_lp p + C_lr r) ...
    # with V floored; the rates are inertial or relative to the air mass (the Earth's spin
    # removed: (0, 0, we) in body axes is the third row of the body -> ECI matrix, times we)
    vnd = max(vm, P[P_V_FLOOR])
    cref = P[P_L_REF]
    bref = P[P_B_REF]
    kc = qs * cref * cref / (2.0 * vnd)
    kb = qs * bref * bref / (2.0 * vnd)
    if P[P_DAMP_WRT_AIR] != 0.0:
        wax = wx - c31 * we
        way = wy - c32 * we
        waz = wz - c33 * we
    else:
        wax = wx
        way = wy
        waz = wz
    mal = kb * P[P_CLP] * wax + kb * P[P_CLR] * waz
    mam = -lcp * faz + kc * P[P_CMQ] * way
    man = lcp * fay + kb * P[P_CNR] * waz + kb * P[P_CNP] * wax

    # ---- thrust through the gimbal pair -------------------------------------------------------
    # the throttle schedule and its slope are functions of t alone: RK4's second and third
    # stages (both at t + h/2) share them (the memo as for the mass properties above)
    vmass = P[P_VARIABLE_MASS] != 0.0
    tsame = not full and ws[wm + WM_TVALID] == 1.0 and ws[wm + WM_T] == t
    if tsame:
        throttle = ws[wm + WM_THROTTLE]
        mddot = ws[wm + WM_MDDOT]
    else:
        throttle = table_interp(t, thr, int(P[P_N_THR]), 1) * P[P_THRUST]
        mddot = 0.0
        if vmass:  # the rate of the mass flow (the variable-mass terms' qdot)
            mddot = table_slope(t, thr, int(P[P_N_THR]), 1) * P[P_THRUST] * P[P_T_VAC] / P[P_ISP_G0]
        ws[wm + WM_T] = t
        ws[wm + WM_THROTTLE] = throttle
        ws[wm + WM_MDDOT] = mddot
        ws[wm + WM_TVALID] = 1.0
    thrust, mdot = thrust_and_flow(throttle, P[P_T_VAC], P[P_ISP_G0], P[P_A_EXIT], p_amb)
    sdp, cdp = sin_cos(dlp)
    sdy, cdy = sin_cos(dly)
    ftx = thrust * cdp * cdy
    fty = -thrust * sdy  # + yaw gimbal -> + yaw moment
    ftz = thrust * sdp * cdy  # + pitch gimbal -> + pitch moment
    lg = P[P_X_GIMBAL] - xcg

    fx = fax + ftx
    fy = fay + fty
    fz = faz + ftz
    # moments about the rigid c.m. (aero, thrust, roll control) and the gyroscopic term
    # -w x (I w) of the full tensor I = [[ixx, -ixy, -izx], [-ixy, iyy, -iyz], [-izx, -iyz, izz]]:
    # its principal part, then the products' part (zero for a vehicle without products; the
    # grouping keeps the axisymmetric vehicle's arithmetic as it was)
    pxy = P[P_IXY_S]
    pyz = P[P_IYZ_S]
    pzx = P[P_IZX_S]
    hpx = -pxy * wy - pzx * wz
    hpy = -pxy * wx - pyz * wz
    hpz = -pzx * wx - pyz * wy
    mxe = trl + mal - (izz - iyy) * wy * wz - (wy * hpz - wz * hpy)
    mye = mam - lg * ftz - (ixx - izz) * wz * wx - (wz * hpx - wx * hpz)
    mze = man + lg * fty - (iyy - ixx) * wx * wy - (wx * hpy - wy * hpx)

    # ---- variable-mass terms (docs/vehicle_variable_mass.md, VM1-VM6) -------------------------
    # everything lies on the body x axis: the rigid c.m., the exit (taken at the gimbal
    # station, a disc of the nozzle exit area) and the stations the tanks drain at
    cdx = 0.0
    fvx = 0.0
    fvy = 0.0
    fvz = 0.0
    mvx = 0.0
    mvy = 0.0
    mvz = 0.0
    if vmass:
        # rates of the rigid body's c.m. (through the structure) and pitch/yaw inertia about
        # it: the fill rates times each tank's outflow mdot f_k (the fixed liquid has no roll
        # inertia, so I_xx is constant); xp: the flow-weighted station the liquid leaves from
        # qdot: the rate of the internal flow's momentum q = sum_k mdot_k (x_e - x_p,k) along
        # body x, as the throttle changes mdot and the stations x_p,k fall with the surfaces
        # (functions of t and the liquid masses: kept in the memo with them, reused when both
        # keys hit; every call that misses either recomputes and stores them)
        if tsame and same:
            cdx = ws[wm + WM_CDX]
            idot = ws[wm + WM_IDOT]
            lp = ws[wm + WM_LP]
            qdot = ws[wm + WM_QDOT]
        else:
            idot = 0.0
            xp = 0.0
            qdot = 0.0
            for k in range(nt):
                w0 = W_TANK0 + WT_BLOCK * k
                fk = mdot * TP[k, TP_FLOW_FRAC]
                bk = TP[k, TP_BOTTOM_X] - xcg
                dm0 = ws[w0 + WT_DM0]
                ds0 = ws[w0 + WT_DS0]
                cdx -= fk * (ds0 + bk * dm0)
                idot -= fk * (ws[w0 + WT_DJ0] + 2.0 * ds0 * bk + dm0 * bk * bk)
                xpk = TP[k, TP_BOTTOM_X] + ws[w0 + WT_DSL]
                xp += TP[k, TP_FLOW_FRAC] * xpk
                qdot += mddot * TP[k, TP_FLOW_FRAC] * (P[P_X_GIMBAL] - xpk) + fk * fk * ws[w0 + WT_D2SL]
            cdx /= m_r
            lp = xp - xcg
            ws[wm + WM_CDX] = cdx
            ws[wm + WM_IDOT] = idot
            ws[wm + WM_LP] = lp
            ws[wm + WM_QDOT] = qdot
        rn = math.sqrt(P[P_A_EXIT] / math.pi)
        fvx, fvy, fvz, mvx, mvy, mvz = on_axis_terms(wx, wy, wz, mdot, lg, lp, rn)
        fvx -= qdot
        mvy -= idot * wy
        mvz -= idot * wz

    gbar_qs = fx * (1.0 / (m_r + ms_tot))

    # ---- into the coupled core's exchange: the rigid body's part of the 6 x 6 system -----------
    # A (a_b, wd) = b (coupling_tanks adds each tank's, tank_coupling_add); A's 33 entries in
    # solve6_coupled's order (a10 = a20 = a30 = 0); what rhs_tail needs (each tank's slosh
    # parameters: rhs_tanks)
    o = 0.0
    nxy = 0.0 - pxy
    nyz = 0.0 - pyz
    nzx = 0.0 - pzx
    a_rigid = (m_r, o, o, o, o, o,
               m_r, o, o, o, o,
               o, m_r, o, o, o,
               o, o, ixx, nxy, nzx,
               o, o, o, nxy, iyy, nyz,
               o, o, o, nzx, nyz, izz)
    if vmass:
        bv = (fx + fvx, fy + fvy, fz + fvz, mxe + mvx, mye + mvy, mze + mvz)
    else:
        bv = (fx, fy, fz, mxe, mye, mze)
    store_system(Z, lane, stride, a_rigid, bv)
    Z[CP_XCG * stride + lane] = xcg
    Z[CP_W * stride + lane] = wx
    Z[(CP_W + 1) * stride + lane] = wy
    Z[(CP_W + 2) * stride + lane] = wz
    Z[CP_CDX * stride + lane] = cdx
    Z[CP_VMASS * stride + lane] = 1.0 if vmass else 0.0
    Z[CP_DCM * stride + lane] = c11
    Z[(CP_DCM + 1) * stride + lane] = c12
    Z[(CP_DCM + 2) * stride + lane] = c13
    Z[(CP_DCM + 3) * stride + lane] = c21
    Z[(CP_DCM + 4) * stride + lane] = c22
    Z[(CP_DCM + 5) * stride + lane] = c23
    Z[(CP_DCM + 6) * stride + lane] = c31
    Z[(CP_DCM + 7) * stride + lane] = c32
    Z[(CP_DCM + 8) * stride + lane] = c33
    Z[CP_G * stride + lane] = gx
    Z[(CP_G + 1) * stride + lane] = gy
    Z[(CP_G + 2) * stride + lane] = gz
    Z[CP_MDOT * stride + lane] = mdot
    Z[CP_BAD * stride + lane] = 0.0
    if full:
        diag[DG_ALT] = alt
        diag[DG_SPEED_REL] = math.sqrt((vx + we * ry) ** 2 + (vy - we * rx) ** 2 + vz * vz)
        diag[DG_SPEED_INERTIAL] = math.sqrt(vx * vx + vy * vy + vz * vz)
        diag[DG_QBAR] = qbar
        diag[DG_MACH] = mach
        diag[DG_ALPHA] = alpha
        diag[DG_BETA] = beta
        diag[DG_MASS] = m_r + ms_tot
        diag[DG_XCG] = xcg
        diag[DG_IXX] = ixx
        diag[DG_IYY] = iyy
        diag[DG_IZZ] = izz
        diag[DG_TEMP] = temp
        diag[DG_PRES] = p_amb
        diag[DG_RHO] = rho
        diag[DG_SOS] = a_snd
        diag[DG_AIRSPEED] = vm
        diag[DG_AERO_FX] = fax
        diag[DG_AERO_FY] = fay
        diag[DG_AERO_FZ] = faz
        diag[DG_AERO_L] = mal
        diag[DG_AERO_M] = mam
        diag[DG_AERO_N] = man
        diag[DG_THRUST] = thrust
        diag[DG_GBAR] = gbar_qs
        diag[DG_CA] = ca
        diag[DG_CNA] = cna
        diag[DG_XCP] = xcp
        diag[DG_SLAT] = sl
        diag[DG_CLAT] = cl
        diag[DG_MDOT] = mdot
        diag[DG_RIGID_MASS] = m_r
    return gbar_qs


@kernel(refcount=False, llvm_inline=True)
def rhs_tanks(s, TP, ws, full, ZT, lane, stride, gbar_qs, nt):
    """The fourth part of :func:`vehicle_rhs`: each tank's slosh parameters (frequency,
    apparent gravity, damping) and state, written into lane ``lane`` of the core's tank
    exchange ``ZT`` (a TANK_COUPLING block per tank, tank k's entry f at ``ZT[(k * CT_BLOCK +
    f) * stride + lane]``), and, when ``full``, the tanks' workspace entries the per-tank
    diagnostics read. ``gbar_qs``: :func:`rhs_forces`'s result."""
    gs_of = -1.0
    gs = 1.0
    for k in range(nt):
        w0 = W_TANK0 + WT_BLOCK * k
        b = TANK0 + TANK_BLOCK * k
        ms = ws[w0 + WT_MS]
        # the radius the Bauer model sees: the free surface's (the tank's in a barrel)
        a_t = ws[w0 + WT_SURF_R]
        shaped = TP[k, TP_SHAPED] > 0.0
        gb = TP[k, TP_GBAR_FIX] if TP[k, TP_GBAR_FIX] > 0.0 else max(gbar_qs, GBAR_MIN)
        if TP[k, TP_OMEGA_FIX] > 0.0:
            om = TP[k, TP_OMEGA_FIX]
        elif shaped:  # omega^2 = gbar / L, L from the potential-flow table (1 / L: off the chain)
            om = TP[k, TP_FSCALE] * math.sqrt(gb * (1.0 / ws[w0 + WT_LENGTH]))
        else:
            om = slosh_frequency(a_t, ws[w0 + WT_TH], gb, TP[k, TP_FSCALE])
        if gb != gs_of:  # g^(1/2) of Eqs 28-29, shared by the tanks that see the same gbar
            gs_of = gb
            gs = math.sqrt(gb)
        zr = TP[k, TP_ZETA_R] if TP[k, TP_ZETA_R] >= 0.0 else smooth_wall_zeta_fast(TP[k, TP_SW_COEF], gs)
        zt = TP[k, TP_ZETA_T] if TP[k, TP_ZETA_T] >= 0.0 else smooth_wall_zeta_fast(TP[k, TP_SW_COEF], gs)
        if shaped:  # the wetted boundary's smooth-wall damping relative to Eq 28's (tank_tables)
            if TP[k, TP_ZETA_R] < 0.0:
                zr *= ws[w0 + WT_DAMPF]
            if TP[k, TP_ZETA_T] < 0.0:
                zt *= ws[w0 + WT_DAMPF]
        if full:  # for the diagnostics only
            ws[w0 + WT_OMEGA] = om
            ws[w0 + WT_GBAR] = gb
            ws[w0 + WT_ZR] = zr
            ws[w0 + WT_ZT] = zt
        c0 = CT_BLOCK * k
        ZT[(c0 + CT_MS) * stride + lane] = ms
        ZT[(c0 + CT_Y) * stride + lane] = s[b + T_Y]
        ZT[(c0 + CT_Z) * stride + lane] = s[b + T_Z]
        ZT[(c0 + CT_YD) * stride + lane] = s[b + T_YD]
        ZT[(c0 + CT_ZD) * stride + lane] = s[b + T_ZD]
        ZT[(c0 + CT_OMEGA) * stride + lane] = om
        ZT[(c0 + CT_GBAR) * stride + lane] = gb
        ZT[(c0 + CT_ZR) * stride + lane] = zr
        ZT[(c0 + CT_ZT) * stride + lane] = zt
        ZT[(c0 + CT_ALPHA) * stride + lane] = TP[k, TP_ALPHA]
        ZT[(c0 + CT_RADIUS) * stride + lane] = a_t
        ZT[(c0 + CT_XS) * stride + lane] = ws[w0 + WT_XS]


@kernel(inline=True)
def load_system(Z, m, stride):
    """The 6 x 6 system's 33 entries and right-hand side in lane m of ``Z`` (COUPLING's
    ``a`` and ``bsum``), as :func:`solve6_coupled`'s two tuples."""
    o = CP_A * stride + m
    a = (Z[o], Z[o + stride], Z[o + 2 * stride], Z[o + 3 * stride], Z[o + 4 * stride], Z[o + 5 * stride],
         Z[o + 6 * stride], Z[o + 7 * stride], Z[o + 8 * stride], Z[o + 9 * stride], Z[o + 10 * stride],
         Z[o + 11 * stride], Z[o + 12 * stride], Z[o + 13 * stride], Z[o + 14 * stride], Z[o + 15 * stride],
         Z[o + 16 * stride], Z[o + 17 * stride], Z[o + 18 * stride], Z[o + 19 * stride], Z[o + 20 * stride],
         Z[o + 21 * stride], Z[o + 22 * stride], Z[o + 23 * stride], Z[o + 24 * stride], Z[o + 25 * stride],
         Z[o + 26 * stride], Z[o + 27 * stride], Z[o + 28 * stride], Z[o + 29 * stride], Z[o + 30 * stride],
         Z[o + 31 * stride], Z[o + 32 * stride])
    q = CP_BSUM * stride + m
    b = (Z[q], Z[q + stride], Z[q + 2 * stride], Z[q + 3 * stride], Z[q + 4 * stride], Z[q + 5 * stride])
    return a, b


@kernel(inline=True)
def store_system(Z, m, stride, a, b):
    """Write the system ``(a, b)`` (:func:`load_system`'s tuples) into lane m of ``Z``."""
    o = CP_A * stride + m
    (Z[o], Z[o + stride], Z[o + 2 * stride], Z[o + 3 * stride], Z[o + 4 * stride], Z[o + 5 * stride],
     Z[o + 6 * stride], Z[o + 7 * stride], Z[o + 8 * stride], Z[o + 9 * stride], Z[o + 10 * stride],
     Z[o + 11 * stride], Z[o + 12 * stride], Z[o + 13 * stride], Z[o + 14 * stride], Z[o + 15 * stride],
     Z[o + 16 * stride], Z[o + 17 * stride], Z[o + 18 * stride], Z[o + 19 * stride], Z[o + 20 * stride],
     Z[o + 21 * stride], Z[o + 22 * stride], Z[o + 23 * stride], Z[o + 24 * stride], Z[o + 25 * stride],
     Z[o + 26 * stride], Z[o + 27 * stride], Z[o + 28 * stride], Z[o + 29 * stride], Z[o + 30 * stride],
     Z[o + 31 * stride], Z[o + 32 * stride]) = a
    q = CP_BSUM * stride + m
    Z[q], Z[q + stride], Z[q + 2 * stride], Z[q + 3 * stride], Z[q + 4 * stride], Z[q + 5 * stride] = b


@kernel(refcount=False, llvm_inline=True)
def coupling_tanks(model, Z, ZT, nl, stride, nt):
    """The coupled core of :func:`vehicle_rhs`, first part, for lanes ``0 .. nl - 1`` of the
    exchange ``Z`` (written by :func:`rhs_forces` and :func:`rhs_tanks`): each tank's affine
    pieces (:func:`tank_forcing`), kept in ``ZT`` and added to the 6 x 6 system
    (:func:`tank_coupling_add`). :func:`coupling_solve` follows.

    Each step of the core is a loop over the lanes with nothing but arithmetic on ``Z`` and
    ``ZT`` in it, and the lanes' entries are ``stride`` apart: with a constant stride
    (``LANES``) and ``model``, and ``Z`` and ``ZT`` two arrays, LLVM vectorises each loop
    across the lanes (:func:`vehicle_rhs_lanes`; with ``ZT`` a view of ``Z`` it could not
    tell a tank's entries from the system's at a run-time distance, and did not); with
    ``nl = stride = 1`` it is one vehicle's code (:func:`vehicle_rhs`). Every value is the
    same expression either way, and each ``a * b + c`` one fused multiply-add
    (:mod:`delta_sim._jit`): a lane's result does not depend on how many lanes run beside it.
    """
    for k in range(nt):
        zk = ZT[CT_BLOCK * k * stride:]
        for m in range(nl):
            ms = zk[CT_MS * stride + m]
            if ms > 0.0:
                y = zk[CT_Y * stride + m]
                z = zk[CT_Z * stride + m]
                a0y, a0z, x0a, n11, n12, n21, n22, cy, cz, px, g0x, g0y, g0z = tank_forcing(
                    model, y, z, zk[CT_YD * stride + m], zk[CT_ZD * stride + m],
                    zk[CT_OMEGA * stride + m], zk[CT_GBAR * stride + m], zk[CT_ZR * stride + m],
                    zk[CT_ZT * stride + m], zk[CT_ALPHA * stride + m], zk[CT_RADIUS * stride + m],
                    zk[CT_XS * stride + m], Z[CP_XCG * stride + m], Z[CP_W * stride + m],
                    Z[(CP_W + 1) * stride + m], Z[(CP_W + 2) * stride + m], Z[CP_CDX * stride + m],
                    Z[CP_VMASS * stride + m] != 0.0)
                if not math.isfinite(a0y + a0z + x0a + n11 + cy):
                    Z[CP_BAD * stride + m] = k + 1.0
                tank_coupling_add(Z, m, stride, ms, px, y, z, g0x, g0y, g0z, a0y, a0z, x0a, n11, n12, n21, n22,
                                  cy, cz)
                zk[CT_RHO * stride + m] = px
                zk[CT_G0 * stride + m] = g0x
                zk[(CT_G0 + 1) * stride + m] = g0y
                zk[(CT_G0 + 2) * stride + m] = g0z
                zk[CT_A0 * stride + m] = a0y
                zk[(CT_A0 + 1) * stride + m] = a0z
                zk[CT_N * stride + m] = n11
                zk[(CT_N + 1) * stride + m] = n12
                zk[(CT_N + 2) * stride + m] = n21
                zk[(CT_N + 3) * stride + m] = n22
                zk[CT_C * stride + m] = cy
                zk[(CT_C + 1) * stride + m] = cz
                zk[CT_X0 * stride + m] = x0a


@kernel(refcount=False, llvm_inline=True)
def coupling_solve(Z, ZT, nl, stride, nt):
    """The coupled core, second part (after :func:`coupling_tanks`), for lanes ``0 .. nl -
    1``: the solve of the 6 x 6 system (:func:`solve6_coupled`), then each tank's slosh
    accelerations and g_app from the solved body accelerations (module docstring), into
    ``Z`` and ``ZT`` for :func:`rhs_tail`. It does not depend on the slosh model: the batch
    compiles it once."""
    for m in range(nl):
        a_all, b_all = load_system(Z, m, stride)
        abx, aby, abz, wdx, wdy, wdz = solve6_coupled(a_all, b_all)
        Z[CP_AB * stride + m] = abx
        Z[(CP_AB + 1) * stride + m] = aby
        Z[(CP_AB + 2) * stride + m] = abz
        Z[CP_WD * stride + m] = wdx
        Z[(CP_WD + 1) * stride + m] = wdy
        Z[(CP_WD + 2) * stride + m] = wdz
    # slosh accelerations from the solved body accelerations (the values of a tank without
    # slosh mass are not used: rhs_tail writes its zeros)
    for k in range(nt):
        zk = ZT[CT_BLOCK * k * stride:]
        for m in range(nl):
            abx = Z[CP_AB * stride + m]
            aby = Z[(CP_AB + 1) * stride + m]
            abz = Z[(CP_AB + 2) * stride + m]
            wdx = Z[CP_WD * stride + m]
            wdy = Z[(CP_WD + 1) * stride + m]
            wdz = Z[(CP_WD + 2) * stride + m]
            px = zk[CT_RHO * stride + m]
            py = zk[CT_Y * stride + m]
            pz = zk[CT_Z * stride + m]
            # g_app = g0 - a_b + rho x wd
            gax = zk[CT_G0 * stride + m] - abx + (py * wdz - pz * wdy)
            gay = zk[(CT_G0 + 1) * stride + m] - aby + (pz * wdx - px * wdz)
            gaz = zk[(CT_G0 + 2) * stride + m] - abz + (px * wdy - py * wdx)
            ydd = zk[CT_A0 * stride + m] + zk[CT_N * stride + m] * gay + zk[(CT_N + 1) * stride + m] * gaz
            zdd = (zk[(CT_A0 + 1) * stride + m] + zk[(CT_N + 2) * stride + m] * gay
                   + zk[(CT_N + 3) * stride + m] * gaz)
            xdd = zk[CT_X0 * stride + m] + zk[CT_C * stride + m] * ydd + zk[(CT_C + 1) * stride + m] * zdd
            zk[CT_ACC * stride + m] = ydd
            zk[(CT_ACC + 1) * stride + m] = zdd
            zk[(CT_ACC + 2) * stride + m] = xdd
            zk[CT_GAPP * stride + m] = gax
            zk[(CT_GAPP + 1) * stride + m] = gay
            zk[(CT_GAPP + 2) * stride + m] = gaz


@kernel(refcount=False, llvm_inline=True)
def rhs_tail(s, P, TP, cmd_p, cmd_y, cmd_r, ds, diag, ws, full, Z, ZT, lane, stride, nt):
    """:func:`vehicle_rhs` after the coupled core: ``ds`` from the state and lane ``lane`` of the
    exchange ``Z``, ``ZT`` (:func:`coupling_solve`'s accelerations, :func:`rhs_forces`'s rotation, gravity,
    cdot and flow), DG_BAD_TANK, and, when ``full``, the per-tank diagnostics."""
    vx = s[VEL]
    vy = s[VEL + 1]
    vz = s[VEL + 2]
    q0 = s[QUAT]
    q1 = s[QUAT + 1]
    q2 = s[QUAT + 2]
    q3 = s[QUAT + 3]
    wx = s[RATE]
    wy = s[RATE + 1]
    wz = s[RATE + 2]
    abx = Z[CP_AB * stride + lane]
    aby = Z[(CP_AB + 1) * stride + lane]
    abz = Z[(CP_AB + 2) * stride + lane]
    mdot = Z[CP_MDOT * stride + lane]

    # ---- slosh accelerations and tank forces (coupling_solve) -------------------------------
    for k in range(nt):
        w0 = W_TANK0 + WT_BLOCK * k
        d0 = DG_TANK0 + DT_BLOCK * k
        b = TANK0 + TANK_BLOCK * k
        ms = ws[w0 + WT_MS]
        ds[b + T_MASS] = -mdot * TP[k, TP_FLOW_FRAC]
        # the per-tank diagnostics in RHS_FULL only (the RK4 stages need none of them: their
        # stores, and the reloads they force, were ~2 % of a stage evaluation)
        if full:
            diag[d0 + DT_OMEGA] = ws[w0 + WT_OMEGA]
            diag[d0 + DT_MASS] = ms
            diag[d0 + DT_H] = ws[w0 + WT_H]
            diag[d0 + DT_ZR] = ws[w0 + WT_ZR]
            diag[d0 + DT_ZT] = ws[w0 + WT_ZT]
            diag[d0 + DT_XS] = ws[w0 + WT_XS]
            diag[d0 + DT_SURFACE_R] = ws[w0 + WT_SURF_R]
            diag[d0 + DT_IN_BARREL] = ws[w0 + WT_IN_BARREL]
        if ms <= 0.0:
            ds[b + T_Y] = 0.0
            ds[b + T_Z] = 0.0
            ds[b + T_YD] = 0.0
            ds[b + T_ZD] = 0.0
            if full:
                diag[d0 + DT_FX] = 0.0
                diag[d0 + DT_FY] = 0.0
                diag[d0 + DT_FZ] = 0.0
                diag[d0 + DT_UY] = 0.0
                diag[d0 + DT_UZ] = 0.0
            continue
        c0 = CT_BLOCK * k
        ydd = ZT[(c0 + CT_ACC) * stride + lane]
        zdd = ZT[(c0 + CT_ACC + 1) * stride + lane]
        ds[b + T_Y] = s[b + T_YD]
        ds[b + T_Z] = s[b + T_ZD]
        ds[b + T_YD] = ydd
        ds[b + T_ZD] = zdd
        if full:
            xdd = ZT[(c0 + CT_ACC + 2) * stride + lane]
            gax = ZT[(c0 + CT_GAPP) * stride + lane]
            gay = ZT[(c0 + CT_GAPP + 1) * stride + lane]
            gaz = ZT[(c0 + CT_GAPP + 2) * stride + lane]
            diag[d0 + DT_FX] = ms * (gax - xdd)
            diag[d0 + DT_FY] = ms * (gay - ydd)
            diag[d0 + DT_FZ] = ms * (gaz - zdd)
            diag[d0 + DT_UY] = gay
            diag[d0 + DT_UZ] = gaz

    # ---- translation, rotation, actuators -----------------------------------------------------
    c11 = Z[CP_DCM * stride + lane]
    c12 = Z[(CP_DCM + 1) * stride + lane]
    c13 = Z[(CP_DCM + 2) * stride + lane]
    c21 = Z[(CP_DCM + 3) * stride + lane]
    c22 = Z[(CP_DCM + 4) * stride + lane]
    c23 = Z[(CP_DCM + 5) * stride + lane]
    c31 = Z[(CP_DCM + 6) * stride + lane]
    c32 = Z[(CP_DCM + 7) * stride + lane]
    c33 = Z[(CP_DCM + 8) * stride + lane]
    ds[POS] = vx
    ds[POS + 1] = vy
    ds[POS + 2] = vz
    if Z[CP_VMASS * stride + lane] != 0.0:  # (VM2): the c.m. moves through the structure at cdot along body x
        cdx = Z[CP_CDX * stride + lane]
        ds[POS] = vx + c11 * cdx
        ds[POS + 1] = vy + c21 * cdx
        ds[POS + 2] = vz + c31 * cdx
    ds[VEL] = c11 * abx + c12 * aby + c13 * abz + Z[CP_G * stride + lane]
    ds[VEL + 1] = c21 * abx + c22 * aby + c23 * abz + Z[(CP_G + 1) * stride + lane]
    ds[VEL + 2] = c31 * abx + c32 * aby + c33 * abz + Z[(CP_G + 2) * stride + lane]
    dq0, dq1, dq2, dq3 = quat_derivative(q0, q1, q2, q3, wx, wy, wz, 1.0)
    ds[QUAT] = dq0
    ds[QUAT + 1] = dq1
    ds[QUAT + 2] = dq2
    ds[QUAT + 3] = dq3
    ds[RATE] = Z[CP_WD * stride + lane]
    ds[RATE + 1] = Z[(CP_WD + 1) * stride + lane]
    ds[RATE + 2] = Z[(CP_WD + 2) * stride + lane]
    ds[GIMBAL_PITCH], ds[GIMBAL_YAW], ds[ROLL_TORQUE] = actuator_rates(
        P, cmd_p, cmd_y, cmd_r, s[GIMBAL_PITCH], s[GIMBAL_YAW], s[ROLL_TORQUE])

    diag[DG_BAD_TANK] = Z[CP_BAD * stride + lane]


@kernel(refcount=False, llvm_inline=True)
def vehicle_rhs(model, t, s, P, TP, TT, aero, thr, wind, cmd_p, cmd_y, cmd_r, ds, diag, ws, mode=RHS_FULL):
    """ds = f(t, s) for one vehicle; fills ``diag`` (DG_*, DT_*) as a by-product.

    model: slosh model id (``delta_sim.slosh.models``) or MODEL_NONE; t: time, s; s: state;
    P (NP,), TP (T, NTP), TT (T, rows, SHAPE_TABLE) (the modal tables of shaped tanks), aero
    (NA, 4), thr (NT, 2), wind (NW, 3): parameter arrays (delta_sim.kernel_interface);
    cmd_p, cmd_y (rad), cmd_r (N m): the flight computer's held commands; ws: workspace
    (length :func:`ws_size`, zeros before the first call).

    mode RHS_STAGE (the propagator's RK4 stages) computes the same ``ds`` but leaves the
    diagnostics (DG_* except DG_BAD_TANK, and the per-tank DT_*) alone, and reuses the tank fills and rigid-body mass properties of the
    previous call on this ``ws`` when every tank's liquid mass is bitwise the same (they are
    functions of those masses alone; RK4's second and third stages usually agree, since the
    mass flow depends on time only); likewise the throttle and its slope when t is bitwise the
    same, and the variable-mass rates (cdot, I_dot, the drain station, qdot) when both keys
    hit (tests/test_rhs_memo.py). RHS_FULL always recomputes them and fills ``diag``.

    In parts: the head (:func:`rhs_environment`, :func:`rhs_mass`, :func:`rhs_forces` and
    :func:`rhs_tanks`: the environment, the mass properties, the forces, each tank's slosh
    parameters), the coupled core (:func:`coupling_tanks` and :func:`coupling_solve`: the Eq 21
    system) and :func:`rhs_tail` (``ds``), each given the tank count ``nt`` (read once: each
    part reading it again cost 0.5 M instructions of a batch's flight). The head writes the
    core's inputs into an exchange, the last :func:`coupling_size` entries of ``ws`` (one
    lane, stride 1), the core its outputs, and the tail reads them. :func:`vehicle_rhs_lanes` runs the same parts on a
    batch, the core across the lanes. Each part is a kernel of its own that LLVM inlines here
    (``llvm_inline``, :mod:`delta_sim._jit`): the machine code is one function, as if the parts
    had been written out here, while numba compiles each part on its own, the parts of a cold
    start in two processes at once (:mod:`delta_sim.dynamics.precompile`; docs/vehicle.md
    section 8, thirteenth pass).

    Compiled without numba's reference counting (``_nrt=False``): it allocates nothing,
    and the per-call increments of its nine array arguments' reference counts (atomic
    operations) were ~20 % of the flight's time.

    The RHS is itself ``llvm_inline``: LLVM inlines it into the propagator's RK4 stages
    (:func:`delta_sim.integrate.rk4_step` calls it at one site), so a stage is no call with
    ~80 argument words pushed and read back (a single flight: -2.4 % of its instructions,
    -1.5 % of its time; docs/vehicle.md section 8, fourteenth pass). The propagator's records call
    :func:`vehicle_rhs_full`, a function of its own, so that they add no copy of the RHS.
    """
    nt = int(P[P_N_TANKS])
    full = mode != RHS_STAGE
    o = W_TANK0 + WT_BLOCK * nt + WM_BLOCK
    Z = ws[o:o + CP_SIZE]
    ZT = ws[o + CP_SIZE:]
    env = rhs_environment(s, P, wind, ws, nt)
    mass = rhs_mass(model, s, P, TP, TT, ws, full, nt)
    gbar_qs = rhs_forces(t, s, P, TP, aero, thr, diag, ws, full, Z, 0, 1, env, mass, nt)
    rhs_tanks(s, TP, ws, full, ZT, 0, 1, gbar_qs, nt)
    coupling_tanks(model, Z, ZT, 1, 1, nt)
    coupling_solve(Z, ZT, 1, 1, nt)
    rhs_tail(s, P, TP, cmd_p, cmd_y, cmd_r, ds, diag, ws, full, Z, ZT, 0, 1, nt)


@kernel(refcount=False)
def vehicle_rhs_full(model, t, s, P, TP, TT, aero, thr, wind, cmd_p, cmd_y, cmd_r, ds, diag, ws):
    """:func:`vehicle_rhs` in mode RHS_FULL (the diagnostics filled), compiled as a function
    of its own that callers call rather than inline: the propagators' records and the
    non-finite check (one evaluation every few steps) share one copy of the RHS, while the
    RK4 stages have theirs inlined (:func:`vehicle_rhs`)."""
    vehicle_rhs(model, t, s, P, TP, TT, aero, thr, wind, cmd_p, cmd_y, cmd_r, ds, diag, ws, np.int64(RHS_FULL))


@kernel(refcount=False)
def vehicle_rhs_lanes(model, t, X, ns, nl, idx, P, TP, TT, aero, thr, wind, DISC, dX, diag, ws, Z, ZT):
    """:func:`vehicle_rhs` (RHS_STAGE) of ``nl`` vehicles of a batch at one time ``t``.

    Lane m is vehicle ``idx[m]`` of the batch arrays (P, TP, TT, aero, thr, wind, DISC, diag,
    ws: one row per vehicle, as :func:`delta_sim.dynamics.propagate.propagate` takes them),
    with its state in ``X[m * ns:(m + 1) * ns]`` and its derivative written to the same
    entries of ``dX``; the commands are the held ones in its DISC row. ``Z``, ``ZT``: the
    coupled core's exchange for LANES lanes (``LANES * CP_SIZE`` and ``LANES * CT_BLOCK *
    tanks``, two arrays: :func:`coupling_tanks`); every vehicle has the
    same number of tanks. The head and the tail run one lane after another; the core runs
    across the lanes, its tank terms compiled once per slosh model so that LLVM vectorises
    them. Each lane's
    ``dX`` is bit for bit :func:`vehicle_rhs`'s for that vehicle alone
    (tests/test_batch_lanes.py)."""
    nt = int(P[idx[0], P_N_TANKS])
    for m in range(nl):
        i = idx[m]
        x = X[m * ns:(m + 1) * ns]
        Pi = P[i]
        TPi = TP[i]
        wsi = ws[i]
        env = rhs_environment(x, Pi, wind[i], wsi, nt)
        mass = rhs_mass(model, x, Pi, TPi, TT[i], wsi, False, nt)
        gbar_qs = rhs_forces(t, x, Pi, TPi, aero[i], thr[i], diag[i], wsi, False, Z, m, LANES, env, mass, nt)
        rhs_tanks(x, TPi, wsi, False, ZT, m, LANES, gbar_qs, nt)
    # the model a constant in a copy: its branches folded, the loops over the lanes vectorised
    # (the campaign's pair, Bauer and the pendulum; the other models' tank terms one lane at a
    # time); the solve, the same for every model, across the lanes
    if model == BAUER:
        coupling_tanks(BAUER, Z, ZT, nl, LANES, nt)
    elif model == PENDULUM:
        coupling_tanks(PENDULUM, Z, ZT, nl, LANES, nt)
    else:
        coupling_tanks(model, Z, ZT, nl, LANES, nt)
    coupling_solve(Z, ZT, nl, LANES, nt)
    for m in range(nl):
        i = idx[m]
        d = DISC[i]
        rhs_tail(X[m * ns:(m + 1) * ns], P[i], TP[i], d[D_CMD_PITCH], d[D_CMD_YAW], d[D_CMD_ROLL],
                 dX[m * ns:(m + 1) * ns], diag[i], ws[i], False, Z, ZT, m, LANES, nt)
