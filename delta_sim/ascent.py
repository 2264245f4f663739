"""A full ascent: the phases of a staged vehicle flown one after another on the one core.

:func:`fly` takes vehicles with ``stages`` (docs/vehicle.md "Stages and events") and flies
the phase list of :func:`delta_sim.vehicle.staging.phases`: each phase is an ordinary
one-configuration vehicle advanced by :mod:`delta_sim.sim`'s compiled propagator (a batch
of N in lock-step, each with its own phase lengths), and between phases the events act on
the state at the edge:

* **carry-over** (:func:`_carry`): the rigid-body state moves to the new configuration's
  centre of mass, ``r' = r + C (x'_cg - x_cg) e_x``, ``v' = v + omega x (r' - r)`` (the
  rigid-body velocity field; the attitude and body rates are unchanged); the liquid masses
  of the tanks that stay go on from where they were.
* **separation / jettison**: the parts leave with their momentum; the tanks of a separated
  stage and their slosh states are no longer in the state vector.
* **low-g rule**: in a coast (engine off) the liquid is held settled (an ullage-thrust
  assumption) and carried rigid (slosh model "none" for the phase), and the tanks' slosh
  states restart at rest at ignition; the ``low_g`` channel is 1 there (docs/vehicle.md).
* **closed-loop guidance** (UPFG, :mod:`delta_sim.guidance.upfg`, docs/guidance.md): at
  the guided stage's ignition the target plane through the vehicle's position is set
  (:func:`~delta_sim.environment.orbit.node_through`) and UPFG is pre-converged; then every
  guidance cycle (the compiled propagator runs a cycle's steps per call) one UPFG step with
  the sensed Delta-v writes the steering law into the flight computer's state, which steers
  every sample, and the cut-off time ``t + t_go``; once ``t_go`` is below the freeze time
  the steering and cut-off are held and the propagator ends the burn exactly at cut-off.

The phases' results are joined into one :class:`~delta_sim.sim.FlightResult` on one time
axis (flight time from lift-off): a channel exists over the whole flight and is NaN where
its tank (or part) is not in the stack; ``stages`` and ``insertion`` are filled.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Optional

import numpy as np

from delta_sim import sim as _sim
from delta_sim.dynamics import propagate as _prop
from delta_sim.dynamics.kinematics import quat_to_dcm
from delta_sim.environment.earth import WGS84_A
from delta_sim.environment.gravity import gravity_j2
from delta_sim.environment.orbit import insertion_record, node_through
from delta_sim.errors import InputError
from delta_sim.guidance.upfg import GUIDANCE_LEN, upfg_converge, upfg_init, upfg_step, upfg_target
from delta_sim.kernel_interface import (
    D_STEER_DIR, D_STEER_T, D_T_CUT, D_UPFG_GUID, DG_XCG, P_AERO, P_GM, P_ISP_G0, P_J2, P_M_S, P_QL0, P_RE, P_ROLL_REF, P_T_VAC, P_THRUST,
    POS, QUAT, RATE, T_MASS, T_Y, T_YD, T_Z, T_ZD, TANK0, TANK_BLOCK, VEL, n_states,
)
from delta_sim.vehicle import Vehicle
from delta_sim.vehicle.arrays import rigid_cg_station
from delta_sim.vehicle.propulsion import G0, burnout_time
from delta_sim.vehicle.staging import Phase, phases

#: sensed acceleration below which the guidance uses the model's F / m instead (m/s^2)
A_SENSED_MIN = 0.5


def is_staged(vehicle: Vehicle) -> bool:
    return vehicle.model.stages is not None


def _quat_to_dcm(q) -> np.ndarray:
    """Body -> ECI direction cosines of the state's quaternion (the core's own
    :func:`~delta_sim.dynamics.kinematics.quat_to_dcm`), as a 3 x 3 array."""
    return np.array(quat_to_dcm.py_func(*(float(v) for v in q))).reshape(3, 3)


class _Track:
    """What one vehicle carries from phase to phase."""

    def __init__(self, vehicle: Vehicle):
        self.vehicle = vehicle
        self.x = None            # state at the end of the last phase (its tanks)
        self.tanks: tuple = ()   # tank names of that state
        self.disc = None
        self.xcg = None          # rigid c.m. station at the end of the last phase, m
        self.t0 = 0.0            # flight time at the start of the current phase, s
        self.mem = None          # UPFG memory
        self.guid = None
        self.upfg_frozen = False
        self.v_prev = None
        self.g_prev = None
        self.t_prev = 0.0
        self.pieces = []         # (phase, FlightResult) flown
        self.ended = None        # (status, message) once the flight cannot go on
        self.cutoff_s = None
        self.t0_prev = 0.0
        self.last_phase = False
        self.steps = 0           # RK4 steps flown in the phases that ended
        self.target = None
        self.ve_guidance = None  # the exhaust velocity the guidance assumes, m/s


def _phase_vehicle(track: _Track, ph: Phase) -> Vehicle:
    """The phase's one-configuration vehicle, its tanks loaded with the liquid left now."""
    loads = {}
    if track.x is not None:
        loads = {name: float(track.x[TANK0 + TANK_BLOCK * k + T_MASS]) for k, name in enumerate(track.tanks)}
    return Vehicle.from_mapping(_loaded(ph.mapping, loads), source=f"{track.vehicle.source} [{ph.name}]")


