"""Validated vehicle model -> compiled parameter arrays (built once per run or batch).

The compiled propagator reads only float arrays. For a batch of N vehicles:

* ``P``      (N, NP)             vehicle scalars, columns ``P_*``;
* ``TP``     (N, T, NTP)         per-tank scalars, columns ``TP_*`` (T = tanks, the same
  tank names in every vehicle of a batch);
* ``aero``   (N, NA, 4)          Mach table (mach, C_A, C_N_alpha, x_cp), ``P_N_AERO`` rows used;
* ``thr``    (N, NT, 2)          throttle schedule (time_s, throttle);
* ``wind``   (N, NW, 3)          wind table (alt_m, east_m_s, north_m_s);
* ``pitch``  (N, NPT, 2)         tabulated pitch-over program (time_s, rad);
* ``man``    (N, NM, 5)          manoeuvres (axis 0 pitch / 1 yaw, shape 0 step / 1 doublet,
  start_s, amplitude_rad, duration_s);
* ``ap_t``   (N, NS)             autopilot schedule times, s;
* ``ap_m``   (N, NS, L)          per schedule point the flattened discrete matrices
  ``A (nx*nx), B (nx*6), C (3*nx), D (3*6)`` of x[k+1] = A x[k] + B e[k], u[k] = C x[k] + D e[k],
  with e = (e_roll, e_pitch, e_yaw, p, q, r) (rad, rad/s) and u = (gimbal pitch rad,
  gimbal yaw rad, roll torque N m). ``nx`` = ``P_AP_NX`` is the batch's largest; smaller
  laws are zero-padded (padded states stay at 0).

**Autopilot seam.** A vehicle file's ``autopilot.discrete`` list carries designed matrices
per schedule point (the law switches to a point's matrices at its ``time_s`` and keeps its
states); ``autopilot.pd`` builds a PD law from the rigid-body parameters along the nominal
burn (:func:`pd_schedule`) in the same discrete form. See docs/vehicle.md.
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from delta_sim.environment.frames import quat_from_dcm
from delta_sim.environment.earth import GM_EARTH, J2_EARTH, OMEGA_EARTH, WGS84_A, geodetic_to_ecef, ned_to_ecef_matrix
from delta_sim.errors import InputError
from delta_sim.kernel_interface import (  # noqa: F401  (P_* / TP_* are re-exported for callers)
    GUID_GRAVITY_TURN, GUID_NONE, GUID_TABLE, GUID_UPFG, MANOEUVRE, N_AP_IN, N_AP_OUT, NP, NTP, P_AERO, P_AP_NX,
    P_EARTH_RATE, P_GRAVITY, P_ROLL_LIM, P_T_VAC, P_THRUST, POS, QUAT, RATE, TANK, TP_ALPHA,
    TP_BOTTOM_X, TP_DENSITY, TP_FLOW_FRAC, TP_FSCALE, TP_GBAR_FIX, TP_MSCALE, TP_OMEGA_FIX, TP_RADIUS,
    TP_RESIDUAL, TP_SW_COEF, TP_ZETA_R, TP_ZETA_T, T_MASS, VEHICLE, VEL, n_states, tank_index,
    SHAPE_TABLE, TP_BARREL_HI, TP_BARREL_LO, TP_N_ROWS, TP_SHAPED, TANK0,
)
from delta_sim.vehicle.aero import aero_table
from delta_sim.vehicle.loader import Vehicle
from delta_sim.vehicle.mass_properties import combine_lumps, smooth_wall_coefficient, rigid_body_py, tank_fill_py
from delta_sim.vehicle.propulsion import G0, burnout_time, flow_fractions, throttle_integral, throttle_table
from delta_sim.vehicle.tank_tables import barrel_fill_range, fill_of, flight_table, shape_of, tank_table

#: attitude error that ends a controlled flight (loss of control), rad
ATT_ERR_MAX_RAD = math.radians(45.0)
#: altitude below which a flight ends (after t = 1 s), m
ALT_FLOOR_M = -50.0


@dataclass
class CompiledBatch:
    """Arrays of a batch (see the module docstring), its initial state and end times."""

    tanks: tuple[str, ...]
    P: np.ndarray
    TP: np.ndarray
    TT: np.ndarray  # (N, T, rows, SHAPE_TABLE) modal tables of shaped tanks (one zero row if none)
    aero: np.ndarray
    thr: np.ndarray
    wind: np.ndarray
    pitch: np.ndarray
    man: np.ndarray
    ap_t: np.ndarray
    ap_m: np.ndarray
    x0: np.ndarray  # (N, n_states)
    burnout_s: np.ndarray  # (N,)
    ap_rate_hz: np.ndarray  # (N,)

    @property
    def n(self) -> int:
        return self.P.shape[0]


def _lumps(model):
    return [lump for lump in (model.dry, model.upper) if lump is not None]


def structure_lump(model) -> tuple[float, float, float, float]:
    """Dry first stage + upper lump as one rigid body (mass, cg_x, ixx, iyy)."""
    return combine_lumps([(d.mass_kg, d.cg_x_m, d.inertia_roll_kg_m2, d.inertia_pitch_kg_m2)
                          for d in _lumps(model)])


def structure_inertia(model) -> tuple[float, float, float, float, float, float]:
    """The structure's full inertia about its c.m. (ixx, iyy, izz, ixy, iyz, izx), kg m^2.

    Every lump sits on the body x axis, so the parallel-axis terms are lateral only: iyy and
    izz gain m dx^2 alike, and the products are the lumps' own (their y and z offsets are 0)."""
    lumps = _lumps(model)
    _, _, ixx, iyy = structure_lump(model)
    izz = combine_lumps([(d.mass_kg, d.cg_x_m, d.inertia_roll_kg_m2, d.inertia_yaw) for d in lumps])[3]
    prods = [sum(d.products_of_inertia_kg_m2[j] for d in lumps) for j in range(3)]
    return ixx, iyy, izz, prods[0], prods[1], prods[2]


