"""The one declaration of every record the compiled flight core exchanges.

The compiled kernels (:mod:`delta_sim.dynamics.vehicle_rhs`, :mod:`delta_sim.dynamics.propagate`)
read and write plain float arrays. Each array's layout is declared here, once, as a
:class:`Record` of :class:`Field` s (name, unit, width, meaning); everything else derives from it:

* the integer column constants the kernels index with (``P_M_S``, ``TP_RADIUS``, ``POS``,
  ``DG_ALT`` ...), written below as ``NAME = RECORD.at("field")`` (no names made through
  ``globals()``; ``tests/test_kernel_interface.py`` checks that every field has its constant
  and every constant its field);
* the named views Python code uses (:class:`StateLayout`, :func:`channel_columns`) and the
  public channel names with their units;
* the compiled signatures (:data:`PROPAGATE_SIGNATURE`, :data:`RHS_SIGNATURE`, from which
  :mod:`delta_sim.dynamics.precompile` builds numba types, and which the tests compare with the
  kernels' Python signatures and with what a flight compiles).

A new vehicle parameter is one :class:`Field` line in :data:`VEHICLE` plus its constant here,
the line of :func:`delta_sim.vehicle.arrays.compile_batch` that fills it, and its use in the
kernel. This module is at the bottom of the package's layers: it imports nothing from it.

Units: SI; ``"1"`` marks a dimensionless number, ``"flag"`` a 0/1 switch stored as a float,
``"count"`` an integer stored as a float.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable, Optional


@dataclass(frozen=True)
class Field:
    """One named entry of a record: ``width`` consecutive floats in ``unit``."""

    name: str
    unit: str
    doc: str
    width: int = 1
    #: public channel name of a recorded diagnostic (None: not a channel of its own)
    channel: Optional[str] = None


class Record:
    """An ordered list of fields laid out back to back in a float array."""

    def __init__(self, name: str, fields: Iterable[Field], doc: str = ""):
        self.name = name
        self.doc = doc
        self.fields = tuple(fields)
        self._offset = {}
        o = 0
        for f in self.fields:
            if f.name in self._offset:
                raise ValueError(f"{name}: field {f.name!r} declared twice")
            if f.width < 1:
                raise ValueError(f"{name}.{f.name}: width must be >= 1")
            self._offset[f.name] = o
            o += f.width
        self.size = o

    def at(self, name: str) -> int:
        """Offset of field ``name``."""
        return self._offset[name]

    def slice(self, name: str) -> slice:
        f = self.field(name)
        return slice(self._offset[name], self._offset[name] + f.width)

    def field(self, name: str) -> Field:
        for f in self.fields:
            if f.name == name:
                return f
        raise KeyError(f"{self.name} has no field {name!r}")

    def names(self) -> tuple[str, ...]:
        return tuple(f.name for f in self.fields)

    def __len__(self) -> int:
        return self.size

    def __repr__(self) -> str:
        return f"Record({self.name!r}, {len(self.fields)} fields, size {self.size})"


# =============================================================================================
# Continuous state of one vehicle (X rows): rigid body, actuators, then one block per tank
# =============================================================================================
STATE = Record("state", [
    Field("pos", "m", "position of the rigid-body centre of mass, ECI (ECI = ECEF at t = 0)", 3),
    Field("vel", "m/s", "inertial velocity of the structure's point at that c.m., ECI axes (with the "
          "variable-mass terms the c.m. itself moves at vel + C cdot: docs/vehicle_variable_mass.md)", 3),
    Field("quat", "1", "attitude quaternion body -> ECI, scalar first", 4),
    Field("rate", "rad/s", "body angular velocity w.r.t. inertial space, body axes", 3),
    Field("gimbal_pitch", "rad", "engine gimbal angle, pitch (actuator output)"),
    Field("gimbal_yaw", "rad", "engine gimbal angle, yaw (actuator output)"),
    Field("roll_torque", "N m", "roll-control torque (actuator output)"),
])
TANK_STATE = Record("tank state (one block per tank, after STATE)", [
    Field("mass", "kg", "liquid in the tank"),
    Field("y", "m", "slosh-mass displacement from its rest point, body y"),
    Field("z", "m", "slosh-mass displacement from its rest point, body z"),
    Field("yd", "m/s", "its velocity, body y"),
    Field("zd", "m/s", "its velocity, body z"),
])
POS = STATE.at("pos")
VEL = STATE.at("vel")
QUAT = STATE.at("quat")
RATE = STATE.at("rate")
GIMBAL_PITCH = STATE.at("gimbal_pitch")
GIMBAL_YAW = STATE.at("gimbal_yaw")
ROLL_TORQUE = STATE.at("roll_torque")
TANK0 = STATE.size
TANK_BLOCK = TANK_STATE.size
T_MASS = TANK_STATE.at("mass")
T_Y = TANK_STATE.at("y")
T_Z = TANK_STATE.at("z")
T_YD = TANK_STATE.at("yd")
T_ZD = TANK_STATE.at("zd")

#: public names of the state elements (channels of a flight result)
STATE_CHANNELS = ("eci_x_m", "eci_y_m", "eci_z_m", "eci_vx_m_s", "eci_vy_m_s", "eci_vz_m_s",
                  "q0", "q1", "q2", "q3", "roll_rate_rad_s", "pitch_rate_rad_s", "yaw_rate_rad_s",
                  "gimbal_pitch_rad", "gimbal_yaw_rad", "roll_torque_n_m")
#: per tank, as ``tank.<name>.<channel>``
TANK_STATE_CHANNELS = ("liquid_mass_kg", "y_m", "z_m", "ydot_m_s", "zdot_m_s")


def n_states(n_tanks: int) -> int:
    """Length of one vehicle's continuous state."""
    return TANK0 + TANK_BLOCK * n_tanks


def tank_index(k: int, offset: int) -> int:
    """Index in the state of ``offset`` (``T_*``) of tank ``k``."""
    return TANK0 + TANK_BLOCK * k + offset