def _loaded(mapping: dict, loads: dict) -> dict:
    """A phase's mapping with ``loads[name]`` kg of liquid in each of those tanks (a burnt-out
    stage's remainder is its load, with no residual left to burn)."""
    mp = dict(mapping)
    tanks = {}
    for name, t in mp["tanks"].items():
        t = dict(t)
        if name in loads:
            t["load_kg"] = max(loads[name], 1e-6)
            if t.get("residual_kg", 0.0) >= t["load_kg"]:
                t["residual_kg"] = 0.0
        tanks[name] = t
    mp["tanks"] = tanks
    return mp


def _carry(track: _Track, prep: _sim.Prepared, i: int, vehicle: Vehicle, ph: Phase, sloshing: bool,
           keep_slosh: bool) -> None:
    """Put vehicle i of ``prep`` in the state ``track`` ended the last phase with (module docstring)."""
    x_old = track.x
    tanks = prep.batch.tanks
    x = prep.X[i]
    masses = {}
    for k, name in enumerate(tanks):
        b = TANK0 + TANK_BLOCK * k
        if name in track.tanks:
            ko = track.tanks.index(name)
            bo = TANK0 + TANK_BLOCK * ko
            x[b + T_MASS] = x_old[bo + T_MASS]
            for off in (T_Y, T_Z, T_YD, T_ZD):
                x[b + off] = x_old[bo + off] if keep_slosh else 0.0
        masses[name] = x[b + T_MASS]
    xcg_new = rigid_cg_station(vehicle.model, masses, sloshing)
    C = _quat_to_dcm(x_old[QUAT:QUAT + 4])
    shift = C @ np.array([xcg_new - track.xcg, 0.0, 0.0])
    w_i = C @ x_old[RATE:RATE + 3]
    x[POS:POS + 3] = x_old[POS:POS + 3] + shift
    x[VEL:VEL + 3] = x_old[VEL:VEL + 3] + np.cross(w_i, shift)
    x[QUAT:QUAT + 4] = x_old[QUAT:QUAT + 4]
    x[RATE:RATE + 3] = x_old[RATE:RATE + 3]
    ns0 = n_states(0)
    if keep_slosh:  # the same engine and flight computer go on (a jettison in the burn)
        x[RATE + 3:ns0] = x_old[RATE + 3:ns0]
        prep.DISC[i, :] = track.disc[:prep.DISC.shape[1]]
    # hold the attitude the stack has (guidance "none" holds the reference attitude)
    prep.batch.P[i, P_QL0:P_QL0 + 4] = x_old[QUAT:QUAT + 4]