def rigid_cg_station(model, masses: dict, sloshing: bool) -> float:
    """Station (m) of the rigid body's c.m. (structure + each tank's fixed liquid, the state's
    reference point) with ``masses[name]`` kg of liquid in each tank; ``sloshing``: the slosh
    mass is split off (any slosh model but "none")."""
    ms, xs, ixx, iyy = structure_lump(model)
    fills = [fill_of(t, masses[n], t.mass_scale, sloshing) for n, t in model.tanks.items()]
    return rigid_body_py(ms, xs, ixx, iyy, fills)[1]


class NominalBurn:
    """The nominal burn of one vehicle model: what its tank masses and rigid-body parameters
    along the burn need that does not change with time (the throttle table, the full mass
    flow and each tank's share; for the rigid body also the structure's lump and yaw inertia
    and each tank's flight table, built on first use), computed once: :func:`pd_schedule`
    evaluates ~30 points of a burn (a campaign builds one schedule per draw: rebuilding these
    per point cost ~6 ms of a ~60 ms flight). The arithmetic per point is the same as before,
    so the values are the same to the bit."""

    def __init__(self, model):
        self.model = model
        self.throttle = throttle_table(model)
        self.mdot_full = model.engines.thrust_vac_n / (model.engines.isp_vac_s * G0)
        self.shares = flow_fractions(model)

    @cached_property
    def _rigid(self):
        """(structure lump, structure yaw inertia, each tank's flight table)."""
        m = self.model
        return structure_lump(m), structure_inertia(m)[2], {n: tank_table(t) for n, t in m.tanks.items()}

    def tank_masses(self, t_s: float) -> dict[str, float]:
        """Liquid in each tank at flight time t along the nominal burn, kg."""
        used = self.mdot_full * throttle_integral(self.throttle, float(t_s))
        return {n: t.load_kg - self.shares[n] * used for n, t in self.model.tanks.items()}

    def rigid_parameters(self, t_s: float) -> dict:
        """:func:`rigid_parameters_at` at time t."""
        model = self.model
        (m_s, x_s, ixx_s, iyy_s), izz_s, tables = self._rigid
        fills = [fill_of(t, m, sloshing=False, table=tables[n])
                 for (n, t), m in zip(model.tanks.items(), self.tank_masses(t_s).values())]
        m, x, ixx, iyy = rigid_body_py(m_s, x_s, ixx_s, iyy_s, fills)
        # yaw: the same lateral parallel-axis terms on the structure's own yaw inertia (as the RHS)
        izz = rigid_body_py(m_s, x_s, ixx_s, izz_s, fills)[3]
        k = float(np.interp(t_s, self.throttle[:, 0], self.throttle[:, 1]))
        return {"mass_kg": m, "cg_x_m": x, "ixx_kg_m2": ixx, "iyy_kg_m2": iyy, "izz_kg_m2": izz,
                "thrust_vac_n": k * model.engines.thrust_vac_n,
                "control_arm_m": x - model.engines.gimbal_x_m}