@dataclass(frozen=True)
class StateLayout:
    """Named slices of the state vector for a vehicle with the given tanks."""

    tanks: tuple[str, ...]

    @property
    def size(self) -> int:
        return n_states(len(self.tanks))

    @property
    def pos(self) -> slice:
        return STATE.slice("pos")

    @property
    def vel(self) -> slice:
        return STATE.slice("vel")

    @property
    def quat(self) -> slice:
        return STATE.slice("quat")

    @property
    def rate(self) -> slice:
        return STATE.slice("rate")

    @property
    def gimbal(self) -> slice:
        return slice(GIMBAL_PITCH, GIMBAL_YAW + 1)

    @property
    def roll_torque(self) -> int:
        return ROLL_TORQUE

    def tank_mass(self, name: str) -> int:
        return tank_index(self.tanks.index(name), T_MASS)

    def slosh(self, name: str) -> slice:
        """(y, z, ydot, zdot) of the named tank's slosh mass."""
        i = tank_index(self.tanks.index(name), T_Y)
        return slice(i, i + 4)

    def names(self) -> list[str]:
        """One descriptive name (with unit) per state element."""
        out = list(STATE_CHANNELS)
        for t in self.tanks:
            out += [f"tank.{t}.{c}" for c in TANK_STATE_CHANNELS]
        return out


# =============================================================================================
# Flight-computer (discrete) state (DISC rows): held commands, last errors, autopilot states
# =============================================================================================
DISC = Record("flight-computer state", [
    Field("cmd_pitch", "rad", "gimbal pitch command held", channel="gimbal_pitch_cmd_rad"),
    Field("cmd_yaw", "rad", "gimbal yaw command held", channel="gimbal_yaw_cmd_rad"),
    Field("cmd_roll", "N m", "roll torque command held", channel="roll_torque_cmd_n_m"),
    Field("err_roll", "rad", "attitude error at the last sample, body x", channel="attitude_error_roll_rad"),
    Field("err_pitch", "rad", "attitude error, body y", channel="attitude_error_pitch_rad"),
    Field("err_yaw", "rad", "attitude error, body z", channel="attitude_error_yaw_rad"),
    # closed-loop upper-stage guidance (GUID_UPFG only): the steering the guidance cycle
    # (delta_sim.ascent, between compiled chunks) last wrote, evaluated at every sample
    Field("upfg_guid", "mixed", "UPFG steering: lambda (3), lambda_dot (3), t_lambda, t_go "
          "(delta_sim.guidance.upfg.GUIDANCE_LEN)", 8),
    Field("t_cut", "s", "engine cut-off time: the flight ends there with a shortened last step; inf: none"),
    Field("steer_dir", "1", "the thrust direction last commanded (rate-limited), ECI; 0: none yet", 3),
    Field("steer_t", "s", "the time it was commanded"),
], doc="followed by 2 nx autopilot states (current, then the next sample's scratch)")
D_CMD_PITCH = DISC.at("cmd_pitch")
D_CMD_YAW = DISC.at("cmd_yaw")
D_CMD_ROLL = DISC.at("cmd_roll")
D_ERR_ROLL = DISC.at("err_roll")
D_ERR_PITCH = DISC.at("err_pitch")
D_ERR_YAW = DISC.at("err_yaw")
D_UPFG_GUID = DISC.at("upfg_guid")
D_T_CUT = DISC.at("t_cut")
D_STEER_DIR = DISC.at("steer_dir")
D_STEER_T = DISC.at("steer_t")
D_X0 = DISC.size  #: first autopilot state
#: the leading DISC fields that have a channel are recorded (the held commands and errors)
DISC_RECORDED = sum(1 for f in DISC.fields if f.channel)
assert all(f.channel for f in DISC.fields[:DISC_RECORDED]), "recorded DISC fields must lead the record"
#: the error vector the autopilot reads: (e_roll, e_pitch, e_yaw, p, q, r), rad and rad/s
N_AP_IN = 6
#: the autopilot outputs: (gimbal pitch rad, gimbal yaw rad, roll torque N m)
N_AP_OUT = 3

