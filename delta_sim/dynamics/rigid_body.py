"""Constant-mass rigid-body 6-DoF over a rotating WGS-84 Earth: batch fixed-step RK4.

Frames and state
----------------
The equations are written in an Earth-centred inertial frame (ECI) whose axes coincide
with ECEF at t = 0; the Earth turns about z at ``omega`` (rad/s), so
``r_ecef = R3(omega t) r_eci``. The 13 states of one body (columns ``S_*``) are

* ``r`` ECI position of the centre of mass, m;
* ``v`` ECI (inertial) velocity, m/s;
* ``q`` body -> ECI quaternion, scalar first (:mod:`delta_sim.dynamics.kinematics`);
* ``w`` body angular velocity relative to ECI, body axes, rad/s.

Equations of motion (e.g. Stevens, Lewis & Johnson, "Aircraft Control and Simulation",
3rd ed., Sec. 1.7-1.8; Zipfel, "Modeling and Simulation of Aerospace Vehicle Dynamics",
Ch. 9-10)::

    dr/dt = v
    dv/dt = g_J2(r) + F_aero / m
    dq/dt = 0.5 q (x) (0, w)           (then |q| is reset to 1 after each RK4 step)
    I dw/dt = M_aero - w x (I w)        (Euler's equations, full inertia tensor)

Loads
-----
* Gravitation: :func:`delta_sim.environment.gravity.gravity_j2` in ECI axes (the J2 field is
  symmetric about the spin axis, so it has the same form in ECI and ECEF).
* Air: the atmosphere rotates with the Earth and may carry a tabulated horizontal wind
  (east/north versus geodetic altitude). The air-relative velocity is
  ``v_air = v - omega x r - w_wind`` (ECI axes); US76 (:func:`~delta_sim.environment.atmosphere.us76`)
  at the geodetic altitude gives the density; q = 0.5 rho |v_air|^2.
* Aerodynamic force: drag ``-q S C_D v_air / |v_air|`` (the NESC sphere; zero for C_D = 0).
* Aerodynamic moment: rate damping of the NESC brick model (brick_aero.dml),
  ``L = q S b (Clp p b/2V + Clr r b/2V)``, ``M = q S c Cmq q c/2V``,
  ``N = q S b (Cnp p b/2V + Cnr r b/2V)``, with V the airspeed floored at
  ``airspeed_floor`` in the non-dimensional rates (the DAVE-ML floor 0.5 ft/s). The rates
  are either the inertial body rates or the rates relative to the air mass (inertial
  minus the Earth's spin resolved in body axes), column ``P_DAMP_WRT_AIR``; see
  docs/verification.md for why the NESC participants differ here.

Inertia tensor convention: products of inertia are the integrals ``Ixy = int x y dm``
(as in Stevens & Lewis, J_xz = int x z dm), entered in the tensor with a minus sign:
``I = [[Ixx, -Ixy, -Izx], [-Ixy, Iyy, -Iyz], [-Izx, -Iyz, Izz]]``. The NESC bodies have
zero products, so the check-cases do not exercise this sign; the tests do (a body given in
rotated axes moves exactly like its principal-axes description).

Failures are data: a body whose state becomes non-finite stops with status 1 (its later
history is NaN) and the others go on.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from delta_sim._jit import kernel
from delta_sim.dynamics.kinematics import (
    quat_derivative,
    quat_from_euler_321,
    quat_multiply,
    quat_to_dcm,
)
from delta_sim.environment.atmosphere import us76
from delta_sim.environment.earth import (
    GM_EARTH,
    J2_EARTH,
    OMEGA_EARTH,
    WGS84_A,
    ecef_to_geodetic,
    geodetic_to_ecef,
    ned_to_ecef_dcm,
)
from delta_sim.environment.gravity import gravity_j2
from delta_sim.environment.wind import make_wind_table, wind_en
from delta_sim.errors import InputError, require_nonnegative, require_positive

# ---- state columns ---------------------------------------------------------------------
S_R = 0  #: ECI position x, y, z (m): columns 0..2
S_V = 3  #: ECI velocity (m/s): columns 3..5
S_Q = 6  #: body -> ECI quaternion q0..q3: columns 6..9
S_W = 10  #: body rates w.r.t. ECI, body axes (rad/s): columns 10..12
N_STATE = 13

# ---- parameter columns (one row per body, SI) -------------------------------------------
P_MASS = 0  #: mass, kg
P_I = 1  #: inertia tensor about the CG, body axes, row-major, kg m^2: columns 1..9
P_IINV = 10  #: its inverse, 1/(kg m^2): columns 10..18
P_SREF = 19  #: aerodynamic reference area, m^2
P_BREF = 20  #: reference span (roll/yaw moments), m
P_CREF = 21  #: reference chord (pitch moment), m
P_CD = 22  #: drag coefficient
P_CLP = 23  #: roll damping derivative dCl/d(p b/2V), 1/rad
P_CLR = 24  #: dCl/d(r b/2V), 1/rad
P_CMQ = 25  #: pitch damping derivative dCm/d(q c/2V), 1/rad
P_CNP = 26  #: dCn/d(p b/2V), 1/rad
P_CNR = 27  #: yaw damping derivative dCn/d(r b/2V), 1/rad
P_VFLOOR = 28  #: airspeed floor in the non-dimensional rates, m/s
P_DAMP_WRT_AIR = 29  #: 1.0: damping acts on rates relative to the air mass; 0.0: inertial rates
P_GM = 30  #: gravitational parameter, m^3/s^2
P_J2 = 31  #: J2 (dimensionless)
P_RE = 32  #: J2 reference radius, m
P_OMEGA = 33  #: Earth (and atmosphere) rotation rate about ECI z, rad/s
N_PARAMS = 34

#: Output channels of :func:`derived_outputs` (SI; angles in rad).
CHANNELS = (
    "time_s",
    "eci_x_m", "eci_y_m", "eci_z_m",
    "ecef_x_m", "ecef_y_m", "ecef_z_m",
    "eci_vx_m_s", "eci_vy_m_s", "eci_vz_m_s",
    "v_north_m_s", "v_east_m_s", "v_down_m_s",
    "altitude_m", "longitude_rad", "latitude_rad",
    "gravity_m_s2",
    "yaw_rad", "pitch_rad", "roll_rad",
    "p_rad_s", "q_rad_s", "r_rad_s",
    "altitude_rate_m_s",
    "temperature_K", "pressure_Pa", "density_kg_m3", "speed_of_sound_m_s",
    "mach", "dynamic_pressure_Pa", "airspeed_m_s",
    "aero_fx_N", "aero_fy_N", "aero_fz_N",
    "aero_l_Nm", "aero_m_Nm", "aero_n_Nm",
)
N_CHANNELS = len(CHANNELS)
CH = {name: i for i, name in enumerate(CHANNELS)}

#: Status codes of :func:`integrate` and their messages.
STATUS_OK = 0
STATUS_NONFINITE = 1
STATUS_MESSAGES = {
    STATUS_OK: "completed",
    STATUS_NONFINITE: "state became non-finite (e.g. below the atmosphere model's -5 km "
                      "limit, or a diverging integration); history after that time is NaN",
}


# Positions in the tuple returned by :func:`_loads`.
L_G = 0  #: gravitation, ECI, m/s^2: 0..2
L_F = 3  #: aerodynamic force, ECI, N: 3..5
L_M = 6  #: aerodynamic moment, body axes, N m: 6..8
L_LAT, L_LON, L_ALT = 9, 10, 11  #: geodetic latitude, longitude (rad), altitude (m)
L_TEMP, L_PRES, L_RHO, L_SOS = 12, 13, 14, 15  #: US76 T (K), p (Pa), rho (kg/m^3), c (m/s)
L_VAIR = 16  #: air-relative velocity, ECI, m/s: 16..18
L_AIRSPEED, L_QBAR = 19, 20  #: airspeed (m/s), dynamic pressure (Pa)


@kernel(python_entry=False)
def _loads(t, s, p, wind_alt, wind_e, wind_n):
    """Environment and loads of one body at time t (s) and state s.

    Returns ``(gx, gy, gz, fx, fy, fz, l, m, n, lat, lon, alt, temp, pres, rho, sos,
    vax, vay, vaz, airspeed, qbar)``: gravitation (ECI, m/s^2), aerodynamic force (ECI, N),
    aerodynamic moment (body, N m), geodetic lat/lon (rad) and altitude (m), US76 state,
    air-relative velocity (ECI, m/s), airspeed (m/s), dynamic pressure (Pa).
    """
    x = s[0]
    y = s[1]
    z = s[2]
    om = p[P_OMEGA]
    # ECEF position and geodetic coordinates
    ct = math.cos(om * t)
    st = math.sin(om * t)
    xe = ct * x + st * y
    ye = -st * x + ct * y
    lat, lon, alt = ecef_to_geodetic(xe, ye, z)
    gx, gy, gz = gravity_j2(x, y, z, p[P_GM], p[P_J2], p[P_RE])
    temp, pres, rho, sos = us76(alt)
    # wind: NED (north, east, 0) -> ECEF -> ECI
    we, wn = wind_en(alt, wind_alt, wind_e, wind_n)
    c = ned_to_ecef_dcm(lat, lon)
    wxe = c[0] * wn + c[1] * we
    wye = c[3] * wn + c[4] * we
    wze = c[6] * wn + c[7] * we
    wx = ct * wxe - st * wye
    wy = st * wxe + ct * wye
    # air-relative velocity: v - omega x r - wind
    vax = s[3] + om * y - wx
    vay = s[4] - om * x - wy
    vaz = s[5] - wze
    v = math.sqrt(vax * vax + vay * vay + vaz * vaz)
    qbar = 0.5 * rho * v * v
    fx = 0.0
    fy = 0.0
    fz = 0.0
    if v > 0.0 and p[P_CD] != 0.0:
        k = -qbar * p[P_SREF] * p[P_CD] / v
        fx = k * vax
        fy = k * vay
        fz = k * vaz
    # rate damping
    wb0 = s[10]
    wb1 = s[11]
    wb2 = s[12]
    if p[P_DAMP_WRT_AIR] != 0.0:
        d = quat_to_dcm(s[6], s[7], s[8], s[9])
        # Earth spin (0, 0, om) in body axes = C^T (0, 0, om)
        wb0 -= d[6] * om
        wb1 -= d[7] * om
        wb2 -= d[8] * om
    vnd = max(v, p[P_VFLOOR])
    sb = p[P_SREF] * p[P_BREF]
    sc = p[P_SREF] * p[P_CREF]
    hb = p[P_BREF] / (2.0 * vnd)
    hc = p[P_CREF] / (2.0 * vnd)
    ml = qbar * sb * (p[P_CLP] * wb0 * hb + p[P_CLR] * wb2 * hb)
    mm = qbar * sc * (p[P_CMQ] * wb1 * hc)
    mn = qbar * sb * (p[P_CNP] * wb0 * hb + p[P_CNR] * wb2 * hb)
    return (gx, gy, gz, fx, fy, fz, ml, mm, mn, lat, lon, alt, temp, pres, rho, sos,
            vax, vay, vaz, v, qbar)


@kernel
def rhs(t, s, p, wind_alt, wind_e, wind_n, out):
    """Time derivative of one body's 13 states (module docstring), written into ``out``."""
    ld = _loads(t, s, p, wind_alt, wind_e, wind_n)
    m = p[P_MASS]
    out[0] = s[3]
    out[1] = s[4]
    out[2] = s[5]
    out[3] = ld[L_G] + ld[L_F] / m
    out[4] = ld[L_G + 1] + ld[L_F + 1] / m
    out[5] = ld[L_G + 2] + ld[L_F + 2] / m
    wx = s[10]
    wy = s[11]
    wz = s[12]
    dq = quat_derivative(s[6], s[7], s[8], s[9], wx, wy, wz, 0.0)
    out[6] = dq[0]
    out[7] = dq[1]
    out[8] = dq[2]
    out[9] = dq[3]
    # h = I w ; torque balance M - w x h
    i = P_I
    hx = p[i] * wx + p[i + 1] * wy + p[i + 2] * wz
    hy = p[i + 3] * wx + p[i + 4] * wy + p[i + 5] * wz
    hz = p[i + 6] * wx + p[i + 7] * wy + p[i + 8] * wz
    tx = ld[L_M] - (wy * hz - wz * hy)
    ty = ld[L_M + 1] - (wz * hx - wx * hz)
    tz = ld[L_M + 2] - (wx * hy - wy * hx)
    j = P_IINV
    out[10] = p[j] * tx + p[j + 1] * ty + p[j + 2] * tz
    out[11] = p[j + 3] * tx + p[j + 4] * ty + p[j + 5] * tz
    out[12] = p[j + 6] * tx + p[j + 7] * ty + p[j + 8] * tz