def _upfg_start(track: _Track, prep: _sim.Prepared, i: int, vehicle: Vehicle) -> Optional[str]:
    """Target plane, pre-convergence and the roll reference at a guided stage's ignition."""
    tg = vehicle.model.target_orbit
    P = prep.batch.P[i]
    mu = float(P[P_GM])
    x = prep.X[i]
    r, v = x[POS:POS + 3].copy(), x[VEL:VEL + 3].copy()
    rp = WGS84_A + tg.perigee_alt_m  # the target's altitudes are above the equatorial radius
    ra = WGS84_A + tg.apogee_alt_m
    speed = math.sqrt(mu * (2.0 / rp - 2.0 / (rp + ra)))
    inc = math.radians(tg.inclination_deg)
    target = upfg_target(rp, speed, 0.0, inc, node_through(r, v, inc))
    m0 = _mass(prep, i)
    g = vehicle.model.guidance
    # the exhaust velocity the guidance assumes (the file's, not a dispersed truth)
    track.ve_guidance = float(P[P_ISP_G0]) if g.assumed_isp_vac_s is None else g.assumed_isp_vac_s * G0
    ve = track.ve_guidance
    mem = upfg_init(0.0, r, v, target, mu)
    guid = np.zeros(GUIDANCE_LEN)
    # pre-convergence is linear (about 0.9 per cycle from a low staging): up to 200 cycles
    if upfg_converge(0.0, r, v, float(P[P_T_VAC]) / m0, ve, target, mem, guid, mu, max_iter=200) < 0:
        return "the upper-stage guidance (UPFG) did not converge at ignition"
    track.mem, track.guid, track.target = mem, guid, target
    track.v_prev, track.t_prev = v, 0.0
    track.g_prev = np.array(gravity_j2(r[0], r[1], r[2], mu, float(P[P_J2]), float(P[P_RE])))
    track.upfg_frozen = False
    # body y stays nearest the orbit normal on the side the first stage's body y points
    C = _quat_to_dcm(x[QUAT:QUAT + 4])
    iy = target[3:6]
    track.roll_ref = iy if float(np.dot(C[:, 1], iy)) >= 0.0 else -iy
    P[P_ROLL_REF:P_ROLL_REF + 3] = track.roll_ref
    # the steering-rate limit starts from the body axis the stage has at ignition
    prep.DISC[i, D_STEER_DIR:D_STEER_DIR + 3] = C[:, 0]
    prep.DISC[i, D_STEER_T] = 0.0
    _write_guidance(track, prep, i, 0.0)
    return None


def _mass(prep: _sim.Prepared, i: int) -> float:
    """The vehicle's mass now: structure plus the liquid in its tanks, kg."""
    x = prep.X[i]
    return float(prep.batch.P[i, P_M_S] + sum(x[TANK0 + TANK_BLOCK * k + T_MASS] for k in range(len(prep.batch.tanks))))


def _write_guidance(track: _Track, prep: _sim.Prepared, i: int, t: float) -> None:
    prep.DISC[i, D_UPFG_GUID:D_UPFG_GUID + GUIDANCE_LEN] = track.guid
    prep.DISC[i, D_T_CUT] = t + track.guid[7]


def _upfg_cycle(track: _Track, prep: _sim.Prepared, i: int, t: float, freeze_s: float) -> None:
    """One guidance cycle at phase time t (module docstring)."""
    P = prep.batch.P[i]
    mu = float(P[P_GM])
    x = prep.X[i]
    r, v = x[POS:POS + 3].copy(), x[VEL:VEL + 3].copy()
    g = np.array(gravity_j2(r[0], r[1], r[2], mu, float(P[P_J2]), float(P[P_RE])))
    dt = t - track.t_prev
    dv = v - track.v_prev - 0.5 * (g + track.g_prev) * dt  # sensed (non-gravitational) Delta-v
    ve = track.ve_guidance
    # the thrust acceleration *now* from the cycle's sensed |dv|: for constant thrust and v_e,
    # a(t) = v_e / (tau - t) and |dv| = v_e ln((tau + dt) / tau) over the cycle, so
    # tau = dt / (exp(|dv| / v_e) - 1) (|dv| / dt, the cycle's mean, lags by half a cycle and
    # made a 2.3 km apogee bias)
    a = ve * math.expm1(float(np.linalg.norm(dv)) / ve) / dt if dt > 0.0 else 0.0
    if not a > A_SENSED_MIN:
        a = float(P[P_T_VAC]) / _mass(prep, i)
    track.v_prev, track.g_prev, track.t_prev = v, g, t
    tgo = upfg_step(t, r, v, a, ve, dv, track.target, track.mem, track.guid, mu)
    if not (math.isfinite(tgo) and tgo > 0.0):
        track.upfg_frozen = True  # hold the last steering and cut-off
        return
    _write_guidance(track, prep, i, t)
    if tgo < freeze_s:
        track.upfg_frozen = True