def nominal_tank_masses(model, t_s: float) -> dict[str, float]:
    """Liquid in each tank at flight time t along the nominal burn (throttle schedule), kg."""
    return NominalBurn(model).tank_masses(t_s)


def rigid_parameters_at(model, t_s: float) -> dict:
    """Whole-vehicle rigid-body parameters (all liquid frozen) at time t of the nominal burn."""
    return NominalBurn(model).rigid_parameters(t_s)


def pd_schedule(model) -> list[dict]:
    """PD attitude law in the discrete form, one point every ``schedule_step_s``.

    Pitch/yaw: ``delta = -(I / (T l)) (wn^2 e + 2 zeta wn w)`` gives the rigid body (thrust
    moment ``T l delta``, aerodynamics neglected in the sizing) the closed-loop characteristic
    ``s^2 + 2 zeta wn s + wn^2``. Roll: ``tau = -I_xx (wn_r^2 e + 2 zeta_r wn_r p)``.
    I, T, l are the rigid vehicle's (all liquid frozen) at the point's time, vacuum thrust.
    No autopilot state (nx = 0): only D is non-zero.
    """
    pd = model.autopilot.pd
    t_bo = burnout_time(model)
    times = np.arange(0.0, t_bo, pd.schedule_step_s)
    burn = NominalBurn(model)
    out = []
    for t in times:
        rp = burn.rigid_parameters(float(t))
        g = rp["iyy_kg_m2"] / (rp["thrust_vac_n"] * rp["control_arm_m"])
        gy = rp["izz_kg_m2"] / (rp["thrust_vac_n"] * rp["control_arm_m"])  # yaw: = g when axisymmetric
        wn, z = pd.bandwidth_rad_s, pd.damping_ratio
        kp, kd = g * wn * wn, g * 2.0 * z * wn
        kpy, kdy = gy * wn * wn, gy * 2.0 * z * wn
        wr, zr = pd.roll_bandwidth_rad_s, pd.roll_damping_ratio
        kpr, kdr = rp["ixx_kg_m2"] * wr * wr, rp["ixx_kg_m2"] * 2.0 * zr * wr
        d = np.zeros((N_AP_OUT, N_AP_IN))
        d[0, 1], d[0, 4] = -kp, -kd
        d[1, 2], d[1, 5] = -kpy, -kdy
        d[2, 0], d[2, 3] = -kpr, -kdr
        out.append({"time_s": float(t), "a": np.zeros((0, 0)), "b": np.zeros((0, N_AP_IN)),
                    "c": np.zeros((N_AP_OUT, 0)), "d": d})
    return out


