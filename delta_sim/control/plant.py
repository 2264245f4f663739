"""Linearised launch-vehicle plant at one flight time, as python-control systems.

A :class:`PlantPoint` holds the numbers a linear pitch / yaw / roll analysis needs at one
time on the nominal trajectory; the builders turn it into :class:`control.StateSpace`
systems with named inputs, outputs and states, to be connected by signal name
(``control.interconnect``). SI units throughout; angles in radians. Derivation and sign
conventions: docs/control.md.

Pitch plane (yaw is identical for the axisymmetric vehicle), small perturbations about the
nominal trajectory, in the frame translating with the nominal acceleration, where every
particle sees the apparent field ``-a_x x`` (``a_x = (T - D_A)/M`` is the g-bar of
Eqs 1-6). Generalised coordinates: the lateral displacement z of the body point O that is
the whole vehicle's centre of mass with the slosh masses at rest, the attitude theta, and
each tank's first-mode slosh displacement eta_i relative to the tank (spring-mass analog,
paper Sec 2, Eqs 1-6 and the linear part of Eq 7). Kinetic energy
``1/2 m_r (zd + x_r thd)^2 + 1/2 I_r thd^2 + 1/2 sum m_i (zd + l_i thd + etad_i)^2`` with
``m_r x_r + sum m_i l_i = 0`` gives the symmetric mass matrix

    [ M        0         m_i    ] [zdd  ]
    [ 0        I         m_i l_i] [thdd ] = generalised forces
    [ m_i      m_i l_i   m_i    ] [etadd]

and the generalised forces (Lagrange; the field's potential ``a_x sum m x`` gives the
``a_x`` terms, the slosh "offset effect" of Eq 7):

    z:     (T - D_A) theta - T delta + N_alpha alpha
    theta: T l_g delta + l_cp N_alpha alpha + a_x sum m_i eta_i + M_q thd
    eta_i: m_i a_x theta - k_i eta_i - c_i etad_i,   k_i = m_i w_i^2, c_i = 2 m_i zeta_i w_i

with ``alpha = theta - (zd - v_wind)/V``, ``N_alpha = q S C_N_alpha``, ``l_g`` the gimbal
arm (c.m. minus gimbal station, > 0), ``l_cp`` the centre of pressure forward of the c.m.
(> 0: aerodynamically unstable), ``l_i`` the slosh-mass station forward of the c.m.,
``M_q = q S L^2 C_mq / (2 V)``. The same system is the standard slosh-coupled rigid-body
pitch model (e.g. Bryson, *Control of Spacecraft and Aircraft*, 1994, Sec 10.4; NASA
SP-8009 / SP-8031 form); positive gimbal angle delta gives a positive (nose-up) moment.

Roll: rigid roll inertia driven by the vehicle's roll-control effector (differential
gimbal of the engine cluster or an RCS, as ``roll_control`` in the vehicle file): a roll
torque with a first-order lag of the effector's bandwidth. Linear slosh does not couple
into roll (the rotary-slosh roll torque is a nonlinear effect the 6-DoF simulation carries).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import control as ct
import numpy as np

from delta_sim.errors import InputError


@dataclass(frozen=True)
class SloshModePoint:
    """First slosh mode of one tank at one flight time (paper Eqs 1-6)."""

    tank: str
    mass_kg: float  #: sloshing mass m_1 (Eq 3)
    omega_rad_s: float  #: open-loop natural frequency (Eq 1)
    zeta: float  #: damping ratio seen by a planar wave (zeta_r of the vehicle file)
    x_m: float  #: station of the slosh mass, m forward of the aft plane (h - l_1, docs/models.md)

    @property
    def freq_hz(self) -> float:
        return self.omega_rad_s / (2.0 * math.pi)


@dataclass(frozen=True)
class PlantPoint:
    """Everything the linear analysis needs at one flight time. SI units, radians.

    Mass and inertia are the whole vehicle's with the slosh masses counted as point masses
    at their rest stations (the c.m. ``cm_x_m`` is then the point O of the model).
    """

    t_s: float
    mass_kg: float
    inertia_pitch_kg_m2: float  #: about the c.m., slosh masses included as point masses
    inertia_roll_kg_m2: float
    cm_x_m: float  #: station of the c.m., m forward of the aft plane
    thrust_n: float
    axial_accel_m_s2: float  #: a_x = (T - D_A) / M, the g-bar of Eqs 1-6
    gimbal_x_m: float
    q_pa: float  #: dynamic pressure
    velocity_m_s: float  #: air-relative speed
    mach: float
    ref_area_m2: float
    ref_length_m: float
    cn_alpha_per_rad: float
    xcp_m: float  #: centre-of-pressure station
    cmq_per_rad: float  #: pitch damping derivative (<= 0)
    actuator_bandwidth_rad_s: float
    gimbal_limit_rad: float
    gimbal_rate_limit_rad_s: float
    roll_bandwidth_rad_s: float
    roll_torque_limit_n_m: float
    #: second-order actuator damping ratio; None: first-order lag at the bandwidth
    actuator_damping: float | None = None
    #: first-order sensor (rate gyro / navigation) bandwidth; inf: ideal sensors
    sensor_bandwidth_rad_s: float = math.inf
    slosh: tuple[SloshModePoint, ...] = ()

    # -- derived rigid-body numbers -------------------------------------------------------
    @property
    def gimbal_arm_m(self) -> float:
        """l_g: c.m. forward of the gimbal, m."""
        return self.cm_x_m - self.gimbal_x_m

    @property
    def cp_arm_m(self) -> float:
        """l_cp: centre of pressure forward of the c.m., m (> 0: aerodynamically unstable)."""
        return self.xcp_m - self.cm_x_m

    @property
    def normal_force_slope_n_per_rad(self) -> float:
        """N_alpha = q S C_N_alpha, N/rad."""
        return self.q_pa * self.ref_area_m2 * self.cn_alpha_per_rad

    @property
    def mu_alpha(self) -> float:
        """Aerodynamic moment coefficient N_alpha l_cp / I, 1/s^2 (> 0: unstable)."""
        return self.normal_force_slope_n_per_rad * self.cp_arm_m / self.inertia_pitch_kg_m2

    @property
    def mu_c(self) -> float:
        """Control moment coefficient T l_g / I, 1/s^2 per rad of gimbal."""
        return self.thrust_n * self.gimbal_arm_m / self.inertia_pitch_kg_m2

    @property
    def pitch_damping_n_m_s(self) -> float:
        """M_q = q S L^2 C_mq / (2 V), N m s/rad (<= 0)."""
        if self.velocity_m_s <= 0.0:
            return 0.0
        return (self.q_pa * self.ref_area_m2 * self.ref_length_m**2 * self.cmq_per_rad
                / (2.0 * self.velocity_m_s))

    def with_slosh_damping(self, zeta: float, tank: str | None = None) -> "PlantPoint":
        """The same point with the slosh damping ratio of ``tank`` (all tanks if None) set."""
        if not (0.0 <= zeta < 1.0):
            raise InputError("slosh_damping", f"must be a damping ratio in [0, 1), got {zeta!r}")
        modes = tuple(replace(m, zeta=float(zeta)) if tank in (None, m.tank) else m
                      for m in self.slosh)
        return replace(self, slosh=modes)

    def without_slosh(self) -> "PlantPoint":
        """Slosh masses frozen at their stations (mass and inertia unchanged)."""
        return replace(self, slosh=())


def validate_plant_point(pp: PlantPoint) -> PlantPoint:
    """Raise InputError for non-physical numbers (named by field)."""
    for name in ("mass_kg", "inertia_pitch_kg_m2", "inertia_roll_kg_m2", "thrust_n",
                 "axial_accel_m_s2", "actuator_bandwidth_rad_s", "roll_bandwidth_rad_s",
                 "ref_area_m2", "ref_length_m"):
        v = getattr(pp, name)
        if not (v > 0.0 and math.isfinite(v)):
            raise InputError(name, f"must be finite and > 0, got {v!r}")
    if not pp.gimbal_arm_m > 0.0:
        raise InputError("gimbal_x_m", f"the gimbal ({pp.gimbal_x_m:g} m) must be aft of the "
                         f"c.m. ({pp.cm_x_m:g} m)")
    if pp.q_pa < 0.0 or pp.velocity_m_s < 0.0:
        raise InputError("q_pa", "dynamic pressure and velocity must be >= 0")
    if sum(m.mass_kg for m in pp.slosh) >= pp.mass_kg:
        raise InputError("slosh", "the slosh masses exceed the vehicle mass")
    for m in pp.slosh:
        if not (m.mass_kg > 0.0 and m.omega_rad_s > 0.0 and 0.0 <= m.zeta < 1.0):
            raise InputError(f"slosh.{m.tank}", f"needs mass > 0, omega > 0, 0 <= zeta < 1: {m}")
    return pp


# --------------------------------------------------------------------------------------
# Pitch-plane rigid body + slosh
# --------------------------------------------------------------------------------------

def pitch_state_names(pp: PlantPoint, axis: str = "pitch") -> list[str]:
    """State names of :func:`rigid_body_pitch` in order."""
    att, rate, drift = axis_signal_names(axis)
    names = [att, rate, drift]
    names += [f"eta_{m.tank}_m" for m in pp.slosh]
    names += [f"etadot_{m.tank}_m_s" for m in pp.slosh]
    return names


def axis_signal_names(axis: str) -> tuple[str, str, str]:
    """(attitude, body rate, drift rate) signal names of the pitch or yaw plane."""
    if axis == "pitch":
        return "theta_rad", "q_rad_s", "zdot_m_s"
    if axis == "yaw":
        return "psi_rad", "r_rad_s", "ydot_m_s"
    raise InputError("axis", f"must be 'pitch' or 'yaw', got {axis!r}")


def rigid_body_pitch_matrices(pp: PlantPoint) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) of the slosh-coupled rigid body; states as :func:`pitch_state_names`,
    inputs ``(delta_rad, v_wind_m_s)``. See the module docstring for the equations."""
    validate_plant_point(pp)
    n = len(pp.slosh)
    M, I, ax, T = pp.mass_kg, pp.inertia_pitch_kg_m2, pp.axial_accel_m_s2, pp.thrust_n
    m = np.array([s.mass_kg for s in pp.slosh])
    w = np.array([s.omega_rad_s for s in pp.slosh])
    zeta = np.array([s.zeta for s in pp.slosh])
    li = np.array([s.x_m for s in pp.slosh]) - pp.cm_x_m
    Na = pp.normal_force_slope_n_per_rad
    # N s/m; 0 at rest (V = 0, the air-relative speed: still air, no drift-induced angle of attack)
    NaV = Na / pp.velocity_m_s if pp.velocity_m_s > 0.0 else 0.0
    lcp, lg, Mq = pp.cp_arm_m, pp.gimbal_arm_m, pp.pitch_damping_n_m_s
    D_A = T - M * ax  # axial aerodynamic force

    # generalised coordinates g = (z, theta, eta_1..n); state x = (theta, q, zdot, eta, etadot)
    ng = 2 + n
    Mm = np.zeros((ng, ng))
    Mm[0, 0], Mm[1, 1] = M, I
    Mm[0, 2:], Mm[2:, 0] = m, m
    Mm[1, 2:], Mm[2:, 1] = m * li, m * li
    Mm[2:, 2:] = np.diag(m)
    # generalised force = Fx @ x + Fu @ u
    nx = 3 + 2 * n
    ith, iq, izd = 0, 1, 2
    ieta = np.arange(3, 3 + n)
    ietad = np.arange(3 + n, 3 + 2 * n)
    Fx = np.zeros((ng, nx))
    Fu = np.zeros((ng, 2))
    # z equation
    Fx[0, ith] = (T - D_A) + Na
    Fx[0, izd] = -NaV
    Fu[0, 0] = -T
    Fu[0, 1] = NaV
    # theta equation
    Fx[1, ith] = lcp * Na
    Fx[1, izd] = -lcp * NaV
    Fx[1, iq] = Mq
    Fx[1, ieta] = ax * m
    Fu[1, 0] = T * lg
    Fu[1, 1] = lcp * NaV
    # slosh equations
    for i in range(n):
        Fx[2 + i, ith] = m[i] * ax
        Fx[2 + i, ieta[i]] = -m[i] * w[i] ** 2
        Fx[2 + i, ietad[i]] = -2.0 * m[i] * zeta[i] * w[i]
    Minv = np.linalg.inv(Mm)
    acc_x, acc_u = Minv @ Fx, Minv @ Fu  # rows: zdd, thdd, etadd
    A = np.zeros((nx, nx))
    B = np.zeros((nx, 2))
    A[ith, iq] = 1.0
    A[iq], B[iq] = acc_x[1], acc_u[1]
    A[izd], B[izd] = acc_x[0], acc_u[0]
    for i in range(n):
        A[ieta[i], ietad[i]] = 1.0
        A[ietad[i]], B[ietad[i]] = acc_x[2 + i], acc_u[2 + i]
    return A, B