def fly(vehicles: list[Vehicle], *, slosh_model: str = "bauer", duration_s: float | None = None,
        dt_s: float = 0.005, output_rate_hz: float = 20.0,
        progress: Optional[Callable[[int, int], None]] = None) -> list:
    """Fly staged vehicles from lift-off to the end of the last stage, or for ``duration_s``
    of flight time (module docstring); a list of :class:`~delta_sim.sim.FlightResult`, one
    per vehicle. ``progress(steps_done, steps_total)`` (RK4 steps of the batch, the total from
    the longest possible flight, :func:`delta_sim.vehicle.staging.nominal_length_s`) is called
    between compiled chunks, as :func:`delta_sim.sim.simulate` does."""
    tracks = [_Track(v) for v in vehicles]
    plist = [phases(v.model) for v in vehicles]
    names = [p.name for p in plist[0]]
    for j, pl in enumerate(plist[1:], 1):
        if [p.name for p in pl] != names:
            raise InputError(f"vehicles[{j}].stages", "a batch of staged vehicles needs the same stages and events")
    _sim.check_options(slosh_model, duration_s, dt_s, output_rate_hz)
    total_phases = len(names)
    from delta_sim.vehicle.staging import nominal_length_s

    longest = [nominal_length_s(v.model) if duration_s is None else min(duration_s, nominal_length_s(v.model))
               for v in vehicles]
    steps_total = int(sum(math.ceil(t / dt_s) for t in longest))

    def report(prep=None, live=()):
        if progress is None:
            return
        done = sum(t.steps for t in tracks)
        if prep is not None:
            done += int(np.minimum(prep.n_done, prep.n_total).sum())
        progress(min(done, steps_total), steps_total)

    for n_ph in range(total_phases):
        live = [i for i, t in enumerate(tracks) if t.ended is None]
        if not live:
            break
        ph = plist[live[0]][n_ph]  # the phases' kinds and ends are the same for every vehicle
        model = "none" if ph.kind == "coast" else slosh_model
        pvs = [_phase_vehicle(tracks[i], plist[i][n_ph]) for i in live]
        end = []
        for i, pv in zip(live, pvs):
            p_i = plist[i][n_ph]
            if p_i.ends == "time":
                end.append(p_i.duration_s)
            else:  # burnout, or the guidance's cut-off before it
                end.append(burnout_time(pv.model))
            if duration_s is not None and tracks[i].t0 + end[-1] >= duration_s:
                end[-1] = duration_s - tracks[i].t0
                tracks[i].last_phase = True
        prep = _sim.prepare(pvs, model, dt_s=dt_s, output_rate_hz=output_rate_hz, end_s=np.array(end))
        b = prep.batch
        sloshing = model != "none"
        for j, (i, pv) in enumerate(zip(live, pvs)):
            tr = tracks[i]
            if not ph.aero:
                b.P[j, P_AERO] = 0.0
            if ph.kind == "coast":
                b.P[j, P_THRUST] = 0.0
            if tr.x is not None:
                prev = plist[i][n_ph - 1]
                keep = prev.kind == "powered" and ph.kind == "powered" and prev.stage == ph.stage
                _carry(tr, prep, j, pv, ph, sloshing, keep)
            if ph.upfg:
                if tr.mem is None or ph.stage != plist[i][n_ph - 1].stage or plist[i][n_ph - 1].kind != "powered":
                    msg = _upfg_start(tr, prep, j, pv)
                    if msg is not None:  # the stage is not flown: a failure, with its reason
                        prep.status[j] = _prop.LIMITS
                        prep.fail_code[j] = _prop.LIM_GUIDANCE
                        prep.fail_t[j] = 0.0
                else:  # the burn goes on: the guidance's time origin moves to this phase's start
                    shift = tr.t0 - tr.t0_prev
                    tr.guid[6] -= shift
                    tr.t_prev -= shift
                    prep.DISC[j, D_UPFG_GUID:D_UPFG_GUID + GUIDANCE_LEN] = tr.guid
                    b.P[j, P_ROLL_REF:P_ROLL_REF + 3] = tr.roll_ref
                    prep.DISC[j, D_T_CUT] = tr.disc[D_T_CUT] - shift
                    prep.DISC[j, D_STEER_T] = tr.disc[D_STEER_T] - shift
        if ph.upfg:
            freeze = [float(pv.model.guidance.freeze_tgo_s) for pv in pvs]
            cyc = _sim._steps_ratio(float(pvs[0].model.guidance.cycle_s), dt_s, "guidance.cycle_s", "the guidance")
            while np.any(prep.status == _prop.RUNNING):
                prep.run(cyc)
                for j, i in enumerate(live):
                    tr = tracks[i]
                    if prep.status[j] == _prop.RUNNING and not tr.upfg_frozen:
                        _upfg_cycle(tr, prep, j, float(prep.n_done[j]) * dt_s, freeze[j])
                report(prep)
        else:
            _sim.run_prepared(prep, None if progress is None else (lambda d, t: report(prep)))
        res = _sim.results_from(prep)
        ns = prep.X.shape[1]
        for j, i in enumerate(live):
            tr = tracks[i]
            r = res[j]
            p_i = plist[i][n_ph]
            tr.pieces.append((p_i, r, tr.t0))
            tr.steps += int(prep.n_done[j])
            t_end = float(r.t_s[-1]) if len(r.t_s) else 0.0
            if r.status != "ok":  # the message's time is the phase's: say the flight's
                local = f"t = {prep.fail_t[j]:.3f} s"
                tr.ended = (r.status, f"{p_i.name}: " + r.message.replace(local, f"t = {tr.t0 + prep.fail_t[j]:.3f} s"))
                continue
            if tr.last_phase:  # the requested duration ends the flight in this phase
                tr.ended = ("ok", f"flew to {tr.t0 + t_end:.3f} s (the requested duration, in {p_i.name})")
                continue
            tr.x = prep.X[j].copy()
            tr.tanks = prep.batch.tanks
            tr.disc = prep.DISC[j].copy()
            tr.xcg = float(prep.rec[j, 1 + ns + DG_XCG, int(prep.n_rec[j]) - 1])
            if p_i.ends == "cutoff":
                cut = float(prep.DISC[j, D_T_CUT])
                if t_end < cut - 1e-9:
                    tr.ended = ("depleted", f"{p_i.name}: propellant depleted at t = {tr.t0 + t_end:.3f} s, "
                                            f"{cut - t_end:.1f} s before the guidance's cut-off")
                else:
                    tr.cutoff_s = tr.t0 + t_end
            tr.t0_prev = tr.t0
            tr.t0 = tr.t0 + t_end
        report()
    return [_join(tr, slosh_model, dt_s) for tr in tracks]