@kernel
def integrate(params, x0, wind_alt, wind_e, wind_n, dt, n_steps, record_every):
    """Fixed-step classical RK4 over a batch of N bodies.

    Every body advances on the same time grid ``t = k dt`` (lockstep); bodies do not
    interact, so each is stepped to the end in turn.

    Parameters
    ----------
    params: (N, N_PARAMS) float array, columns ``P_*`` (build rows with :func:`body_params`).
    x0: (N, N_STATE) initial states, columns ``S_*`` (see :func:`initial_state`).
    wind_alt, wind_e, wind_n: wind table shared by the batch (m, m/s, m/s; at least one
    row; one zero row for still air).
    dt: step, s. n_steps: number of steps. record_every: keep every k-th state.

    Returns
    -------
    history: (N, n_steps // record_every + 1, N_STATE), states at ``t = j record_every dt``.
    status: (N,) int, ``STATUS_OK`` or ``STATUS_NONFINITE``.
    """
    n = x0.shape[0]
    n_rec = n_steps // record_every + 1
    hist = np.full((n, n_rec, N_STATE), np.nan)
    status = np.zeros(n, dtype=np.int64)
    k1 = np.empty(N_STATE)
    k2 = np.empty(N_STATE)
    k3 = np.empty(N_STATE)
    k4 = np.empty(N_STATE)
    sv = np.empty(N_STATE)
    s = np.empty(N_STATE)
    h2 = 0.5 * dt
    h6 = dt / 6.0
    for b in range(n):
        p = params[b]
        for j in range(N_STATE):
            s[j] = x0[b, j]
            hist[b, 0, j] = s[j]
        for step in range(n_steps):
            t = step * dt
            rhs(t, s, p, wind_alt, wind_e, wind_n, k1)
            for j in range(N_STATE):
                sv[j] = s[j] + h2 * k1[j]
            rhs(t + h2, sv, p, wind_alt, wind_e, wind_n, k2)
            for j in range(N_STATE):
                sv[j] = s[j] + h2 * k2[j]
            rhs(t + h2, sv, p, wind_alt, wind_e, wind_n, k3)
            for j in range(N_STATE):
                sv[j] = s[j] + dt * k3[j]
            rhs(t + dt, sv, p, wind_alt, wind_e, wind_n, k4)
            ok = True
            for j in range(N_STATE):
                s[j] += h6 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])
                if not math.isfinite(s[j]):
                    ok = False
            if ok:
                qn = math.sqrt(s[6] * s[6] + s[7] * s[7] + s[8] * s[8] + s[9] * s[9])
                for j in range(6, 10):
                    s[j] /= qn
            if not ok:
                status[b] = STATUS_NONFINITE
                break
            if (step + 1) % record_every == 0:
                r = (step + 1) // record_every
                for j in range(N_STATE):
                    hist[b, r, j] = s[j]
    return hist, status


