"""The package's one fixed-step integrator: a classical fourth-order Runge-Kutta step.

Every integrator of the package (the flight propagator
:func:`delta_sim.dynamics.propagate.propagate`, the base-excited tank
:func:`delta_sim.slosh.excitation.integrate_base_excited`, the Duffing check of the
harmonic balance :func:`delta_sim.analysis.hb_timedomain.integrate_duffing`) advances its
state with :func:`rk4_step`; they differ only in their right-hand side and in what they do
between steps (record, sample the autopilot, test for a non-finite state).

The right-hand side is an argument: a compiled function ``f(t, x, args, out)`` that writes
dx/dt at (t, x) into ``out`` and returns nothing; ``args`` is a tuple of its other
arguments (parameter rows, scratch arrays, a model id), passed through unchanged (a tuple,
not ``*args``: numba cannot inline a call with ``*args``). numba
compiles :func:`rk4_step` once per right-hand side (a dispatcher argument is a distinct type)
and, because the step is ``inline="always"``, into its caller's code (measured, with the
stages written out: a hand-written loop's speed, compile time within the noise; docs/vehicle.md
section 8). ``x``, ``xt`` and ``k1..k4`` are one array type (the loop below picks among them).

The step is Butcher's classical tableau (Hairer, Norsett & Wanner, *Solving ODEs I*,
Table II.1.2), with the arithmetic in this order, which fixes the results bit for bit::

    k1 = f(t, x)
    k2 = f(t + h/2, x + (h/2) k1)
    k3 = f(t + h/2, x + (h/2) k2)
    k4 = f(t + h,   x + h k3)
    x <- x + (h/6) (k1 + 2 k2 + 2 k3 + k4)

The four evaluations are one call of ``f`` in a loop over the stages, not four calls: a
large right-hand side that LLVM inlines (the flight's, :func:`delta_sim.dynamics.vehicle_rhs.vehicle_rhs`)
is then one copy of its code in the caller, not four (four copies made a cold start's
compilation of the propagator 2.4 s longer; docs/vehicle.md section 8, fourteenth pass).
(LLVM may still unroll the loop, and so copy the RHS, where the stage count is a constant
and the RHS small: the base-excited tank's and the Duffing check's; the flight's first stage
is skipped or not at run time.) The stage's time, input state and output are chosen in the
loop, at ~140 instructions a step; the arithmetic and its order are the tableau's above
(``tests/test_integrate.py`` compares with the written-out steps bit for bit, with the first
stage given and not, and counts the copies).
"""

from __future__ import annotations

from delta_sim._jit import kernel


@kernel(inline=True)
def rk4_step(f, t, x, h, args, k1, k2, k3, k4, xt, k1_given=False):
    """Advance ``x`` (float array, in place) from ``t`` by one RK4 step of length ``h``.

    ``f(t, x, args, out)``: the compiled right-hand side (module docstring). ``k1..k4``:
    the stage derivatives (left holding them: ``k1`` is dx/dt at the start of the step);
    ``xt``: scratch for the stage states; all of ``x``'s length. ``k1_given``: ``k1``
    already holds ``f(t, x)`` (the caller evaluated it, e.g. to record the state), so the
    first evaluation is skipped; the step is then the same bit for bit. Returns nothing.
    """
    n = x.shape[0]
    h2 = 0.5 * h
    # one call site of f (module docstring): stage c evaluates f at (tc, xin) into ko
    for c in range(1 if k1_given else 0, 4):
        if c == 0:
            tc = t
            xin = x
            ko = k1
        else:
            if c == 1:
                a = h2
                kp = k1
                ko = k2
            elif c == 2:
                a = h2
                kp = k2
                ko = k3
            else:
                a = h
                kp = k3
                ko = k4
            for j in range(n):
                xt[j] = x[j] + a * kp[j]
            tc = t + a
            xin = xt
        f(tc, xin, args, ko)
    for j in range(n):
        x[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])