def discrete_schedule(model) -> list[dict]:
    """The autopilot schedule as numpy matrices, validated (shapes) with YAML paths.

    A vehicle without an autopilot has one all-zero point (no command, no state)."""
    if model.autopilot is None:
        return [{"time_s": 0.0, "a": np.zeros((0, 0)), "b": np.zeros((0, N_AP_IN)),
                 "c": np.zeros((N_AP_OUT, 0)), "d": np.zeros((N_AP_OUT, N_AP_IN))}]
    if model.autopilot.pd is not None:
        return pd_schedule(model)
    out = []
    nx = None
    for i, p in enumerate(model.autopilot.discrete):
        path = f"autopilot.discrete[{i}]"
        mats = {}
        for key in "abcd":
            raw = getattr(p, key)
            try:
                arr = np.array(raw, dtype=float)
            except ValueError:
                raise InputError(f"{path}.{key}", "must be a rectangular list of lists of numbers") from None
            if arr.size == 0:
                arr = arr.reshape(0, 0)
            mats[key] = arr
        a, b, c, d = mats["a"], mats["b"], mats["c"], mats["d"]
        n = a.shape[0] if a.size else 0
        if nx is None:
            nx = n
        if n != nx:
            raise InputError(f"{path}.a", f"has {n} states; every schedule point must have {nx}")
        shapes = {"a": (n, n), "b": (n, N_AP_IN), "c": (N_AP_OUT, n), "d": (N_AP_OUT, N_AP_IN)}
        for key, shp in shapes.items():
            arr = mats[key]
            if arr.size == 0 and 0 in shp:
                mats[key] = np.zeros(shp)
            elif arr.shape != shp:
                raise InputError(f"{path}.{key}", f"must be {shp[0]} x {shp[1]}, got {arr.shape}")
            if not np.all(np.isfinite(mats[key])):
                raise InputError(f"{path}.{key}", "must be finite numbers")
        out.append({"time_s": p.time_s, **mats})
    return out


#: autopilot schedules already built, by the id of the (frozen) vehicle model they belong to.
#: A campaign chunk flies the same vehicles once per slosh model, and a schedule does not
#: depend on the slosh model (the PD law's takes ~2 of the ~3 ms a vehicle's preparation
#: costs). Each entry holds its model (so the id cannot be reused while the entry lives) and
#: with it the model's memory (~0.2 MB with a designed autopilot): the memo keeps the last
#: batch's vehicles, at least ``_SCHEDULES_MIN`` of them; oldest out first; a lock for
#: threaded Dask workers.
_SCHEDULES: dict[int, tuple[object, list[dict]]] = {}
_SCHEDULES_MIN = 16
_SCHEDULES_LOCK = threading.Lock()


def _schedule_of(model, keep: int = 0) -> list[dict]:
    """:func:`discrete_schedule` of ``model``, memoised on the model object (read-only);
    the memo keeps at most ``max(keep, _SCHEDULES_MIN)`` entries."""
    with _SCHEDULES_LOCK:
        hit = _SCHEDULES.get(id(model))
    if hit is not None and hit[0] is model:
        return hit[1]
    sched = discrete_schedule(model)
    with _SCHEDULES_LOCK:
        _SCHEDULES[id(model)] = (model, sched)
        while len(_SCHEDULES) > max(keep, _SCHEDULES_MIN):
            del _SCHEDULES[next(iter(_SCHEDULES))]
    return sched


def _launch_frame(model):
    """Launch vertical U and downrange D (ECI = ECEF at t = 0) and the body attitude on the pad.

    Body x = U (nose up), body z = D (the pitch-over tilts x toward D), y = z cross x.
    A vehicle with an ``initial_state`` has U = the local up, D = the local north, and its own
    initial attitude as the reference attitude (guidance holds it).
    """
    s = model.launch_site if model.initial_state is None else model.initial_state
    lat, lon = math.radians(s.latitude_deg), math.radians(s.longitude_deg)
    az = math.radians(s.azimuth_deg) if model.initial_state is None else 0.0
    U = np.array([math.cos(lat) * math.cos(lon), math.cos(lat) * math.sin(lon), math.sin(lat)])
    E = np.array([-math.sin(lon), math.cos(lon), 0.0])
    N = np.array([-math.sin(lat) * math.cos(lon), -math.sin(lat) * math.sin(lon), math.cos(lat)])
    D = math.cos(az) * N + math.sin(az) * E
    if model.initial_state is not None:
        C = ned_to_ecef_matrix(lat, lon) @ euler_321_dcm(*np.radians(model.initial_state.euler_321_deg))
        return U, D, C, dcm_to_quat(C)
    C = np.column_stack([U, np.cross(D, U), D])  # columns: body axes in ECI
    return U, D, C, dcm_to_quat(C)