# =============================================================================================
# Vehicle scalars (P rows)
# =============================================================================================
VEHICLE = Record("vehicle parameters", [
    # structure (every rigid lump combined), about its own c.m., body axes
    Field("m_s", "kg", "structure mass"),
    Field("x_s", "m", "structure c.m. station"),
    Field("ixx_s", "kg m^2", "structure roll inertia"),
    Field("iyy_s", "kg m^2", "structure pitch inertia"),
    Field("izz_s", "kg m^2", "structure yaw inertia"),
    Field("ixy_s", "kg m^2", "product of inertia int x y dm (enters the tensor as -Ixy)"),
    Field("iyz_s", "kg m^2", "product of inertia int y z dm"),
    Field("izx_s", "kg m^2", "product of inertia int z x dm"),
    # propulsion and actuators
    Field("t_vac", "N", "vacuum thrust at throttle 1"),
    Field("isp_g0", "m/s", "vacuum effective exhaust velocity Isp g0"),
    Field("a_exit", "m^2", "nozzle exit area (back-pressure loss)"),
    Field("x_gimbal", "m", "gimbal station"),
    Field("gimbal_lim", "rad", "gimbal angle limit"),
    Field("gimbal_rate", "rad/s", "gimbal rate limit"),
    Field("act_bw", "rad/s", "gimbal actuator bandwidth"),
    Field("roll_lim", "N m", "roll-control torque limit"),
    Field("roll_bw", "rad/s", "roll-control bandwidth"),
    # aerodynamics
    Field("s_ref", "m^2", "reference area"),
    Field("l_ref", "m", "reference length: the chord of the pitch-damping moment"),
    Field("b_ref", "m", "reference span of the roll and yaw damping moments"),
    Field("cmq", "1/rad", "pitch damping dCm/d(q c/2V)"),
    Field("clp", "1/rad", "roll damping dCl/d(p b/2V)"),
    Field("clr", "1/rad", "dCl/d(r b/2V)"),
    Field("cnp", "1/rad", "dCn/d(p b/2V)"),
    Field("cnr", "1/rad", "yaw damping dCn/d(r b/2V)"),
    Field("cd", "1", "drag coefficient along the air-relative velocity (added to the C_A table)"),
    Field("v_floor", "m/s", "airspeed floor in the non-dimensional damping rates"),
    Field("damp_wrt_air", "flag", "1: damping acts on the rates relative to the air mass"),
    # table sizes
    Field("n_aero", "count", "rows used of the aero table"),
    Field("n_thr", "count", "rows of the throttle table"),
    Field("n_wind", "count", "rows of the wind table (0: still air)"),
    Field("n_pitch", "count", "rows of the pitch-program table"),
    Field("n_man", "count", "manoeuvres"),
    Field("n_tanks", "count", "tanks"),
    # guidance
    Field("guid_mode", "count", "0 gravity turn, 1 pitch table, 2 none (hold the initial attitude), 3 UPFG"),
    Field("t_rise", "s", "vertical rise"),
    Field("kick", "rad", "pitch kick"),
    Field("t_kick", "s", "kick duration"),
    Field("ql0", "1", "reference attitude quaternion body -> ECI at t = 0, q0"),
    Field("ql1", "1", "q1"),
    Field("ql2", "1", "q2"),
    Field("ql3", "1", "q3"),
    Field("up_x", "1", "launch vertical, ECI x"),
    Field("up_y", "1", "launch vertical, ECI y"),
    Field("up_z", "1", "launch vertical, ECI z"),
    Field("dr_x", "1", "downrange, ECI x"),
    Field("dr_y", "1", "downrange, ECI y"),
    Field("dr_z", "1", "downrange, ECI z"),
    # environment switches and constants
    Field("gravity", "flag", "1: J2 gravitation"),
    Field("aero", "flag", "1: aerodynamic loads"),
    Field("thrust", "flag", "1: thrust"),
    Field("earth_rate", "rad/s", "rotation rate of the Earth and its atmosphere"),
    Field("gm", "m^3/s^2", "gravitational parameter"),
    Field("j2", "1", "J2 zonal coefficient"),
    Field("re", "m", "J2 reference radius"),
    # flight computer and limits
    Field("ap_nx", "count", "autopilot states"),
    Field("ap_nsched", "count", "autopilot schedule points"),
    Field("att_err_max", "rad", "attitude error that ends the flight (loss of control); inf: none"),
    Field("alt_floor", "m", "altitude below which the flight ends after t = 1 s"),
    # closed-loop guidance to orbit (GUID_UPFG): the attitude about the thrust direction
    Field("roll_ref", "1", "ECI direction the body y axis is kept nearest to (UPFG attitude)", 3),
    Field("steer_rate", "rad/s", "largest rate of the commanded thrust direction (UPFG attitude)"),
    # dynamics switches
    Field("variable_mass", "flag", "1: variable-mass terms (jet damping, jet and feed-flow Coriolis, "
          "c.m. motion through the structure; docs/vehicle_variable_mass.md)"),
])
P_M_S = VEHICLE.at("m_s")
P_X_S = VEHICLE.at("x_s")
P_IXX_S = VEHICLE.at("ixx_s")
P_IYY_S = VEHICLE.at("iyy_s")
P_IZZ_S = VEHICLE.at("izz_s")
P_IXY_S = VEHICLE.at("ixy_s")
P_IYZ_S = VEHICLE.at("iyz_s")
P_IZX_S = VEHICLE.at("izx_s")
P_T_VAC = VEHICLE.at("t_vac")
P_ISP_G0 = VEHICLE.at("isp_g0")
P_A_EXIT = VEHICLE.at("a_exit")
P_X_GIMBAL = VEHICLE.at("x_gimbal")
P_GIMBAL_LIM = VEHICLE.at("gimbal_lim")
P_GIMBAL_RATE = VEHICLE.at("gimbal_rate")
P_ACT_BW = VEHICLE.at("act_bw")
P_ROLL_LIM = VEHICLE.at("roll_lim")
P_ROLL_BW = VEHICLE.at("roll_bw")
P_S_REF = VEHICLE.at("s_ref")
P_L_REF = VEHICLE.at("l_ref")
P_B_REF = VEHICLE.at("b_ref")
P_CMQ = VEHICLE.at("cmq")
P_CLP = VEHICLE.at("clp")
P_CLR = VEHICLE.at("clr")
P_CNP = VEHICLE.at("cnp")
P_CNR = VEHICLE.at("cnr")
P_CD = VEHICLE.at("cd")
P_V_FLOOR = VEHICLE.at("v_floor")
P_DAMP_WRT_AIR = VEHICLE.at("damp_wrt_air")
P_N_AERO = VEHICLE.at("n_aero")
P_N_THR = VEHICLE.at("n_thr")
P_N_WIND = VEHICLE.at("n_wind")
P_N_PITCH = VEHICLE.at("n_pitch")
P_N_MAN = VEHICLE.at("n_man")
P_N_TANKS = VEHICLE.at("n_tanks")
P_GUID_MODE = VEHICLE.at("guid_mode")
P_T_RISE = VEHICLE.at("t_rise")
P_KICK = VEHICLE.at("kick")
P_T_KICK = VEHICLE.at("t_kick")
P_QL0 = VEHICLE.at("ql0")
P_QL1 = VEHICLE.at("ql1")
P_QL2 = VEHICLE.at("ql2")
P_QL3 = VEHICLE.at("ql3")
P_UP_X = VEHICLE.at("up_x")
P_UP_Y = VEHICLE.at("up_y")
P_UP_Z = VEHICLE.at("up_z")
P_DR_X = VEHICLE.at("dr_x")
P_DR_Y = VEHICLE.at("dr_y")
P_DR_Z = VEHICLE.at("dr_z")
P_GRAVITY = VEHICLE.at("gravity")
P_AERO = VEHICLE.at("aero")
P_THRUST = VEHICLE.at("thrust")
P_EARTH_RATE = VEHICLE.at("earth_rate")
P_GM = VEHICLE.at("gm")
P_J2 = VEHICLE.at("j2")
P_RE = VEHICLE.at("re")
P_AP_NX = VEHICLE.at("ap_nx")
P_AP_NSCHED = VEHICLE.at("ap_nsched")
P_ATT_ERR_MAX = VEHICLE.at("att_err_max")
P_ALT_FLOOR = VEHICLE.at("alt_floor")
P_ROLL_REF = VEHICLE.at("roll_ref")
P_STEER_RATE = VEHICLE.at("steer_rate")
P_VARIABLE_MASS = VEHICLE.at("variable_mass")
NP = VEHICLE.size

#: guidance modes (``P_GUID_MODE``)
GUID_GRAVITY_TURN = 0
GUID_TABLE = 1
GUID_NONE = 2
GUID_UPFG = 3  #: closed-loop upper-stage guidance: body x along UPFG's thrust direction