@kernel
def derived_outputs(hist, params, t0, dt_out, wind_alt, wind_e, wind_n):
    """The quantities the NESC check-case files hold, from a state history.

    hist: (N, M, N_STATE) states at ``t = t0 + j dt_out``; returns (N, M, N_CHANNELS) with
    the channels of ``CHANNELS`` (SI, radians). Euler angles are 3-2-1 (yaw, pitch, roll) of
    the body relative to local geodetic NED; the velocity in NED is relative to the Earth.
    """
    n = hist.shape[0]
    m = hist.shape[1]
    out = np.full((n, m, N_CHANNELS), np.nan)
    for b in range(n):
        p = params[b]
        om = p[P_OMEGA]
        for k in range(m):
            s = hist[b, k]
            if not math.isfinite(s[0]):
                continue
            t = t0 + k * dt_out
            ld = _loads(t, s, p, wind_alt, wind_e, wind_n)
            lat = ld[L_LAT]
            lon = ld[L_LON]
            o = out[b, k]
            o[0] = t
            ct = math.cos(om * t)
            st = math.sin(om * t)
            o[1] = s[0]
            o[2] = s[1]
            o[3] = s[2]
            o[4] = ct * s[0] + st * s[1]
            o[5] = -st * s[0] + ct * s[1]
            o[6] = s[2]
            o[7] = s[3]
            o[8] = s[4]
            o[9] = s[5]
            # Earth-relative velocity in ECEF axes, then NED
            vrx = s[3] + om * s[1]
            vry = s[4] - om * s[0]
            vex = ct * vrx + st * vry
            vey = -st * vrx + ct * vry
            vez = s[5]
            c = ned_to_ecef_dcm(lat, lon)
            vn = c[0] * vex + c[3] * vey + c[6] * vez
            ve = c[1] * vex + c[4] * vey + c[7] * vez
            vd = c[2] * vex + c[5] * vey + c[8] * vez
            o[10] = vn
            o[11] = ve
            o[12] = vd
            o[13] = ld[L_ALT]
            o[14] = lon
            o[15] = lat
            o[16] = math.sqrt(ld[L_G] ** 2 + ld[L_G + 1] ** 2 + ld[L_G + 2] ** 2)
            # body -> NED = (NED -> ECEF)^T (ECI -> ECEF) (body -> ECI)
            d = quat_to_dcm(s[6], s[7], s[8], s[9])
            # e = R3(om t) d  (body -> ECEF)
            e0 = ct * d[0] + st * d[3]
            e1 = ct * d[1] + st * d[4]
            e2 = ct * d[2] + st * d[5]
            e3 = -st * d[0] + ct * d[3]
            e4 = -st * d[1] + ct * d[4]
            e5 = -st * d[2] + ct * d[5]
            e6 = d[6]
            e7 = d[7]
            e8 = d[8]
            # g = c^T e (body -> NED); need g[0,0], g[1,0], g[2,0], g[2,1], g[2,2]
            g00 = c[0] * e0 + c[3] * e3 + c[6] * e6
            g10 = c[1] * e0 + c[4] * e3 + c[7] * e6
            g20 = c[2] * e0 + c[5] * e3 + c[8] * e6
            g21 = c[2] * e1 + c[5] * e4 + c[8] * e7
            g22 = c[2] * e2 + c[5] * e5 + c[8] * e8
            o[17] = math.atan2(g10, g00)
            o[18] = math.asin(min(1.0, max(-1.0, -g20)))
            o[19] = math.atan2(g21, g22)
            o[20] = s[10]
            o[21] = s[11]
            o[22] = s[12]
            o[23] = -vd
            o[24] = ld[L_TEMP]
            o[25] = ld[L_PRES]
            o[26] = ld[L_RHO]
            o[27] = ld[L_SOS]
            o[28] = ld[L_AIRSPEED] / ld[L_SOS]
            o[29] = ld[L_QBAR]
            o[30] = ld[L_AIRSPEED]
            # aero force in body axes: d^T f
            fx, fy, fz = ld[L_F], ld[L_F + 1], ld[L_F + 2]
            o[31] = d[0] * fx + d[3] * fy + d[6] * fz
            o[32] = d[1] * fx + d[4] * fy + d[7] * fz
            o[33] = d[2] * fx + d[5] * fy + d[8] * fz
            o[34] = ld[L_M]
            o[35] = ld[L_M + 1]
            o[36] = ld[L_M + 2]
    return out