def euler_321_dcm(yaw_rad: float, pitch_rad: float, roll_rad: float) -> np.ndarray:
    """Body -> NED direction cosines of 3-2-1 Euler angles: ``Rz(yaw) Ry(pitch) Rx(roll)``
    (``v_ned = C v_body``; yaw 90 deg turns the nose east)."""
    cy, sy = math.cos(yaw_rad), math.sin(yaw_rad)
    cp, sp = math.cos(pitch_rad), math.sin(pitch_rad)
    cr, sr = math.cos(roll_rad), math.sin(roll_rad)
    rz = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    ry = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    return rz @ ry @ rx


def dcm_to_quat(C: np.ndarray) -> tuple[float, float, float, float]:
    """Scalar-first quaternion of a body -> reference DCM (:func:`delta_sim.environment.frames.quat_from_dcm`)."""
    return tuple(float(v) for v in quat_from_dcm.py_func(*(float(c) for c in np.asarray(C).ravel())))


def compile_batch(vehicles: list[Vehicle], slosh_model: int) -> CompiledBatch:
    """Build the arrays of a batch. All vehicles must have the same tank names (in order)."""
    if not vehicles:
        raise InputError("vehicles", "at least one vehicle is required")
    tanks = vehicles[0].tank_names
    for i, v in enumerate(vehicles):
        if v.tank_names != tanks:
            raise InputError(f"vehicles[{i}].tanks", f"a batch needs the same tanks {tanks}, got {v.tank_names}")
    models = [v.model for v in vehicles]
    scheds = [_schedule_of(m, keep=len(models)) for m in models]
    n = len(models)
    nt = len(tanks)
    NA = max(len(m.aero.mach) for m in models)
    NT = max(len(m.engines.throttle) if m.engines else 1 for m in models)
    NW = max(len(m.wind.altitude_m) if m.wind else 1 for m in models)
    NPT = max(len(m.guidance.pitch_program.time_s)
              if m.guidance and m.guidance.mode == "table" else 1 for m in models)
    NM = max(max(len(m.guidance.manoeuvres) if m.guidance and m.guidance.mode != "upfg" else 0, 1)
             for m in models)
    NS = max(len(s) for s in scheds)
    NX = max(s[0]["a"].shape[0] for s in scheds)
    L = NX * NX + NX * N_AP_IN + N_AP_OUT * NX + N_AP_OUT * N_AP_IN

    P = np.zeros((n, NP))
    TP = np.zeros((n, nt, NTP))
    tables = {(i, name): flight_table(shape_of(m.tanks[name])) for i, m in enumerate(models)
              for name in tanks if shape_of(m.tanks[name]) is not None}
    NR = max([t.shape[0] for t in tables.values()] + [1])
    TT = np.zeros((n, nt, NR, SHAPE_TABLE.size))
    aero = np.zeros((n, NA, 4))
    thr = np.zeros((n, NT, 2))
    wind = np.zeros((n, NW, 3))
    pitch = np.zeros((n, NPT, 2))
    man = np.zeros((n, NM, MANOEUVRE.size))
    ap_t = np.zeros((n, NS))
    ap_m = np.zeros((n, NS, L))
    x0 = np.zeros((n, n_states(nt)))
    t_bo = np.zeros(n)
    rate = np.zeros(n)
    for i, m in enumerate(models):
        ms, xs, _, _ = structure_lump(m)
        ixx, iyy, izz, ixy, iyz, izx = structure_inertia(m)
        e = m.engines
        a = m.aero
        U, D, C, qL = _launch_frame(m)
        row = {
            "m_s": ms, "x_s": xs, "ixx_s": ixx, "iyy_s": iyy, "izz_s": izz,
            "ixy_s": ixy, "iyz_s": iyz, "izx_s": izx,
            "s_ref": a.reference_area_m2, "l_ref": a.reference_length_m,
            "b_ref": a.reference_length_m if a.span_m is None else a.span_m,
            "cmq": a.cmq_per_rad, "clp": a.clp_per_rad, "clr": a.clr_per_rad, "cnp": a.cnp_per_rad,
            "cnr": a.cmq_per_rad if a.cnr_per_rad is None else a.cnr_per_rad, "cd": a.cd,
            "v_floor": a.airspeed_floor_m_s, "damp_wrt_air": 1.0 if a.damping_rates == "air" else 0.0,
            "n_aero": len(a.mach), "n_wind": len(m.wind.altitude_m) if m.wind else 0, "n_tanks": nt,
            "ql0": qL[0], "ql1": qL[1], "ql2": qL[2], "ql3": qL[3],
            "up_x": U[0], "up_y": U[1], "up_z": U[2], "dr_x": D[0], "dr_y": D[1], "dr_z": D[2],
            "gravity": 1.0, "aero": 1.0, "earth_rate": OMEGA_EARTH,
            "gm": GM_EARTH if m.environment.gm_m3_s2 is None else m.environment.gm_m3_s2,
            "j2": J2_EARTH if m.environment.j2 is None else m.environment.j2, "re": WGS84_A,
            "ap_nx": NX, "ap_nsched": len(scheds[i]),
            "att_err_max": ATT_ERR_MAX_RAD if m.autopilot is not None else math.inf,
            "alt_floor": ALT_FLOOR_M,
            "variable_mass": 1.0 if m.dynamics.variable_mass else 0.0,
        }
        if e is not None:
            row.update({
                "t_vac": e.thrust_vac_n, "isp_g0": e.isp_vac_s * G0, "a_exit": e.nozzle_exit_area_m2,
                "x_gimbal": e.gimbal_x_m, "gimbal_lim": math.radians(e.gimbal_limit_deg),
                "gimbal_rate": math.radians(e.gimbal_rate_limit_deg_s), "act_bw": e.actuator_bandwidth_rad_s,
                "n_thr": len(e.throttle), "thrust": 1.0})
            tt = throttle_table(m)
            thr[i, :len(tt)] = tt
        else:  # unpowered: zero thrust and flow (isp 1 m/s keeps 0 / isp finite)
            row.update({"isp_g0": 1.0, "n_thr": 1, "thrust": 0.0})
        if m.roll_control is not None:
            row.update({"roll_lim": m.roll_control.torque_limit_n_m, "roll_bw": m.roll_control.bandwidth_rad_s})
        if m.guidance is None:
            row.update(guid_mode=GUID_NONE, n_pitch=1, n_man=0)
        elif m.guidance.mode == "upfg":  # steering and attitude reference: delta_sim.ascent
            row.update(guid_mode=GUID_UPFG, n_pitch=1, n_man=0,
                       steer_rate=math.radians(m.guidance.max_steering_rate_deg_s))
        else:
            row["n_man"] = len(m.guidance.manoeuvres)
            pp = m.guidance.pitch_program
            if pp.mode == "gravity_turn":
                row.update(guid_mode=GUID_GRAVITY_TURN, t_rise=pp.vertical_rise_s,
                           kick=math.radians(pp.kick_angle_deg), t_kick=pp.kick_duration_s, n_pitch=1)
            else:
                row.update(guid_mode=GUID_TABLE, n_pitch=len(pp.time_s))
                pitch[i, :len(pp.time_s), 0] = pp.time_s
                pitch[i, :len(pp.time_s), 1] = np.radians(pp.pitch_over_deg)
            for j, mv in enumerate(m.guidance.manoeuvres):
                man[i, j] = (0.0 if mv.axis == "pitch" else 1.0, 0.0 if mv.shape == "step" else 1.0,
                             mv.start_s, math.radians(mv.amplitude_deg), mv.duration_s)
        for k, v in row.items():
            P[i, VEHICLE.at(k)] = v
        fr = flow_fractions(m) if nt else {}
        for k, name in enumerate(tanks):
            t = m.tanks[name]
            TP[i, k, TP_RADIUS] = t.radius_m
            TP[i, k, TP_BOTTOM_X] = t.bottom_x_m
            TP[i, k, TP_DENSITY] = t.density_kg_m3
            TP[i, k, TP_RESIDUAL] = t.residual_kg
            TP[i, k, TP_ZETA_R] = -1.0 if t.zeta_r == "smooth_wall" else t.zeta_r
            TP[i, k, TP_ZETA_T] = -1.0 if t.zeta_t == "smooth_wall" else t.zeta_t
            TP[i, k, TP_SW_COEF] = (2.0 * math.pi / smooth_wall_coefficient(t.viscosity_m2_s, t.radius_m)
                                    if t.viscosity_m2_s else 0.0)
            TP[i, k, TP_ALPHA] = t.alpha_s
            TP[i, k, TP_FSCALE] = t.frequency_scale
            TP[i, k, TP_MSCALE] = t.mass_scale
            TP[i, k, TP_FLOW_FRAC] = fr[name]
            shp = shape_of(t)
            if shp is not None:
                tab = tables[(i, name)]
                TT[i, k, :tab.shape[0]] = tab
                TP[i, k, TP_SHAPED] = 1.0
                TP[i, k, TP_N_ROWS] = tab.shape[0]
                TP[i, k, TP_BARREL_LO], TP[i, k, TP_BARREL_HI] = barrel_fill_range(shp)
            else:
                TP[i, k, TP_BARREL_LO], TP[i, k, TP_BARREL_HI] = 0.0, math.inf
            x0[i, tank_index(k, T_MASS)] = t.load_kg
        na = len(a.mach)
        aero[i, :na] = aero_table(m)
        if m.wind:
            nw = len(m.wind.altitude_m)
            wind[i, :nw, 0] = m.wind.altitude_m
            wind[i, :nw, 1] = m.wind.east_m_s
            wind[i, :nw, 2] = m.wind.north_m_s
        for j, pt in enumerate(scheds[i]):
            ap_t[i, j] = pt["time_s"]
            am = np.zeros((NX, NX)); b = np.zeros((NX, N_AP_IN)); c = np.zeros((N_AP_OUT, NX))
            nxi = pt["a"].shape[0]
            am[:nxi, :nxi] = pt["a"]; b[:nxi] = pt["b"]; c[:, :nxi] = pt["c"]
            ap_m[i, j] = np.concatenate([am.ravel(), b.ravel(), c.ravel(), pt["d"].ravel()])
        if m.initial_state is None:
            # on the pad, rigid c.m. above the site, rotating with the Earth
            xcg = rigid_cg_station(m, {nm: m.tanks[nm].load_kg for nm in tanks}, slosh_model >= 0)
            s = m.launch_site
            site = np.array(geodetic_to_ecef(math.radians(s.latitude_deg), math.radians(s.longitude_deg),
                                             s.altitude_m))
            r = site + U * xcg
            x0[i, POS:POS + 3] = r
            x0[i, VEL:VEL + 3] = np.cross([0.0, 0.0, OMEGA_EARTH], r)
            x0[i, QUAT:QUAT + 4] = qL
            x0[i, RATE:RATE + 3] = C.T @ np.array([0.0, 0.0, OMEGA_EARTH])
        else:  # the rigid body's state from the block; the tanks keep their loads
            x0[i, :TANK0] = _initial_state(m.initial_state, qL, nt)[:TANK0]
        t_bo[i] = burnout_time(m) if e is not None else math.inf
        rate[i] = m.autopilot.rate_hz if m.autopilot is not None else 0.0
    return CompiledBatch(tanks, P, TP, TT, aero, thr, wind, pitch, man, ap_t, ap_m, x0, t_bo, rate)


def _initial_state(ini, q, n_tanks: int) -> np.ndarray:
    """The state at t = 0 (ECI = ECEF) of an ``initial_state`` block: the c.m. at the geodetic
    position, inertial velocity = Earth-relative NED velocity + omega x r, attitude ``q``
    (body -> ECI), body rates relative to inertial space as given."""
    lat, lon = math.radians(ini.latitude_deg), math.radians(ini.longitude_deg)
    r = np.array(geodetic_to_ecef(lat, lon, ini.altitude_m))
    v = ned_to_ecef_matrix(lat, lon) @ np.asarray(ini.velocity_ned_m_s, float) + np.cross([0.0, 0.0, OMEGA_EARTH], r)
    x = np.zeros(n_states(n_tanks))
    x[POS:POS + 3] = r
    x[VEL:VEL + 3] = v
    x[QUAT:QUAT + 4] = q
    x[RATE:RATE + 3] = ini.body_rates_rad_s
    return x
