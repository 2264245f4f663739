"""Margins and closed-loop slosh stability (delta_sim.control.stability).

Plant point: the representative ~140 t booster at T = 30 s (delta_sim.control.reference).
Each margin is verified against its definition: scaling the loop at the actuator input by
the critical gain puts a closed-loop root on the unit circle.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from delta_sim.control.design import DesignSpec, pitch_gains
from delta_sim.control.discretize import closed_loop, loop_at_actuator
from delta_sim.control.reference import representative_plant_point
from delta_sim.control.stability import (
    analyse_point, critical_slosh_damping, discrete_frequency_response, rigid_body_margins,
    slosh_stability,
)

DT = 0.02


@pytest.fixture(scope="module")
def pp():
    return representative_plant_point()


@pytest.fixture(scope="module")
def margins(pp):
    return rigid_body_margins(pp, pitch_gains(pp), DT)


def _max_root(pp, g, gain, slosh=False):
    return np.max(np.abs(np.linalg.eigvals(closed_loop(pp, g, DT, slosh=slosh, loop_gain=gain).A)))


def test_representative_booster_meets_6db_30deg(margins):
    assert margins.closed_loop_stable
    assert margins.meets()  # GM >= 6 dB both sides, PM >= 30 deg (NASA SP-8036 practice)
    assert margins.gm_low_db > 6.0 and margins.gm_high_db > 6.0 and margins.pm_deg > 30.0


@pytest.mark.parametrize("side", ["low", "high"])
def test_gain_margins_are_the_critical_loop_gains(pp, margins, side):
    """At g = 10^(+-GM/20) a closed-loop root sits on the unit circle; 2 % inside that gain the
    loop is stable, 2 % outside it is not."""
    g = pitch_gains(pp)
    sign = -1.0 if side == "low" else 1.0
    gc = 10.0 ** (sign * (margins.gm_low_db if side == "low" else margins.gm_high_db) / 20.0)
    assert _max_root(pp, g, gc) == pytest.approx(1.0, abs=1e-6)
    inside, outside = (gc * 1.02, gc / 1.02) if side == "low" else (gc / 1.02, gc * 1.02)
    assert _max_root(pp, g, inside) < 1.0 < _max_root(pp, g, outside)


def test_phase_margin_is_the_angle_from_minus_one_at_crossover(pp, margins):
    g = pitch_gains(pp)
    L = discrete_frequency_response(loop_at_actuator(pp, g, DT, slosh=False), [margins.crossover_rad_s])[0]
    assert abs(L) == pytest.approx(1.0, abs=1e-9)
    assert math.degrees(math.atan2(L.imag, L.real)) + 180.0 == pytest.approx(margins.pm_deg, abs=1e-6)
    # a pure delay of PM/wc at the actuator input would destabilise: check the first-order
    # consequence, that more delay (a 4 ms extra lag per 1 deg at wc ~ 2.2 rad/s) lowers PM
    slower = rigid_body_margins(replace(pp, actuator_bandwidth_rad_s=15.0), g, DT)
    assert slower.pm_deg < margins.pm_deg


def test_loop_break_at_actuator_closes_to_the_closed_loop(pp):
    """1 + L(z) = 0 at every closed-loop root: the return ratio and the interconnected closed
    loop describe the same system (checked at the rigid-body roots)."""
    g = pitch_gains(pp)
    cl = closed_loop(pp, g, DT, slosh=False)
    L = loop_at_actuator(pp, g, DT, slosh=False)
    lam = np.linalg.eigvals(cl.A)
    lam = lam[(np.abs(lam.imag) > 1e-3) & (np.abs(lam) > 0.5)]
    for z in lam:
        n = L.A.shape[0]
        val = (L.C @ np.linalg.solve(z * np.eye(n) - L.A, L.B))[0, 0] + L.D[0, 0]
        assert abs(1.0 + val) < 1e-6 * max(1.0, abs(val))


def test_light_slosh_mass_keeps_its_open_loop_frequency_and_damping(pp):
    """A tank with 1e-6 of its slosh mass cannot feel the autopilot: its closed-loop root is
    its open-loop one (Eq 1 frequency, zeta)."""
    g = pitch_gains(pp)
    light = replace(pp, slosh=tuple(replace(m, mass_kg=m.mass_kg * 1e-6) for m in pp.slosh))
    for s, m in zip(slosh_stability(light, g, DT, critical=False), light.slosh):
        assert s.freq_hz == pytest.approx(m.freq_hz, rel=1e-5)
        assert s.damping == pytest.approx(m.zeta, rel=1e-3)
        assert not s.unstable


def test_forward_lox_mode_is_destabilised_by_the_pd_loop_when_undamped(pp):
    """Measured behaviour of the representative point: alone and with no damping, the LOX
    mode (slosh mass forward of the c.m.) is slightly unstable in closed loop, the fuel mode
    (aft) is stabilised; the critical damping puts the LOX root on the unit circle."""
    g = pitch_gains(pp)
    lox_only = replace(pp, slosh=tuple(m for m in pp.slosh if m.tank == "lox"))
    s0 = slosh_stability(lox_only.with_slosh_damping(0.0), g, DT, critical=False)[0]
    assert s0.unstable and s0.damping < 0.0
    zc = critical_slosh_damping(pp, g, DT, "lox")
    assert 0.0 < zc < 0.005  # unstable only below ~0.3 %: the nominal 0.5 % is stable
    at = slosh_stability(lox_only.with_slosh_damping(zc), g, DT, critical=False)[0]
    assert at.damping == pytest.approx(0.0, abs=1e-5)
    fuel_only = replace(pp, slosh=tuple(m for m in pp.slosh if m.tank == "fuel"))
    assert critical_slosh_damping(fuel_only, g, DT, "fuel") == 0.0
    assert slosh_stability(fuel_only.with_slosh_damping(0.0), g, DT, critical=False)[0].damping > 0.0


def test_a_slow_rolloff_fails_the_requirements(pp):
    """A roll-off at 3.5 rad/s (2.3x the rigid-body bandwidth) costs the phase margin and the
    high-frequency gain margin: the requirement check must then fail."""
    g = pitch_gains(pp, DesignSpec(rolloff_rad_s=3.5))
    m = rigid_body_margins(pp, g, DT)
    assert not m.meets()
    assert m.pm_deg < 30.0 or m.gm_high_db < 6.0


def test_slosh_phase_stabilisation_depends_on_the_rolloff(pp):
    """Measured: the LOX mode's critical damping at T = 30 s changes with the roll-off
    (0.22 % at 20 rad/s, 0.055 % at 8 rad/s; 0.29 % and 0.073 % with the slosh mass at Eq 4's
    depth): the loop phase at the slosh frequency decides the sign of the control's
    contribution to the slosh damping (docs/control.md)."""
    zc20 = critical_slosh_damping(pp, pitch_gains(pp, DesignSpec(rolloff_rad_s=20.0)), DT, "lox")
    zc8 = critical_slosh_damping(pp, pitch_gains(pp, DesignSpec(rolloff_rad_s=8.0)), DT, "lox")
    assert zc20 == pytest.approx(0.0022, abs=0.0003)
    assert zc8 == pytest.approx(0.00055, abs=0.00015)


def test_analyse_point_row_document(pp):
    row = analyse_point(pp, critical=False).to_dict()
    assert set(row) >= {"t_s", "gm_low_db", "gm_high_db", "pm_deg", "crossover_rad_s", "slosh"}
    assert [s["tank"] for s in row["slosh"]] == ["lox", "fuel"]
    assert set(row["slosh"][0]) >= {"tank", "freq_hz", "damping", "unstable"}


def test_roll_margins_are_the_critical_gain_and_meet_requirements(pp):
    """Roll loop (PD, one-sample delay, 20 rad/s effector lag): at 10^(GM/20) times the loop
    gain a closed-loop root is on the unit circle; measured GM 20.5 dB, PM 54 deg."""
    import control as ct

    from delta_sim.control.design import roll_gains
    from delta_sim.control.discretize import roll_loop_at_effector
    from delta_sim.control.stability import roll_margins

    gm, pm, wc = roll_margins(pp, DesignSpec(), DT)
    assert gm > 6.0 and pm > 30.0
    L = roll_loop_at_effector(pp, roll_gains(pp, DesignSpec()), DT)
    for gain, expect in ((10 ** (gm / 20.0), "on"), (0.98 * 10 ** (gm / 20.0), "in")):
        cl = ct.feedback(gain * L, 1.0)
        r = np.max(np.abs(np.linalg.eigvals(cl.A)))
        if expect == "on":
            assert r == pytest.approx(1.0, abs=1e-6)
        else:
            assert r < 1.0