# ---- Python edges: build inputs once, read outputs -----------------------------------

def _axis_quat(axis: int, angle: float):
    h = 0.5 * angle
    q = [math.cos(h), 0.0, 0.0, 0.0]
    q[1 + axis] = math.sin(h)
    return q


def ned_to_ecef_quat(lat_rad: float, lon_rad: float):
    """Quaternion (NED -> ECEF) = R3(lon) R2(-(lat + pi/2)) as rotations of the frame axes."""
    qz = _axis_quat(2, lon_rad)
    qy = _axis_quat(1, -(lat_rad + 0.5 * math.pi))
    return quat_multiply(*qz, *qy)


def initial_state(lat_rad: float, lon_rad: float, alt_m: float,
                  v_ned_m_s=(0.0, 0.0, 0.0), yaw_rad: float = 0.0, pitch_rad: float = 0.0,
                  roll_rad: float = 0.0, rates_rad_s=(0.0, 0.0, 0.0),
                  omega_rad_s: float = OMEGA_EARTH) -> np.ndarray:
    """The 13-state vector at t = 0 (ECI = ECEF) from geodetic position, Earth-relative NED
    velocity, 3-2-1 Euler angles relative to NED and body rates relative to inertial space."""
    r = np.array(geodetic_to_ecef(float(lat_rad), float(lon_rad), float(alt_m)))
    c = np.array(ned_to_ecef_dcm(float(lat_rad), float(lon_rad))).reshape(3, 3)
    v_rel = c @ np.asarray(v_ned_m_s, dtype=float)
    v = v_rel + np.cross([0.0, 0.0, omega_rad_s], r)
    q_ne = ned_to_ecef_quat(lat_rad, lon_rad)
    q_bn = quat_from_euler_321(float(yaw_rad), float(pitch_rad), float(roll_rad))
    q = np.array(quat_multiply(*q_ne, *q_bn))
    q /= np.linalg.norm(q)
    return np.concatenate([r, v, q, np.asarray(rates_rad_s, dtype=float)])