def rigid_body_pitch(pp: PlantPoint, axis: str = "pitch", name: str | None = None) -> ct.StateSpace:
    """Slosh-coupled rigid body in the pitch (or yaw) plane.

    Inputs ``delta_rad`` (actual gimbal angle) and ``v_wind_m_s`` (lateral wind); outputs
    the attitude, rate, drift rate, angle of attack and the slosh displacements. The yaw
    plane uses the same equations (axisymmetric vehicle) with names ``psi_rad``,
    ``r_rad_s``, ``ydot_m_s``; its gimbal input is ``delta_<axis>_rad``.
    """
    A, B = rigid_body_pitch_matrices(pp)
    states = pitch_state_names(pp, axis)
    att, rate, drift = axis_signal_names(axis)
    nx = A.shape[0]
    alpha_row = np.zeros(nx)
    alpha_row[0] = 1.0
    alpha_row[2] = -1.0 / pp.velocity_m_s if pp.velocity_m_s > 0 else 0.0
    C = np.vstack([np.eye(nx)[:3], alpha_row[None, :], np.eye(nx)[3:3 + len(pp.slosh)]])
    D = np.zeros((C.shape[0], 2))
    if pp.velocity_m_s > 0:
        D[3, 1] = 1.0 / pp.velocity_m_s
    outputs = [att, rate, drift, f"alpha_{axis}_rad"] + [f"eta_{m.tank}_m" for m in pp.slosh]
    return ct.ss(A, B, C, D, inputs=[delta_name(axis), f"v_wind_{axis}_m_s"], outputs=outputs,
                 states=states, name=name or f"{axis}_body")