# =============================================================================================
# Per-tank scalars (TP rows)
# =============================================================================================
TANK = Record("tank parameters", [
    Field("radius", "m", "tank radius a"),
    Field("bottom_x", "m", "station of the tank bottom"),
    Field("density", "kg/m^3", "liquid density"),
    Field("residual", "kg", "unusable liquid"),
    Field("zeta_r", "1", "radial damping ratio (< 0: smooth wall, Eqs 28-29)"),
    Field("zeta_t", "1", "tangential damping ratio (< 0: smooth wall)"),
    Field("sw_coef", "s^-1/2 m^-3/4 ...", "2 pi / (5.23 nu^(1/2) a^(-3/4)): Eq 28's factor, inverted, times 2 pi"),
    Field("alpha", "s", "Bauer's nonlinear spring parameter"),
    Field("fscale", "1", "slosh frequency scale"),
    Field("mscale", "1", "slosh mass scale"),
    Field("flow_frac", "1", "fraction of the engine mass flow drawn from this tank"),
    Field("omega_fix", "rad/s", "> 0: fixed slosh frequency instead of Eq 1"),
    Field("gbar_fix", "m/s^2", "> 0: fixed model gbar instead of the flight's axial acceleration"),
    Field("shaped", "flag", "1: modal parameters from the tank's SHAPE_TABLE (TT), 0: flat-cylinder closed forms"),
    Field("n_rows", "count", "rows of the tank's SHAPE_TABLE"),
    Field("barrel_lo", "m", "fill height where the barrel starts (above the bottom dome)"),
    Field("barrel_hi", "m", "fill height where the barrel ends (below the top dome)"),
])
TP_RADIUS = TANK.at("radius")
TP_BOTTOM_X = TANK.at("bottom_x")
TP_DENSITY = TANK.at("density")
TP_RESIDUAL = TANK.at("residual")
TP_ZETA_R = TANK.at("zeta_r")
TP_ZETA_T = TANK.at("zeta_t")
TP_SW_COEF = TANK.at("sw_coef")
TP_ALPHA = TANK.at("alpha")
TP_FSCALE = TANK.at("fscale")
TP_MSCALE = TANK.at("mscale")
TP_FLOW_FRAC = TANK.at("flow_frac")
TP_OMEGA_FIX = TANK.at("omega_fix")
TP_GBAR_FIX = TANK.at("gbar_fix")
TP_SHAPED = TANK.at("shaped")
TP_N_ROWS = TANK.at("n_rows")
TP_BARREL_LO = TANK.at("barrel_lo")
TP_BARREL_HI = TANK.at("barrel_hi")
NTP = TANK.size

#: modal table of a shaped tank (TT rows, one table per tank, strictly increasing volume):
#: the first antisymmetric mode of the potential-flow eigenproblem at each fill
#: (delta_sim.slosh.eigen; built by delta_sim.vehicle.tank_tables); the flight interpolates it
#: linearly in the liquid volume
SHAPE_TABLE = Record("shaped-tank modal table row", [
    Field("volume", "m^3", "liquid volume (the interpolation key)"),
    Field("fill", "m", "fill height from the tank's lowest point"),
    Field("surface_r", "m", "free-surface radius"),
    Field("mass_vol", "m^3", "slosh mass / density (tabulated as a volume: constant in a deep barrel, "
          "so linear interpolation is exact there, where the mass fraction varies as 1/h)"),
    Field("mass_h", "m", "slosh-mass height above the lowest point (force and moment matched)"),
    Field("length", "m", "pendulum length L = g / omega^2 (omega = sqrt(gbar / L))"),
    Field("cm_h", "m", "the liquid's centre-of-mass height (the fixed mass is placed to keep it)"),
    Field("inertia_per_kg", "m^2", "the liquid's pitch inertia about its own c.m. per kg"),
    Field("damp_factor", "1", "smooth-wall damping / Eq 28's (the wetted boundary's Stokes layer)"),
])
ST_VOLUME = SHAPE_TABLE.at("volume")
ST_FILL = SHAPE_TABLE.at("fill")
ST_SURFACE_R = SHAPE_TABLE.at("surface_r")
ST_MASS_VOL = SHAPE_TABLE.at("mass_vol")
ST_MASS_H = SHAPE_TABLE.at("mass_h")
ST_LENGTH = SHAPE_TABLE.at("length")
ST_CM_H = SHAPE_TABLE.at("cm_h")
ST_INERTIA_PER_KG = SHAPE_TABLE.at("inertia_per_kg")
ST_DAMP_FACTOR = SHAPE_TABLE.at("damp_factor")

# =============================================================================================
# Tables (rows of (N, rows, columns) arrays)
# =============================================================================================
AERO_TABLE = Record("aero table row", [
    Field("mach", "1", "Mach number"), Field("ca", "1", "axial force coefficient"),
    Field("cna", "1/rad", "normal force slope"), Field("xcp", "m", "centre-of-pressure station")])
A_MACH = AERO_TABLE.at("mach")
A_CA = AERO_TABLE.at("ca")
A_CNA = AERO_TABLE.at("cna")
A_XCP = AERO_TABLE.at("xcp")
THROTTLE_TABLE = Record("throttle table row", [
    Field("time", "s", "flight time"), Field("throttle", "1", "throttle")])
WIND_TABLE = Record("wind table row", [
    Field("alt", "m", "geodetic altitude"), Field("east", "m/s", "wind toward east"),
    Field("north", "m/s", "wind toward north")])
PITCH_TABLE = Record("pitch-program row", [
    Field("time", "s", "flight time"), Field("pitch_over", "rad", "body axis from the launch vertical")])
MANOEUVRE = Record("manoeuvre row", [
    Field("axis", "count", "0 pitch, 1 yaw"), Field("shape", "count", "0 step, 1 doublet"),
    Field("start", "s", "start time"), Field("amplitude", "rad", "attitude offset"),
    Field("duration", "s", "duration")])

