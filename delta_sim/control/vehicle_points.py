"""PlantPoints of a vehicle file along its nominal flight.

:func:`plant_points_from_vehicle` evaluates, at the requested flight times, the vehicle's
mass properties (``delta_sim.vehicle.mass_properties``: the same functions the 6-DoF
simulator calls, so the tank fills and slosh parameters are exactly the flight values),
propulsion (``delta_sim.vehicle.propulsion``), aerodynamic tables (``delta_sim.vehicle.aero``)
and the flight condition (dynamic pressure, air-relative speed, Mach, altitude) of the
nominal trajectory.

The nominal trajectory is a flight of the production simulator, passed in by the caller
(``trajectory=``): :func:`delta_sim.sim.nominal_flight` (the 6-DoF flight of the vehicle
file with its own autopilot, all liquid rigid), so the guidance, Earth, gravity, atmosphere,
wind and vehicle code are the flight's own. (It is passed in rather than flown here because
``delta_sim.sim`` sits above this package.) Any object with ``t_s`` and channels ``q_pa``,
``mach``, ``airspeed_m_s`` and ``altitude_m`` (a :class:`delta_sim.sim.FlightResult`) serves.

The plant's speed ``V`` is the air-relative speed (the flight's ``airspeed_m_s``, wind
included), as its dynamic pressure and Mach number are: the angle of attack is measured
against the air, so ``N_alpha / V`` and the ``1 / V`` of the angle-of-attack row take the
speed the dynamic pressure was made from. (Until 2026-12-17 it was the Earth-relative
``speed_m_s``, up to 5.2 % higher on the booster's nominal flight: docs/control.md.)
"""

from __future__ import annotations

import math

import numpy as np

from delta_sim.control.plant import PlantPoint, SloshModePoint
from delta_sim.environment.atmosphere import us76
from delta_sim.errors import InputError
from delta_sim.vehicle.aero import aero_coefficients, aero_table
from delta_sim.vehicle.mass_properties import (
    combine_lumps, rigid_body_py, smooth_wall_zeta,
)
from delta_sim.vehicle.arrays import nominal_tank_masses, structure_lump
from delta_sim.vehicle.propulsion import burnout_time, throttle_table
from delta_sim.vehicle.tank_tables import fill_of, frequency_of


#: Air-relative speeds of the trajectory below this are zero (the vehicle at rest in still
#: air). Without wind the nominal flight's airspeed at lift-off is its Earth-relative speed,
#: the difference of two ECI velocities of ~400 m/s (the pad's and the Earth's rotation),
#: zero only to round-off: a compiled build with contracted multiply-adds gave 9.6e-15 m/s
#: where the uncontracted one gave 0.0. The linear plant reads V = 0 as at rest (no
#: aerodynamic term divided by V); with 1e-14 m/s and a dynamic pressure of a few Pa it had
#: N_alpha / V ~ 1e16 N s/m, and the loop analysis at T = 0 came out as nonsense. 1
#: micrometre per second is far above that round-off and far below any speed of flight or
#: wind (0.4 m/s at T = 0.1 s; the booster's ground wind is 3.2 m/s).
REST_SPEED_M_S = 1e-6


def tank_liquid_kg(model, t_s: float) -> dict[str, float]:
    """Liquid in each tank at time t of the nominal burn, kg (never below the residual)."""
    return {n: max(m, model.tanks[n].residual_kg) for n, m in nominal_tank_masses(model, t_s).items()}


def _throttle(model, t):
    tab = throttle_table(model)
    return float(np.interp(t, tab[:, 0], tab[:, 1]))