def _join(tr: _Track, slosh_model: str, dt_s: float):
    """One FlightResult over the whole flight from the phases flown (module docstring)."""
    from dataclasses import replace

    pieces = tr.pieces
    names: list[str] = []
    for _, r, _ in pieces:
        for k in r.channels:
            if k not in names:
                names.append(k)
    # drop the first row of every phase after the first (it repeats the previous phase's last time)
    parts_t, cols = [], {k: [] for k in names}
    stage_col, lowg_col = [], []
    for n, (ph, r, t0) in enumerate(pieces):
        sl = slice(1, None) if n > 0 else slice(None)
        t = r.t_s[sl] + t0
        parts_t.append(t)
        for k in names:
            a = r.channels.get(k)
            cols[k].append(a[sl] if a is not None else np.full(len(t), np.nan))
        stage_col.append(np.full(len(t), float(ph.stage)))
        lowg_col.append(np.full(len(t), 1.0 if ph.kind == "coast" else 0.0))
    t_s = np.concatenate(parts_t)
    ch = {k: np.concatenate(v) for k, v in cols.items()}
    ch["stage_index"] = np.concatenate(stage_col)
    ch["low_g"] = np.concatenate(lowg_col)
    status, message = "ok", ""
    if tr.ended is not None:
        status, message = tr.ended
        if status == "depleted":  # the flight is fine; it did not reach orbit (insertion_reason)
            status = "ok"
    last_ph = pieces[-1][0]
    insertion = None
    summ = {}
    for k in ("max_q_pa", "max_attitude_error_deg", "max_roll_rate_deg_s", "max_gimbal_deg"):
        summ[k] = float(np.nanmax([r.summary[k] for _, r, _ in pieces]))
    model = tr.vehicle.model
    for st in model.stages:  # every tank has its keys, NaN for a stage not flown
        for n_, tank in st.tanks.items():
            summ[f"tank.{n_}.max_slosh_amplitude_m"] = math.nan
            summ[f"tank.{n_}.radius_m"] = float(tank.radius_m)
    for _, r, _ in pieces:
        for k, val in r.summary.items():
            if k.endswith("max_slosh_amplitude_m") and not math.isnan(val):
                summ[k] = val if math.isnan(summ[k]) else max(summ[k], val)
    fin = pieces[-1][1].summary
    for k in ("altitude_m", "speed_m_s", "inertial_speed_m_s", "mach"):
        summ[k] = fin[k]
    summ["final_time_s"] = float(t_s[-1])
    first = [r for ph, r, _ in pieces if ph.stage == 0 and ph.kind == "powered"]
    summ["burnout_time_s"] = first[-1].summary["burnout_time_s"] if first else math.nan
    if tr.cutoff_s is not None:
        r_eci = np.array([ch["eci_x_m"][-1], ch["eci_y_m"][-1], ch["eci_z_m"][-1]])
        v_eci = np.array([ch["eci_vx_m_s"][-1], ch["eci_vy_m_s"][-1], ch["eci_vz_m_s"][-1]])
        insertion = insertion_record(r_eci, v_eci, tr.cutoff_s)
        message = message or f"orbit insertion at t = {tr.cutoff_s:.3f} s (guidance cut-off)"
        for k in ("time_s", "perigee_alt_m", "apogee_alt_m", "inclination_deg", "eccentricity"):
            summ[f"insertion.{k}"] = insertion[k]
    else:
        for k in ("time_s", "perigee_alt_m", "apogee_alt_m", "inclination_deg", "eccentricity"):
            summ[f"insertion.{k}"] = math.nan
        if not message:
            message = f"flew to {t_s[-1]:.3f} s ({last_ph.event})"
    summ["insertion.reached"] = 1.0 if insertion is not None else 0.0
    stages = []
    for k, st in enumerate(model.stages):
        ign = next((t0 for ph, _, t0 in pieces if ph.stage == k and ph.kind == "powered"), None)
        stage_phases = [(ph, t0, r) for ph, r, t0 in pieces if ph.stage == k]
        end_t = None
        sep_t = None
        for ph, t0, r in stage_phases:
            if not len(r.t_s):  # not flown (e.g. the guidance found no solution at ignition)
                continue
            t_end = t0 + float(r.t_s[-1])
            if ph.kind == "powered" and ph.event in ("burnout", "cutoff", "separation"):
                end_t = t_end
            if ph.event == "separation":
                sep_t = t_end
        stages.append({"name": st.name, "ignition_s": ign, "burnout_s": end_t, "separation_s": sep_t,
                       "tanks": list(st.tanks)})
    tank_stage = {n: st.name for st in model.stages for n in st.tanks}
    phase_times = [(ph.name, ph.stage, ph.kind, t0, t0 + (float(r.t_s[-1]) if len(r.t_s) else 0.0))
                   for ph, r, t0 in pieces]
    base = pieces[0][1]
    return replace(base, status=status, message=message, t_s=t_s, channels=ch, summary=summ,
                   tanks=tuple(tank_stage), stages=tuple(stages), insertion=insertion,
                   meta={"vehicle": tr.vehicle.name, "source": tr.vehicle.source, "slosh_model": slosh_model,
                         "dt_s": float(dt_s), "tank_stage": tank_stage, "phases": phase_times,
                         "insertion_reason": None if insertion is not None else message})