# =============================================================================================
# Diagnostics written by the RHS (diag rows): vehicle block, then one block per tank
# =============================================================================================
DIAG = Record("diagnostics", [
    Field("alt", "m", "geodetic altitude", channel="altitude_m"),
    Field("speed_rel", "m/s", "Earth-relative speed", channel="speed_m_s"),
    Field("speed_inertial", "m/s", "inertial speed", channel="inertial_speed_m_s"),
    Field("qbar", "Pa", "dynamic pressure", channel="q_pa"),
    Field("mach", "1", "Mach number", channel="mach"),
    Field("alpha", "rad", "angle of attack", channel="alpha_rad"),
    Field("beta", "rad", "sideslip", channel="beta_rad"),
    Field("mass", "kg", "total mass (rigid + slosh)", channel="mass_kg"),
    Field("xcg", "m", "rigid-body c.m. station", channel="cg_x_m"),
    Field("ixx", "kg m^2", "rigid-body roll inertia", channel="inertia_roll_kg_m2"),
    Field("iyy", "kg m^2", "rigid-body pitch inertia", channel="inertia_pitch_kg_m2"),
    Field("thrust", "N", "thrust", channel="thrust_n"),
    Field("gbar", "m/s^2", "quasi-steady axial acceleration", channel="axial_accel_m_s2"),
    Field("ca", "1", "axial force coefficient", channel="ca"),
    Field("cna", "1/rad", "normal force slope", channel="cn_alpha_per_rad"),
    Field("xcp", "m", "centre of pressure", channel="xcp_m"),
    Field("slat", "1", "sine of the geodetic latitude"),
    Field("clat", "1", "its cosine"),
    Field("mdot", "kg/s", "engine mass flow", channel="mass_flow_kg_s"),
    Field("rigid_mass", "kg", "rigid-body mass", channel="rigid_mass_kg"),
    Field("bad_tank", "count", "0, or k + 1 when tank k's slosh kernel returned a non-finite value"),
    Field("izz", "kg m^2", "rigid-body yaw inertia", channel="inertia_yaw_kg_m2"),
    Field("temp", "K", "air temperature (US76)", channel="temperature_k"),
    Field("pres", "Pa", "air pressure", channel="pressure_pa"),
    Field("rho", "kg/m^3", "air density", channel="density_kg_m3"),
    Field("sos", "m/s", "speed of sound", channel="speed_of_sound_m_s"),
    Field("airspeed", "m/s", "speed relative to the air mass (wind included)", channel="airspeed_m_s"),
    Field("aero_fx", "N", "aerodynamic force, body x", channel="aero_force_x_n"),
    Field("aero_fy", "N", "aerodynamic force, body y", channel="aero_force_y_n"),
    Field("aero_fz", "N", "aerodynamic force, body z", channel="aero_force_z_n"),
    Field("aero_l", "N m", "aerodynamic moment about the c.m., body x", channel="aero_moment_x_n_m"),
    Field("aero_m", "N m", "aerodynamic moment, body y", channel="aero_moment_y_n_m"),
    Field("aero_n", "N m", "aerodynamic moment, body z", channel="aero_moment_z_n_m"),
])
DG_ALT = DIAG.at("alt")
DG_SPEED_REL = DIAG.at("speed_rel")
DG_SPEED_INERTIAL = DIAG.at("speed_inertial")
DG_QBAR = DIAG.at("qbar")
DG_MACH = DIAG.at("mach")
DG_ALPHA = DIAG.at("alpha")
DG_BETA = DIAG.at("beta")
DG_MASS = DIAG.at("mass")
DG_XCG = DIAG.at("xcg")
DG_IXX = DIAG.at("ixx")
DG_IYY = DIAG.at("iyy")
DG_THRUST = DIAG.at("thrust")
DG_GBAR = DIAG.at("gbar")
DG_CA = DIAG.at("ca")
DG_CNA = DIAG.at("cna")
DG_XCP = DIAG.at("xcp")
DG_SLAT = DIAG.at("slat")
DG_CLAT = DIAG.at("clat")
DG_MDOT = DIAG.at("mdot")
DG_RIGID_MASS = DIAG.at("rigid_mass")
DG_BAD_TANK = DIAG.at("bad_tank")
DG_IZZ = DIAG.at("izz")
DG_TEMP = DIAG.at("temp")
DG_PRES = DIAG.at("pres")
DG_RHO = DIAG.at("rho")
DG_SOS = DIAG.at("sos")
DG_AIRSPEED = DIAG.at("airspeed")
DG_AERO_FX = DIAG.at("aero_fx")
DG_AERO_FY = DIAG.at("aero_fy")
DG_AERO_FZ = DIAG.at("aero_fz")
DG_AERO_L = DIAG.at("aero_l")
DG_AERO_M = DIAG.at("aero_m")
DG_AERO_N = DIAG.at("aero_n")
DG_TANK0 = DIAG.size

TANK_DIAG = Record("tank diagnostics (one block per tank, after DIAG)", [
    Field("fx", "N", "force of the slosh mass on the tank, body x", channel="force_x_n"),
    Field("fy", "N", "body y", channel="force_y_n"),
    Field("fz", "N", "body z", channel="force_z_n"),
    Field("omega", "rad/s", "slosh natural frequency (Eq 1)", channel="omega_rad_s"),
    Field("mass", "kg", "slosh mass (Eq 3)", channel="slosh_mass_kg"),
    Field("h", "m", "fill height", channel="fill_height_m"),
    Field("zr", "1", "radial damping ratio", channel="zeta_r"),
    Field("zt", "1", "tangential damping ratio", channel="zeta_t"),
    Field("xs", "m", "slosh-mass station at rest", channel="slosh_x_m"),
    Field("uy", "m/s^2", "Eq 21 forcing, body y", channel="u_y_m_s2"),
    Field("uz", "m/s^2", "Eq 21 forcing, body z", channel="u_z_m_s2"),
    Field("surface_r", "m", "free-surface radius (the radius the Bauer model sees)", channel="surface_radius_m"),
    Field("in_barrel", "flag", "1 while the free surface is in the cylindrical barrel (Bauer's domain)",
          channel="surface_in_barrel"),
])
DT_FX = TANK_DIAG.at("fx")
DT_FY = TANK_DIAG.at("fy")
DT_FZ = TANK_DIAG.at("fz")
DT_OMEGA = TANK_DIAG.at("omega")
DT_MASS = TANK_DIAG.at("mass")
DT_H = TANK_DIAG.at("h")
DT_ZR = TANK_DIAG.at("zr")
DT_ZT = TANK_DIAG.at("zt")
DT_XS = TANK_DIAG.at("xs")
DT_UY = TANK_DIAG.at("uy")
DT_UZ = TANK_DIAG.at("uz")
DT_SURFACE_R = TANK_DIAG.at("surface_r")
DT_IN_BARREL = TANK_DIAG.at("in_barrel")
DT_BLOCK = TANK_DIAG.size


def diag_size(n_tanks: int) -> int:
    return DG_TANK0 + DT_BLOCK * n_tanks