def delta_name(axis: str) -> str:
    """Signal name of the actual gimbal angle of an axis."""
    return "delta_rad" if axis == "pitch" else f"delta_{axis}_rad"


def delta_cmd_name(axis: str) -> str:
    """Signal name of the commanded gimbal angle of an axis (the actuator input)."""
    return "delta_cmd_rad" if axis == "pitch" else f"delta_{axis}_cmd_rad"


def tvc_actuator(pp: PlantPoint, axis: str = "pitch", name: str | None = None) -> ct.StateSpace:
    """Thrust-vector-control actuator from the commanded to the actual gimbal angle.

    First order ``delta' = w_a (delta_cmd - delta)`` at the actuator bandwidth when
    ``pp.actuator_damping`` is None, else second order with natural frequency w_a and that
    damping. Position and rate limits are nonlinear (the 6-DoF simulation applies them);
    :mod:`delta_sim.control.stability` reports the commanded gimbal per unit attitude error.
    """
    wa = pp.actuator_bandwidth_rad_s
    u, y = delta_cmd_name(axis), delta_name(axis)
    if pp.actuator_damping is None:
        return ct.ss([[-wa]], [[wa]], [[1.0]], [[0.0]], inputs=[u], outputs=[y],
                     states=[f"{y}_act"], name=name or f"{axis}_actuator")
    za = pp.actuator_damping
    return ct.ss([[0.0, 1.0], [-wa * wa, -2.0 * za * wa]], [[0.0], [wa * wa]], [[1.0, 0.0]], [[0.0]],
                 inputs=[u], outputs=[y], states=[f"{y}_act", f"{y}_act_rate"],
                 name=name or f"{axis}_actuator")


