"""The package's one RK4 step (delta_sim.integrate.rk4_step) and the integrators built on it.

Issue 11: one RK4 step serves every integrator. Checked here: the step is the classical
tableau (exact on a cubic in t, the fourth-order polynomial of e^z on x' = lambda x); the
base-excited tank and the Duffing check, which call it, give bit for bit what a hand-written
loop with the previous arithmetic gives (the flight propagator's records were compared the
same way, before and after, for every slosh model: docs/architecture.md); and no other
module of the package writes its own RK4 combination.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

from delta_sim._jit import kernel
from delta_sim.analysis import hb_timedomain as hb
from delta_sim.integrate import rk4_step
from delta_sim.slosh import excitation as ex
from delta_sim.slosh.models import MODEL_NAMES

ROOT = Path(__file__).resolve().parents[1]


@kernel
def _cubic(t, x, args, out):
    (c,) = args
    out[0] = c * t ** 3


@kernel
def _linear(t, x, args, out):
    (lam,) = args
    out[0] = lam * x[0]


@kernel
def _steps(which, t0, x0, h, n, c):
    x = np.empty(1)
    x[0] = x0
    k1, k2, k3, k4, xt = np.empty(1), np.empty(1), np.empty(1), np.empty(1), np.empty(1)
    for i in range(n):
        if which == 0:
            rk4_step(_cubic, t0 + i * h, x, h, (c,), k1, k2, k3, k4, xt)
        else:
            rk4_step(_linear, t0 + i * h, x, h, (c,), k1, k2, k3, k4, xt)
    return x[0]


def test_rk4_step_is_the_classical_tableau():
    # x' = c t^3 is integrated exactly by RK4's Simpson weights: x(2) - x(0.5) = c (2^4 - 0.5^4) / 4
    assert _steps(0, 0.5, 1.0, 0.75, 2, 3.0) == pytest.approx(1.0 + 3.0 * (16.0 - 0.0625) / 4.0, rel=1e-15)
    # x' = lambda x: one step multiplies by 1 + z + z^2/2 + z^3/6 + z^4/24 (z = lambda h)
    for z in (-0.3, 0.1, -2.0):
        want = 1.0 + z + z * z / 2.0 + z ** 3 / 6.0 + z ** 4 / 24.0
        assert _steps(1, 0.0, 1.0, 0.1, 1, z / 0.1) == pytest.approx(want, rel=1e-14)
    # and the global error is fourth order: halving h divides it by ~16
    e1 = abs(_steps(1, 0.0, 1.0, 0.1, 10, -1.0) - math.exp(-1.0))
    e2 = abs(_steps(1, 0.0, 1.0, 0.05, 20, -1.0) - math.exp(-1.0))
    assert 15.0 < e1 / e2 < 17.0


@kernel
def _hand_written_base_excited(model, params, x0, dt, n_steps):
    """The loop integrate_base_excited had before issue 11 (final states only)."""
    n = x0.shape[0]
    out = np.empty((n, 4))
    k1, k2, k3, k4, st, s = (np.empty(4), np.empty(4), np.empty(4), np.empty(4), np.empty(4),
                             np.empty(4))
    h2 = 0.5 * dt
    h6 = dt / 6.0
    for i in range(n):
        args = (model, params[i])
        for j in range(4):
            s[j] = x0[i, j]
        for step in range(n_steps):
            t = step * dt
            ex._rhs(t, s, args, k1)
            for j in range(4):
                st[j] = s[j] + h2 * k1[j]
            ex._rhs(t + h2, st, args, k2)
            for j in range(4):
                st[j] = s[j] + h2 * k2[j]
            ex._rhs(t + h2, st, args, k3)
            for j in range(4):
                st[j] = s[j] + dt * k3[j]
            ex._rhs(t + dt, st, args, k4)
            for j in range(4):
                s[j] += h6 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])
        for j in range(4):
            out[i, j] = s[j]
    return out


@pytest.mark.parametrize("model", sorted(MODEL_NAMES))
def test_base_excited_tank_is_bit_identical_to_the_hand_written_loop(model):
    rng = np.random.default_rng(3)
    n = 3
    p = np.zeros((n, ex.N_PARAMS))
    p[:, ex.P_OMEGA] = 3.0 + rng.random(n)
    p[:, ex.P_GBAR] = 9.81
    p[:, ex.P_ZETA_R] = 0.005
    p[:, ex.P_ZETA_T] = 0.01
    p[:, ex.P_ALPHA] = 0.3
    p[:, ex.P_RADIUS] = 1.5
    p[:, ex.P_X0] = 0.01
    p[:, ex.P_OMEGA_F] = p[:, ex.P_OMEGA] * (0.95 + 0.1 * rng.random(n))
    x0 = 1e-2 * rng.standard_normal((n, 4))
    steps = 3000
    hist, status = ex.integrate_base_excited(model, p, x0, 0.01, steps, steps)
    assert (status == 0).all()
    np.testing.assert_array_equal(hist[:, -1], _hand_written_base_excited(model, p, x0, 0.01, steps))


@kernel
def _hand_written_duffing(z, f, e, a, v, dt, n_steps):
    """The Duffing loop as it was written before (scalar stages, ``a + 0.5 * dt * k``),
    compiled with the package's options (its multiply-adds fused, as the integrator's are)."""
    for k in range(n_steps):
        t = k * dt
        k1a, k1v = v, f * e * e * math.cos(e * t) - 2.0 * z * v - a + a * a * a / 6.0
        a2, v2 = a + 0.5 * dt * k1a, v + 0.5 * dt * k1v
        k2a, k2v = v2, f * e * e * math.cos(e * (t + 0.5 * dt)) - 2.0 * z * v2 - a2 + a2 * a2 * a2 / 6.0
        a3, v3 = a + 0.5 * dt * k2a, v + 0.5 * dt * k2v
        k3a, k3v = v3, f * e * e * math.cos(e * (t + 0.5 * dt)) - 2.0 * z * v3 - a3 + a3 * a3 * a3 / 6.0
        a4, v4 = a + dt * k3a, v + dt * k3v
        k4a, k4v = v4, f * e * e * math.cos(e * (t + dt)) - 2.0 * z * v4 - a4 + a4 * a4 * a4 / 6.0
        a += dt / 6.0 * (k1a + 2.0 * k2a + 2.0 * k3a + k4a)
        v += dt / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v)
    return a, v


def test_duffing_is_bit_identical_to_the_hand_written_loop():
    z, f, e = 0.02, 0.1, 1.1
    dt = 0.01
    a, v = _hand_written_duffing(z, f, e, 0.3, -0.1, dt, 2000)
    hist, status = hb.integrate_duffing(np.array([[z, f, e]]), np.array([[0.3, -0.1]]), dt, 2000, 2000)
    assert status[0] == 0
    assert hist[0, -1, 0] == a and hist[0, -1, 1] == v


@kernel
def _nonlinear(t, x, args, out):
    (c,) = args
    out[0] = x[1]
    out[1] = c * math.sin(t) - x[0] * x[0] * x[0] - 0.1 * x[1]


@kernel
def _written_out(t, x, h, args, k1, k2, k3, k4, xt, given):
    """The step as it was written before the loop over the stages (fourteenth pass)."""
    n = x.shape[0]
    h2 = 0.5 * h
    if not given:
        _nonlinear(t, x, args, k1)
    for j in range(n):
        xt[j] = x[j] + h2 * k1[j]
    _nonlinear(t + h2, xt, args, k2)
    for j in range(n):
        xt[j] = x[j] + h2 * k2[j]
    _nonlinear(t + h2, xt, args, k3)
    for j in range(n):
        xt[j] = x[j] + h * k3[j]
    _nonlinear(t + h, xt, args, k4)
    for j in range(n):
        x[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])


@kernel
def _both_steps(x0, h, n, given, written):
    x = x0.copy()
    k1, k2, k3, k4, xt = np.empty(2), np.empty(2), np.empty(2), np.empty(2), np.empty(2)
    for i in range(n):
        t = i * h
        if given:  # the caller evaluated the first stage, as a record does
            _nonlinear(t, x, (0.7,), k1)
        if written:
            _written_out(t, x, h, (0.7,), k1, k2, k3, k4, xt, given)
        else:
            rk4_step(_nonlinear, t, x, h, (0.7,), k1, k2, k3, k4, xt, given)
    return x


def test_the_loop_over_the_stages_is_the_written_out_step_bit_for_bit():
    # with the first stage evaluated by the step and given by the caller (a run-time flag,
    # as in the propagator), on a nonlinear right-hand side
    x0 = np.array([0.9, -0.3])
    for given in (False, True):
        got = _both_steps(x0, 0.01, 500, given, False)
        np.testing.assert_array_equal(got, _both_steps(x0, 0.01, 500, given, True))
    np.testing.assert_array_equal(_both_steps(x0, 0.01, 500, True, False), _both_steps(x0, 0.01, 500, False, False))


#: a constant the right-hand side below multiplies by: one in the compiled code per copy of it
_MARK = 1.2345678901234567


def _marked(t, x, args, out):
    (c,) = args
    out[0] = c * x[0] * _MARK


def _marked_steps(rhs):
    def steps(x0, n, given):
        x = np.empty(1)
        x[0] = x0
        k1, k2, k3, k4, xt = np.empty(1), np.empty(1), np.empty(1), np.empty(1), np.empty(1)
        for i in range(n):
            # (k1 given or not at run time, as in the propagator: a loop of three or four stages)
            if given:
                rhs(0.1 * i, x, (-1.0,), k1)
            rk4_step(rhs, 0.1 * i, x, 0.1, (-1.0,), k1, k2, k3, k4, xt, given)
        return x[0]
    return steps


def test_rk4_step_calls_its_right_hand_side_at_one_site():
    """A right-hand side that LLVM inlines (the flight's) is one copy of its code in the
    caller, not four (docs/vehicle.md section 8, fourteenth pass): the step's four
    evaluations are one call in a loop over the stages. Counted in the caller's optimised IR
    (compiled without the cache: a cached library cannot be inspected) by the RHS's
    constant; and the step is still the tableau's."""
    import struct

    from numba import njit
    from numba.core import types

    from delta_sim import _jit

    rhs = njit(**dict(_jit.kernel_options(llvm_inline=True), cache=False))(_marked)
    steps = njit(**dict(_jit.kernel_options(), cache=False))(_marked_steps(rhs))
    z = -0.1 * _MARK  # x' = -MARK x: one step multiplies by 1 + z + z^2/2 + z^3/6 + z^4/24
    for given in (False, True):
        assert steps(1.0, 3, given) == pytest.approx((1.0 + z + z * z / 2.0 + z ** 3 / 6.0 + z ** 4 / 24.0) ** 3,
                                                     rel=1e-14)
    # the RHS's constant, c * MARK folded (c = -1): in its code, once per copy
    mark = "0x%016X" % struct.unpack("<Q", struct.pack("<d", -_MARK))[0]
    ir = steps.inspect_llvm((types.float64, types.int64, types.boolean))
    body = ir[ir.index("define"):].splitlines()
    assert not any("call" in line and "7_markedB" in line for line in body)  # inlined (its mangled name)
    uses = [line for line in body if mark in line]
    assert len(uses) == 2, uses  # the caller's own first-stage call, and the step's


#: the final RK4 combination ``k1 + 2 k2 + 2 k3 + k4`` written out
_COMBINATION = re.compile(r"\+\s*2(\.0)?\s*\*\s*\w+(\[\w+\])?\s*\+\s*2(\.0)?\s*\*")
#: rigid_body.py (the check-case core) is being retired by the merge of the two rigid-body
#: cores (issue 11 item 1); remove the entry with the file.
def test_no_other_module_writes_its_own_rk4_step():
    found = []
    for d in ("delta_sim", "montecarlo", "tools"):
        for f in sorted((ROOT / d).rglob("*.py")):
            rel = f.relative_to(ROOT).as_posix()
            if _COMBINATION.search(f.read_text()):
                found.append(rel)
    assert "delta_sim/integrate.py" in found  # the pattern does find the one step
    assert sorted(set(found)) == ["delta_sim/integrate.py"]