def body_params(mass_kg: float, ixx: float, iyy: float, izz: float, ixy: float = 0.0,
                iyz: float = 0.0, izx: float = 0.0, *, s_ref_m2: float = 0.0,
                b_ref_m: float = 0.0, c_ref_m: float = 0.0, cd: float = 0.0,
                clp: float = 0.0, clr: float = 0.0, cmq: float = 0.0, cnp: float = 0.0,
                cnr: float = 0.0, airspeed_floor_m_s: float = 0.1524,
                damping_wrt_air: bool = True, gm: float = GM_EARTH, j2: float = J2_EARTH,
                re_m: float = WGS84_A, omega_rad_s: float = OMEGA_EARTH) -> np.ndarray:
    """One parameter row (``P_*`` columns) of :func:`integrate`, validated.

    Inertias in kg m^2 about the CG in body axes; products of inertia as the integrals
    ``ixy = int x y dm`` (module docstring for the sign). Raises :class:`InputError` for a non-positive
    mass, a tensor that is not positive definite, or negative reference sizes.
    """
    m = require_positive("mass_kg", mass_kg, "kg")
    tensor = np.array([[ixx, -ixy, -izx], [-ixy, iyy, -iyz], [-izx, -iyz, izz]], dtype=float)
    if not np.all(np.isfinite(tensor)):
        raise InputError("inertia", "must be finite (kg m^2)")
    eig = np.linalg.eigvalsh(tensor)
    if not eig[0] > 0.0:
        raise InputError("inertia", f"tensor must be positive definite, eigenvalues {eig} kg m^2")
    srt = np.sort(eig)
    if srt[0] + srt[1] < srt[2] * (1.0 - 1e-12):
        raise InputError("inertia", f"principal moments {srt} violate the triangle inequality")
    for name, val in (("s_ref_m2", s_ref_m2), ("b_ref_m", b_ref_m), ("c_ref_m", c_ref_m)):
        require_nonnegative(name, val)
    row = np.zeros(N_PARAMS)
    row[P_MASS] = m
    row[P_I:P_I + 9] = tensor.ravel()
    row[P_IINV:P_IINV + 9] = np.linalg.inv(tensor).ravel()
    row[P_SREF] = s_ref_m2
    row[P_BREF] = b_ref_m
    row[P_CREF] = c_ref_m
    row[P_CD] = cd
    row[P_CLP] = clp
    row[P_CLR] = clr
    row[P_CMQ] = cmq
    row[P_CNP] = cnp
    row[P_CNR] = cnr
    row[P_VFLOOR] = require_positive("airspeed_floor_m_s", airspeed_floor_m_s, "m/s")
    row[P_DAMP_WRT_AIR] = 1.0 if damping_wrt_air else 0.0
    row[P_GM] = require_positive("gm", gm, "m^3/s^2")
    row[P_J2] = j2
    row[P_RE] = require_positive("re_m", re_m, "m")
    row[P_OMEGA] = omega_rad_s
    return row