def flight_facts(vehicle: Vehicle, *, slosh_model: str, duration_s, dt_s: float, output_rate_hz: float) -> dict:
    """:func:`delta_sim.sim.flight_facts` of a staged vehicle: the run options checked, the
    longest flight (every stage's full burn and delay, or ``duration_s``), the channels of
    every phase, the longest slosh period of any powered phase's tanks and the first stage's
    guidance transients."""
    from delta_sim.vehicle.staging import first_autopilot_rate, nominal_length_s

    m = vehicle.model
    full = nominal_length_s(m)
    flight_s = full if duration_s is None else min(float(duration_s), full)
    _sim.check_options(slosh_model, duration_s, dt_s, output_rate_hz, first_autopilot_rate(m),
                       flight_s=flight_s, with_rates=True)
    period, forcing, names = 0.0, 0.0, []
    for ph in phases(m):
        if ph.kind != "powered":
            continue
        pv = Vehicle.from_mapping(ph.mapping, source=vehicle.source)
        f = _sim.flight_facts(pv, slosh_model=slosh_model, duration_s=None, dt_s=dt_s, output_rate_hz=output_rate_hz)
        period = max(period, f["slosh_period_max_s"])
        if ph.stage == 0:
            forcing = max(forcing, f["forcing_s"])
        names += [c for c in f["channels"] if c not in names]
    names += ["stage_index", "low_g"]
    return {"flight_s": flight_s, "steps": int(math.ceil(flight_s / dt_s - 1e-9)), "channels": tuple(names),
            "slosh_period_max_s": period, "forcing_s": forcing, "autopilot_rate_hz": first_autopilot_rate(m)}