# =============================================================================================
# RHS workspace (ws rows): per-tank values the RK4 stage reuses, then the rigid-body memo
# =============================================================================================
TANK_WORK = Record("RHS workspace, one block per tank", [
    Field("ms", "kg", "slosh mass"), Field("omega", "rad/s", "slosh frequency"),
    Field("gbar", "m/s^2", "model gbar"), Field("zr", "1", "radial damping"), Field("zt", "1", "tangential damping"),
    Field("h", "m", "fill height"), Field("xs", "m", "slosh station"), Field("m0", "kg", "fixed mass"),
    Field("x0pos", "m", "fixed-mass station"), Field("i0", "kg m^2", "fixed mass's own pitch inertia"),
    Field("th", "1", "tanh(eps h / a) of Eq 1"),
    Field("mkey", "kg", "the liquid mass the fill entries were computed from"),
    Field("length", "m", "pendulum length of a shaped tank"), Field("surf_r", "m", "free-surface radius"),
    Field("dampf", "1", "smooth-wall damping factor of a shaped tank"),
    Field("in_barrel", "flag", "1 while the free surface is in the barrel"),
    # rates of the fill per kg of liquid (mass_properties.tank_fill_rates; variable-mass terms)
    Field("dm0", "1", "d m_0 / d m_L: fixed liquid mass per kg of liquid"),
    Field("ds0", "m", "d [m_0 (x_0 - x_b)] / d m_L: its first moment about the tank bottom x_b"),
    Field("dj0", "m^2", "d [i_0 + m_0 (x_0 - x_b)^2] / d m_L: its pitch second moment about x_b"),
    Field("dsl", "m", "d [m_0 (x_0 - x_b) + m_s (x_s - x_b)] / d m_L: the liquid's first moment "
          "(the station, above x_b, where liquid is removed: the free surface of a cylinder)"),
    Field("d2sl", "m/kg", "d^2 [m_0 (x_0 - x_b) + m_s (x_s - x_b)] / d m_L^2: how fast that station moves"),
    Field("seg", "row", "the modal table's segment of the last fill (the next fill's first try)"),
])
W_TANK0 = 0
WT_MS = TANK_WORK.at("ms")
WT_OMEGA = TANK_WORK.at("omega")
WT_GBAR = TANK_WORK.at("gbar")
WT_ZR = TANK_WORK.at("zr")
WT_ZT = TANK_WORK.at("zt")
WT_H = TANK_WORK.at("h")
WT_XS = TANK_WORK.at("xs")
WT_M0 = TANK_WORK.at("m0")
WT_X0POS = TANK_WORK.at("x0pos")
WT_I0 = TANK_WORK.at("i0")
WT_TH = TANK_WORK.at("th")
WT_MKEY = TANK_WORK.at("mkey")
WT_LENGTH = TANK_WORK.at("length")
WT_SURF_R = TANK_WORK.at("surf_r")
WT_DAMPF = TANK_WORK.at("dampf")
WT_IN_BARREL = TANK_WORK.at("in_barrel")
WT_DM0 = TANK_WORK.at("dm0")
WT_DS0 = TANK_WORK.at("ds0")
WT_DJ0 = TANK_WORK.at("dj0")
WT_DSL = TANK_WORK.at("dsl")
WT_D2SL = TANK_WORK.at("d2sl")
WT_SEG = TANK_WORK.at("seg")
WT_BLOCK = TANK_WORK.size
MEMO = Record("rigid-body and time memo (after the tank blocks)", [
    Field("valid", "flag", "1 once filled"), Field("mr", "kg", "rigid mass"), Field("mx", "kg m", "its first moment"),
    Field("ms", "kg", "sum of the slosh masses"), Field("xcg", "m", "rigid c.m. station"),
    Field("iyy", "kg m^2", "rigid pitch inertia"), Field("izz", "kg m^2", "rigid yaw inertia"),
    Field("tvalid", "flag", "1 once the time memo is filled"), Field("t", "s", "its key: the time"),
    Field("throttle", "N", "throttle x vacuum thrust at that time"),
    Field("mddot", "kg/s^2", "the rate of the mass flow at that time (0 without the variable-mass terms)"),
    # variable-mass terms that depend on t and the liquid masses only (valid when both keys hit)
    Field("cdx", "m/s", "cdot: the rigid c.m.'s rate along body x"), Field("idot", "kg m^2/s", "I_dot (pitch, yaw)"),
    Field("lp", "m", "the flow-weighted drain station from the rigid c.m."),
    Field("qdot", "N", "the rate of the internal flow's momentum"),
    # the table segments of the last evaluation (propulsion.table_bracket_from's first try)
    Field("aero_seg", "row", "the aerodynamic table's Mach segment"),
    Field("wind_seg", "row", "the wind table's altitude segment"),
])
WM_VALID = MEMO.at("valid")
WM_MR = MEMO.at("mr")
WM_MX = MEMO.at("mx")
WM_MS = MEMO.at("ms")
WM_XCG = MEMO.at("xcg")
WM_IYY = MEMO.at("iyy")
WM_IZZ = MEMO.at("izz")
WM_TVALID = MEMO.at("tvalid")
WM_T = MEMO.at("t")
WM_THROTTLE = MEMO.at("throttle")
WM_MDDOT = MEMO.at("mddot")
WM_CDX = MEMO.at("cdx")
WM_IDOT = MEMO.at("idot")
WM_LP = MEMO.at("lp")
WM_QDOT = MEMO.at("qdot")
WM_AERO_SEG = MEMO.at("aero_seg")
WM_WIND_SEG = MEMO.at("wind_seg")
WM_BLOCK = MEMO.size