@dataclass
class Trajectory:
    """Result of :func:`simulate` for a batch of N bodies."""

    time_s: np.ndarray  #: (M,) output times
    states: np.ndarray  #: (N, M, N_STATE)
    outputs: np.ndarray  #: (N, M, N_CHANNELS), channels ``CHANNELS``
    status: np.ndarray  #: (N,) status codes
    messages: list = field(default_factory=list)  #: (N,) status messages

    def channel(self, name: str, body: int = 0) -> np.ndarray:
        """One output channel (SI) of one body over time."""
        return self.outputs[body, :, CH[name]]


def simulate(params, x0, duration_s: float, dt_s: float, output_dt_s: float,
             wind=None) -> Trajectory:
    """Propagate N bodies (rows of ``params`` / ``x0``; 1-D arrays are N = 1).

    ``output_dt_s`` must be a whole multiple of ``dt_s``; ``wind`` is ``None`` (still air)
    or ``(alt_m, east_m_s, north_m_s)`` sequences (see
    :func:`delta_sim.environment.wind.make_wind_table`).
    """
    p = np.atleast_2d(np.asarray(params, dtype=float))
    s0 = np.atleast_2d(np.asarray(x0, dtype=float))
    if p.shape[1] != N_PARAMS or s0.shape[1] != N_STATE or p.shape[0] != s0.shape[0]:
        raise InputError("params/x0", f"need (N, {N_PARAMS}) and (N, {N_STATE}), got "
                                      f"{p.shape} and {s0.shape}")
    dt = require_positive("dt_s", dt_s, "s")
    dur = require_nonnegative("duration_s", duration_s, "s")
    every = int(round(require_positive("output_dt_s", output_dt_s, "s") / dt))
    if every < 1 or abs(every * dt - output_dt_s) > 1e-9 * output_dt_s:
        raise InputError("output_dt_s", f"must be a whole multiple of dt_s = {dt} s, got {output_dt_s}")
    n_steps = int(round(dur / dt))
    if abs(n_steps * dt - dur) > 1e-9 * max(dur, dt):
        raise InputError("duration_s", f"must be a whole multiple of dt_s = {dt} s, got {dur}")
    if wind is None:
        wa, we, wn = np.zeros(1), np.zeros(1), np.zeros(1)
    else:
        wa, we, wn = make_wind_table(*wind)
    hist, status = integrate(np.ascontiguousarray(p), np.ascontiguousarray(s0), wa, we, wn,
                             dt, n_steps, every)
    outs = derived_outputs(hist, p, 0.0, every * dt, wa, we, wn)
    t = np.arange(hist.shape[1]) * (every * dt)
    return Trajectory(t, hist, outs, status, [STATUS_MESSAGES[int(c)] for c in status])


def rhs_function(params_row, wind=None):
    """``f(t, s) -> ds/dt`` for one body (for scipy's ``solve_ivp`` cross-checks)."""
    p = np.ascontiguousarray(params_row, dtype=float)
    if wind is None:
        wa, we, wn = np.zeros(1), np.zeros(1), np.zeros(1)
    else:
        wa, we, wn = make_wind_table(*wind)

    def f(t, s):
        out = np.empty(N_STATE)
        rhs(float(t), np.ascontiguousarray(s, dtype=float), p, wa, we, wn, out)
        return out

    return f