def plant_points_from_vehicle(vehicle, times_s, *, trajectory, slosh_damping: float | None = None,
                              sensor_bandwidth_rad_s: float = math.inf,
                              actuator_damping: float | None = None) -> list[PlantPoint]:
    """PlantPoints of ``vehicle`` (a :class:`delta_sim.vehicle.Vehicle`) at ``times_s``.

    ``trajectory``: the nominal flight (module docstring; :func:`delta_sim.sim.nominal_flight`).
    ``slosh_damping`` replaces every tank's ``zeta_r`` (the damping a planar wave sees;
    linear analysis uses it, docs/models.md). Times outside ``[0, burnout]`` or beyond the
    trajectory's end raise InputError.
    """
    model = vehicle.model
    t_bo = burnout_time(model)
    tab = aero_table(model)
    ms_, xs_, ixx_s, iyy_s = structure_lump(model)
    eng = model.engines
    out = []
    for t in np.atleast_1d(np.asarray(times_s, dtype=float)):
        if not (0.0 <= t <= t_bo):
            raise InputError("times_s", f"{t:g} s is outside the first-stage burn [0, {t_bo:.1f}] s")
        if t > trajectory.t_s[-1] + 1e-9:
            raise InputError("times_s", f"{t:g} s is beyond the end of the trajectory ({trajectory.t_s[-1]:.1f} s)")
        fc = {k: float(np.interp(t, trajectory.t_s, trajectory.channels[k]))
              for k in ("altitude_m", "airspeed_m_s", "mach", "q_pa")}
        if fc["airspeed_m_s"] < REST_SPEED_M_S:
            fc["airspeed_m_s"] = 0.0
        p_amb = us76(fc["altitude_m"])[1]
        thrust = max(_throttle(model, t) * eng.thrust_vac_n - p_amb * eng.nozzle_exit_area_m2, 0.0)
        ca, cna, xcp = aero_coefficients(fc["mach"], tab, tab.shape[0])
        liquids = tank_liquid_kg(model, t)
        fills = {n: fill_of(tk, liquids[n], tk.mass_scale, True) for n, tk in model.tanks.items()}
        rigid = rigid_body_py(ms_, xs_, ixx_s, iyy_s, list(fills.values()))
        lumps = [rigid] + [(f["slosh_mass_kg"], f["slosh_x_m"], 0.0, 0.0) for f in fills.values()]
        M, cm, ixx, iyy = combine_lumps(lumps)
        drag_axial = fc["q_pa"] * model.aero.reference_area_m2 * ca
        ax = (thrust - drag_axial) / M
        modes = []
        for n, tk in model.tanks.items():
            f = fills[n]
            w = frequency_of(tk, f, ax)
            if slosh_damping is not None:
                z = float(slosh_damping)
            elif tk.zeta_r == "smooth_wall":
                z = smooth_wall_zeta(tk.viscosity_m2_s, tk.radius_m, ax) * f["damping_factor"]
            else:
                z = float(tk.zeta_r)
            if f["slosh_mass_kg"] > 0.0:
                modes.append(SloshModePoint(n, f["slosh_mass_kg"], w, z, f["slosh_x_m"]))
        out.append(PlantPoint(
            t_s=float(t), mass_kg=M, inertia_pitch_kg_m2=iyy, inertia_roll_kg_m2=ixx, cm_x_m=cm,
            thrust_n=thrust, axial_accel_m_s2=ax, gimbal_x_m=eng.gimbal_x_m, q_pa=fc["q_pa"],
            velocity_m_s=fc["airspeed_m_s"], mach=fc["mach"],
            ref_area_m2=model.aero.reference_area_m2, ref_length_m=model.aero.reference_length_m,
            cn_alpha_per_rad=cna, xcp_m=xcp, cmq_per_rad=model.aero.cmq_per_rad,
            actuator_bandwidth_rad_s=eng.actuator_bandwidth_rad_s,
            gimbal_limit_rad=math.radians(eng.gimbal_limit_deg),
            gimbal_rate_limit_rad_s=math.radians(eng.gimbal_rate_limit_deg_s),
            roll_bandwidth_rad_s=model.roll_control.bandwidth_rad_s,
            roll_torque_limit_n_m=model.roll_control.torque_limit_n_m,
            actuator_damping=actuator_damping, sensor_bandwidth_rad_s=sensor_bandwidth_rad_s,
            slosh=tuple(modes)))
    return out


def design_spec_from_vehicle(vehicle, rolloff_rad_s: float | None = None):
    """The :class:`~delta_sim.control.design.DesignSpec` of the vehicle file's ``autopilot.pd``
    (defaults of DesignSpec when the file carries discrete matrices instead)."""
    from delta_sim.control.design import DesignSpec

    pd = vehicle.model.autopilot.pd
    kw = {}
    if rolloff_rad_s is not None:
        kw["rolloff_rad_s"] = rolloff_rad_s
    if pd is None:
        return DesignSpec(**kw)
    return DesignSpec(bandwidth_rad_s=pd.bandwidth_rad_s, damping_ratio=pd.damping_ratio,
                      roll_bandwidth_rad_s=pd.roll_bandwidth_rad_s,
                      roll_damping_ratio=pd.roll_damping_ratio, **kw)