# =============================================================================================
# The coupled core's exchange (delta_sim.dynamics.vehicle_rhs.coupling_tanks, coupling_solve): one column per
# batch member ("lane"), entry ``f`` of lane ``m`` at ``Z[f * stride + m]`` (COUPLING), tank k's
# at ``ZT[(k * CT_BLOCK + f) * stride + m]`` (TANK_COUPLING)
# =============================================================================================
#: lanes of a batch whose coupled cores run side by side (the column stride of the block's
#: exchange ``Z``): a compile-time distance between the rows, so that LLVM vectorises the loops
#: over the lanes (benchmarks/probe_soa.py; docs/vehicle.md section 8, eleventh pass)
LANES = 16
COUPLING = Record("the coupled core's exchange: the rigid body's part", [
    # in (rhs_forces): what the tanks' terms need of the rigid body
    Field("xcg", "m", "rigid c.m. station"), Field("w", "rad/s", "body rates", 3),
    Field("cdx", "m/s", "cdot (0 without the variable-mass terms)"),
    Field("vmass", "flag", "the variable-mass terms are on"),
    # in: for rhs_tail only
    Field("dcm", "1", "body -> ECI rotation, row-major", 9), Field("g", "m/s^2", "gravity, ECI", 3),
    Field("mdot", "kg/s", "propellant flow"),
    # the 6 x 6 system: the rigid body's terms (rhs_forces), each tank's added (coupling_tanks);
    # its solution (coupling_solve)
    Field("a", "kg, kg m, kg m^2", "the 33 entries of the coupled mass matrix (solve6_coupled's order)", 33),
    Field("bsum", "N, N m", "its right-hand side: forces and moments", 6),
    Field("ab", "m/s^2", "the rigid body's specific-force acceleration, body axes", 3),
    Field("wd", "rad/s^2", "its angular acceleration, body axes", 3),
    Field("bad", "count", "1 + the last tank whose kernels gave a non-finite value, 0 if none"),
])
CP_XCG = COUPLING.at("xcg")
CP_W = COUPLING.at("w")
CP_CDX = COUPLING.at("cdx")
CP_VMASS = COUPLING.at("vmass")
CP_DCM = COUPLING.at("dcm")
CP_G = COUPLING.at("g")
CP_MDOT = COUPLING.at("mdot")
CP_A = COUPLING.at("a")
CP_BSUM = COUPLING.at("bsum")
CP_AB = COUPLING.at("ab")
CP_WD = COUPLING.at("wd")
CP_BAD = COUPLING.at("bad")
CP_SIZE = COUPLING.size
TANK_COUPLING = Record("the coupled core's exchange: one block per tank (an array of its own)", [
    # in (rhs_tanks)
    Field("ms", "kg", "slosh mass"), Field("y", "m", "slosh displacement, body y"),
    Field("z", "m", "slosh displacement, body z"), Field("yd", "m/s", "its rate, body y"),
    Field("zd", "m/s", "its rate, body z"), Field("omega", "rad/s", "slosh frequency"),
    Field("gbar", "m/s^2", "model gbar"), Field("zr", "1", "radial damping"), Field("zt", "1", "tangential damping"),
    Field("alpha", "1", "Bauer alpha"), Field("radius", "m", "the radius the Bauer model sees"),
    Field("xs", "m", "slosh station"),
    # the tank's affine pieces (tank_forcing), kept for the solved accelerations
    Field("rho", "m", "slosh mass from the rigid c.m., body axes", 3),
    Field("g0", "m/s^2", "-w x (w x rho) - 2 w x rho_dot", 3), Field("a0", "m/s^2", "slosh acceleration at u = 0", 2),
    Field("n", "1", "affine response N11, N12, N21, N22", 4), Field("c", "1", "axial coupling c_y, c_z", 2),
    Field("x0", "m/s^2", "axial acceleration at u = 0"),
    # out (rhs_tail)
    Field("acc", "m/s^2", "slosh accelerations y_ddot, z_ddot, x_ddot", 3),
    Field("gapp", "m/s^2", "g_app, body axes", 3),
])
CT_MS = TANK_COUPLING.at("ms")
CT_Y = TANK_COUPLING.at("y")
CT_Z = TANK_COUPLING.at("z")
CT_YD = TANK_COUPLING.at("yd")
CT_ZD = TANK_COUPLING.at("zd")
CT_OMEGA = TANK_COUPLING.at("omega")
CT_GBAR = TANK_COUPLING.at("gbar")
CT_ZR = TANK_COUPLING.at("zr")
CT_ZT = TANK_COUPLING.at("zt")
CT_ALPHA = TANK_COUPLING.at("alpha")
CT_RADIUS = TANK_COUPLING.at("radius")
CT_XS = TANK_COUPLING.at("xs")
CT_RHO = TANK_COUPLING.at("rho")
CT_G0 = TANK_COUPLING.at("g0")
CT_A0 = TANK_COUPLING.at("a0")
CT_N = TANK_COUPLING.at("n")
CT_C = TANK_COUPLING.at("c")
CT_X0 = TANK_COUPLING.at("x0")
CT_ACC = TANK_COUPLING.at("acc")
CT_GAPP = TANK_COUPLING.at("gapp")
CT_BLOCK = TANK_COUPLING.size


def coupling_size(n_tanks: int) -> int:
    """Entries of one lane's column of the coupled core's exchange (COUPLING and the tanks')."""
    return CP_SIZE + CT_BLOCK * n_tanks


def ws_size(n_tanks: int) -> int:
    """Length of one vehicle's RHS workspace: the tank blocks, the memo, then the one-lane
    exchange of the coupled core that :func:`delta_sim.dynamics.vehicle_rhs.vehicle_rhs` uses
    (stride 1)."""
    return W_TANK0 + WT_BLOCK * n_tanks + WM_BLOCK + coupling_size(n_tanks)


# =============================================================================================
# The recorded sample: (t, state, diagnostics, flight-computer state[0:DISC_RECORDED]), stored as a
# column of the (record_size, K) record so that each channel is contiguous
# =============================================================================================
def record_size(n_tanks: int) -> int:
    return 1 + n_states(n_tanks) + diag_size(n_tanks) + DISC_RECORDED


def channel_columns(tanks: tuple[str, ...]) -> dict[str, int]:
    """Index in a recorded sample of every named channel (derived from the records above)."""
    ns = n_states(len(tanks))
    out = {"time_s": 0}
    for j, name in enumerate(STATE_CHANNELS):
        out[name] = 1 + j
    o = 1 + ns
    for f in DIAG.fields:
        if f.channel:
            out[f.channel] = o + DIAG.at(f.name)
    od = o + diag_size(len(tanks))
    for f in DISC.fields[:DISC_RECORDED]:
        out[f.channel] = od + DISC.at(f.name)
    for k, t in enumerate(tanks):
        for j, c in enumerate(TANK_STATE_CHANNELS):
            out[f"tank.{t}.{c}"] = 1 + tank_index(k, j)
        d0 = o + DG_TANK0 + DT_BLOCK * k
        for f in TANK_DIAG.fields:
            out[f"tank.{t}.{f.channel}"] = d0 + TANK_DIAG.at(f.name)
    return out


def channel_units(tanks: tuple[str, ...]) -> dict[str, str]:
    """Unit of every channel of :func:`channel_columns`."""
    units = {"time_s": "s"}
    for name, (f, j) in zip(STATE_CHANNELS, [(f, j) for f in STATE.fields for j in range(f.width)]):
        units[name] = f.unit
    for f in DIAG.fields:
        if f.channel:
            units[f.channel] = f.unit
    for f in DISC.fields[:DISC_RECORDED]:
        units[f.channel] = f.unit
    for t in tanks:
        for c, f in zip(TANK_STATE_CHANNELS, TANK_STATE.fields):
            units[f"tank.{t}.{c}"] = f.unit
        for f in TANK_DIAG.fields:
            units[f"tank.{t}.{f.channel}"] = f.unit
    return units


# =============================================================================================
# Compiled signatures: argument name, element type, dimensions ("f8"/"i8"; 0 = scalar)
# =============================================================================================
@dataclass(frozen=True)
class Arg:
    name: str
    dtype: str  #: "f8" or "i8"
    ndim: int  #: 0 for a scalar
    doc: str