def sensors(pp: PlantPoint, axis: str = "pitch", name: str | None = None) -> ct.StateSpace:
    """Attitude and rate measurement: ideal, or a first-order lag at the sensor bandwidth."""
    att, rate, _ = axis_signal_names(axis)
    inputs = [att, rate]
    outputs = [att.replace("_rad", "_meas_rad"), rate.replace("_rad_s", "_meas_rad_s")]
    ws = pp.sensor_bandwidth_rad_s
    if math.isinf(ws):
        return ct.ss(np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((2, 0)), np.eye(2),
                     inputs=inputs, outputs=outputs, name=name or f"{axis}_sensors")
    if not ws > 0.0:
        raise InputError("sensor_bandwidth_rad_s", f"must be > 0 or inf, got {ws!r}")
    return ct.ss(-ws * np.eye(2), ws * np.eye(2), np.eye(2), np.zeros((2, 2)), inputs=inputs,
                 outputs=outputs, states=[o + "_filt" for o in outputs], name=name or f"{axis}_sensors")


def pitch_plant(pp: PlantPoint, axis: str = "pitch", slosh: bool = True) -> ct.StateSpace:
    """Actuator + slosh-coupled rigid body + sensors, connected by signal name.

    Inputs ``delta_cmd_rad`` and ``v_wind_m_s``; outputs the measured attitude and rate
    (``theta_meas_rad``, ``q_meas_rad_s``) and the body outputs of :func:`rigid_body_pitch`.
    ``slosh=False`` freezes the slosh masses at their stations.
    """
    p = pp if slosh else pp.without_slosh()
    body = rigid_body_pitch(p, axis)
    act = tvc_actuator(p, axis)
    sen = sensors(p, axis)
    outs = list(sen.output_labels) + list(body.output_labels)
    return ct.interconnect([act, body, sen], inplist=[delta_cmd_name(axis), f"v_wind_{axis}_m_s"],
                           outlist=outs, inputs=[delta_cmd_name(axis), f"v_wind_{axis}_m_s"], outputs=outs, check_unused=False,
                           name=f"{axis}_plant")


def roll_plant(pp: PlantPoint) -> ct.StateSpace:
    """Rigid roll: ``phi' = p``, ``I_x p' = L``, ``L' = w_r (L_cmd - L)`` (effector lag).

    Input ``roll_torque_cmd_n_m``; outputs ``phi_rad``, ``p_rad_s``.
    """
    Ix, wr = pp.inertia_roll_kg_m2, pp.roll_bandwidth_rad_s
    A = [[0.0, 1.0, 0.0], [0.0, 0.0, 1.0 / Ix], [0.0, 0.0, -wr]]
    B = [[0.0], [0.0], [wr]]
    C = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]
    return ct.ss(A, B, C, np.zeros((2, 1)), inputs=["roll_torque_cmd_n_m"],
                 outputs=["phi_rad", "p_rad_s"], states=["phi_rad", "p_rad_s", "roll_torque_n_m"],
                 name="roll_plant")