def nominal_ascent(vehicle: Vehicle):
    """The nominal full ascent the upper stages' autopilots are designed on and their
    stability analysed along: the staged vehicle as given (its autopilot sections), all
    liquid rigid (slosh "none", as :func:`delta_sim.sim.nominal_flight`). InputError (field
    ``vehicle``) if it does not reach the end of its last stage."""
    res = fly([vehicle], slosh_model="none")[0]
    if res.status != "ok":
        raise InputError("vehicle", f"the nominal ascent (slosh 'none') failed: {res.status}: {res.message}")
    return res


@dataclass(frozen=True)
class Segment:
    """A powered phase of a nominal ascent, as the linear analysis sees it: the phase's
    one-configuration vehicle (tanks loaded as the nominal flight had them at the phase's
    start) and the nominal flight over the phase in phase time (0 at the phase's start)."""

    stage: int
    stage_name: str
    phase: str
    vehicle: Vehicle
    trajectory: object  #: a FlightResult: t_s from 0, the nominal channels
    t_ignition_s: float  #: flight time of the stage's ignition
    t_start_s: float  #: flight time of the phase's start
    t_end_s: float


def powered_segments(vehicle: Vehicle, nominal) -> list[Segment]:
    """The powered phases of ``nominal`` (a :func:`nominal_ascent` of ``vehicle``)."""
    from dataclasses import replace

    plist = phases(vehicle.model)
    times = nominal.meta["phases"]
    out = []
    t_ign = {}
    for ph, (name, k, kind, t0, t1) in zip(plist, times):
        if kind != "powered" or t1 <= t0:
            continue
        t_ign.setdefault(k, t0)
        loads = {n: float(np.interp(t0, nominal.t_s, nominal.channels[f"tank.{n}.liquid_mass_kg"]))
                 for n in ph.mapping["tanks"]}
        pv = Vehicle.from_mapping(_loaded(ph.mapping, loads), source=f"{vehicle.source} [{name}]")
        sel = (nominal.t_s >= t0 - 1e-9) & (nominal.t_s <= t1 + 1e-9)
        traj = replace(nominal, t_s=nominal.t_s[sel] - t0, channels={c: v[sel] for c, v in nominal.channels.items()})
        out.append(Segment(k, ph.stage_name, name, pv, traj, t_ign[k], t0, t1))
    return out