RHS_SIGNATURE = (
    Arg("model", "i8", 0, "slosh model id (delta_sim.slosh.registry), -1 none"),
    Arg("t", "f8", 0, "time, s"),
    Arg("s", "f8", 1, "STATE + tank blocks"),
    Arg("P", "f8", 1, "VEHICLE row"),
    Arg("TP", "f8", 2, "(tanks, TANK)"),
    Arg("TT", "f8", 3, "(tanks, rows, SHAPE_TABLE) modal tables of shaped tanks"),
    Arg("aero", "f8", 2, "AERO_TABLE rows"),
    Arg("thr", "f8", 2, "THROTTLE_TABLE rows"),
    Arg("wind", "f8", 2, "WIND_TABLE rows"),
    Arg("cmd_p", "f8", 0, "gimbal pitch command, rad"),
    Arg("cmd_y", "f8", 0, "gimbal yaw command, rad"),
    Arg("cmd_r", "f8", 0, "roll torque command, N m"),
    Arg("ds", "f8", 1, "out: state derivative"),
    Arg("diag", "f8", 1, "out: DIAG + tank blocks"),
    Arg("ws", "f8", 1, "workspace (ws_size)"),
    Arg("mode", "i8", 0, "RHS_FULL or RHS_STAGE"),
)

#: a batch's vehicles (one row each), as the batch kernels take them
_BATCH_VEHICLES = (
    Arg("P", "f8", 2, "(N, VEHICLE)"),
    Arg("TP", "f8", 3, "(N, tanks, TANK)"),
    Arg("TT", "f8", 4, "(N, tanks, rows, SHAPE_TABLE)"),
    Arg("aero", "f8", 3, "(N, rows, AERO_TABLE)"),
    Arg("thr", "f8", 3, "(N, rows, THROTTLE_TABLE)"),
    Arg("wind", "f8", 3, "(N, rows, WIND_TABLE)"),
)
#: the lock-step block's exchange (delta_sim.dynamics.vehicle_rhs.coupling_tanks)
_LANES_EXCHANGE = (
    Arg("Z", "f8", 1, "(LANES * CP_SIZE) the coupled core's exchange: the rigid body's"),
    Arg("ZT", "f8", 1, "(LANES * CT_BLOCK * tanks) the tanks'"),
)

#: :func:`delta_sim.dynamics.vehicle_rhs.vehicle_rhs_lanes`: one RK4 stage of a lock-step block
RHS_LANES_SIGNATURE = (
    Arg("model", "i8", 0, "slosh model id"),
    Arg("t", "f8", 0, "time, s"),
    Arg("X", "f8", 1, "(nl * n_states) the lanes' states, one after another"),
    Arg("ns", "i8", 0, "n_states"),
    Arg("nl", "i8", 0, "lanes in use (at most LANES)"),
    Arg("idx", "i8", 1, "(LANES,) each lane's vehicle"),
    *_BATCH_VEHICLES,
    Arg("DISC", "f8", 2, "(N, DISC + 2 nx) flight-computer states (the held commands)"),
    Arg("dX", "f8", 1, "out: (nl * n_states) the lanes' derivatives"),
    Arg("diag", "f8", 2, "(N, diag_size) diagnostics scratch"),
    Arg("ws", "f8", 2, "(N, ws_size) RHS workspace"),
    *_LANES_EXCHANGE,
)

PROPAGATE_SIGNATURE = (
    Arg("model", "i8", 0, "slosh model id"),
    Arg("X", "f8", 2, "(N, n_states) states"),
    Arg("DISC", "f8", 2, "(N, DISC + 2 nx) flight-computer states"),
    Arg("status", "i8", 1, "(N,) RUNNING / DONE / NONFINITE / LIMITS"),
    Arg("fail_code", "i8", 1, "(N,) which state element or limit"),
    Arg("fail_t", "f8", 1, "(N,) time of the failure, s"),
    Arg("n_done", "i8", 1, "(N,) steps done"),
    Arg("n_total", "i8", 1, "(N,) steps to do"),
    Arg("h_last", "f8", 1, "(N,) length of the last step, s"),
    *_BATCH_VEHICLES,
    Arg("pitch", "f8", 3, "(N, rows, PITCH_TABLE)"),
    Arg("man", "f8", 3, "(N, rows, MANOEUVRE)"),
    Arg("ap_t", "f8", 2, "(N, points) autopilot schedule times, s"),
    Arg("ap_m", "f8", 3, "(N, points, L) flattened A, B, C, D"),
    Arg("dt", "f8", 0, "RK4 step, s"),
    Arg("ap_every", "i8", 0, "steps per flight-computer sample"),
    Arg("rec_every", "i8", 0, "steps per recorded row"),
    Arg("n_chunk", "i8", 0, "steps to advance in this call"),
    Arg("rec", "f8", 3, "(N, record_size, K) recorded samples, one column each (a channel is contiguous)"),
    Arg("n_rec", "i8", 1, "(N,) samples used"),
    Arg("ws", "f8", 2, "(N, ws_size) RHS workspace"),
    Arg("diag", "f8", 2, "(N, diag_size) diagnostics scratch"),
    Arg("rk", "f8", 2, "(6, n_states) RK4 scratch"),
)

#: :func:`delta_sim.dynamics.propagate.propagate_batch`: propagate's, then the lock-step scratch
PROPAGATE_BATCH_SIGNATURE = PROPAGATE_SIGNATURE + (
    Arg("lanes", "f8", 2, "(7, LANES * n_states) the block's states, previous states and RK4 stages"),
    *_LANES_EXCHANGE,
    Arg("stops", "i8", 1, "(N,) the step each vehicle stops at in this call"),
    Arg("idx", "i8", 1, "(LANES,) the block's vehicles"),
)

FLIGHT_COMPUTER_SIGNATURE = (
    Arg("t", "f8", 0, "time, s"), Arg("s", "f8", 1, "state"), Arg("P", "f8", 1, "VEHICLE row"),
    Arg("pitch", "f8", 2, "PITCH_TABLE rows"), Arg("man", "f8", 2, "MANOEUVRE rows"),
    Arg("ap_t", "f8", 1, "schedule times"), Arg("ap_m", "f8", 2, "schedule matrices"),
    Arg("disc", "f8", 1, "in/out: DISC + autopilot states"),
)

RECORD_SIGNATURE = (
    Arg("t", "f8", 0, "time, s"), Arg("x", "f8", 1, "state"), Arg("disc", "f8", 1, "DISC"),
    Arg("diag", "f8", 1, "diagnostics"), Arg("rec", "f8", 2, "out: (record_size, K) one vehicle's record"),
    Arg("r", "i8", 0, "the column (sample) to write"),
)
