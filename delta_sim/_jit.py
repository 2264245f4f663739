"""How the package compiles its numeric kernels: one decorator, one set of numba options.

Every compiled function of the package is ``@kernel`` (or ``@kernel(...)``)::

    @kernel
    def us76(alt_m): ...

    @kernel(refcount=False, python_entry=False)
    def solve6_coupled(...): ...

Options, and why (measured on the 2-core box with an empty cache; docs/vehicle.md section 8):

* ``cache=True``: compiled code is kept on disk (``__pycache__`` beside the source, or
  ``NUMBA_CACHE_DIR``); :mod:`delta_sim._numba_cache` (run when this module is imported)
  drops it when a compiled source changes.
* ``error_model="numpy"``: IEEE arithmetic (x / 0 gives inf or nan, which the propagator
  reports as a non-finite state) instead of a zero test and a Python exception path per
  division: less code to compile and no branch in the hot path. Results are unchanged
  wherever the divisor is non-zero.
* ``fastmath={"contract"}``: LLVM may fuse a multiplication and the addition that uses it
  into one fused multiply-add (FMA), which rounds once where the pair rounded twice; no other
  fast-math licence (no reassociation, no reciprocals, NaN and inf kept). The booster's
  150 s flight falls from 512 M to 456 M instructions (issue 15, docs/vehicle.md section 8).
  Results move at round-off against an uncontracted build; what that touched, measured:
  the frozen designed autopilot's matrices (1e-14 relative, regenerated), the lift-off speed
  of the nominal flight (0.0 became 9.6e-15 m/s: delta_sim.control.vehicle_points now calls
  speeds under 1 um/s rest) and the sign of ``L^2 - r^2`` exactly on a spherical pendulum's
  boundary (the rounding error of ``L^2``: ``slosh.models.sphere_s2`` now compares first).
  Where the CPU has no FMA (x86 before 2013), nothing is fused: such a host rounds each
  product as the uncontracted build did, so it reproduces neither the committed references
  made on an FMA host (the designed vehicle file) nor an FMA host's flights to the bit.
* ``no_cfunc_wrapper=True``: no C-ABI entry point. Nothing here takes a kernel's address;
  numba builds one for every function otherwise (~15 ms of compilation each).
* ``python_entry=False`` (numba's ``no_cpython_wrapper``) for private helpers that only
  compiled code calls: no Python entry point (~20 ms less compilation each). A Python call
  of such a function crashes the interpreter (numba does not check), so it is allowed only
  for underscore names, and ``tests/test_jit.py`` checks that no plain Python code calls one.
* ``refcount=False`` (numba's ``_nrt=False``) for allocation-free functions on the per-step
  path: no atomic reference-count updates of the array arguments and views (they were a fifth
  of the flight's time). A function that allocates must keep the default.
* ``inline=True`` (numba's ``inline="always"``) for a small function that takes a compiled
  function as an argument (:func:`delta_sim.integrate.rk4_step`): numba inlines its IR into
  each caller, so the argument is a known function there and nothing extra is compiled.
  Also for a hot callee of the RHS that LLVM leaves as a call (:func:`delta_sim.slosh.models.slosh_accel`,
  :func:`delta_sim.environment.atmosphere.us76`, :func:`delta_sim.dynamics.vehicle_rhs.solve6_coupled`):
  inlined, the call's argument and tuple traffic goes (-14.3 M and -9.4 M instructions of a
  ~550 M booster flight, bit-identical results; docs/vehicle.md "Performance"). A Python call
  still compiles it as a normal function. (numba's inliner refuses a call with ~40 scalar
  arguments: ``solve6_coupled`` takes its matrix and right-hand side as two tuples. Inlining
  ``tank_fill_rates`` was measured and made the flight 1.3 M instructions dearer.)
"""

from __future__ import annotations

from numba import njit

from delta_sim._numba_cache import drop_stale_caches

# Before the first kernel of the package is defined: drop this package's numba caches that
# predate an edit of a compiled source (numba keys each cache on its own file only).
drop_stale_caches()

BASE_OPTIONS = {"cache": True, "error_model": "numpy", "no_cfunc_wrapper": True, "fastmath": {"contract"}}


def kernel_options(*, refcount: bool = True, python_entry: bool = True, inline: bool = False) -> dict:
    """The numba options :func:`kernel` passes for these choices."""
    opts = dict(BASE_OPTIONS)
    if inline:
        opts["inline"] = "always"
    if not refcount:
        opts["_nrt"] = False
    if not python_entry:
        opts["no_cpython_wrapper"] = True
    return opts


def kernel(fn=None, *, refcount: bool = True, python_entry: bool = True, inline: bool = False):
    """``numba.njit`` with the package's options (module docstring); bare or with arguments."""
    opts = kernel_options(refcount=refcount, python_entry=python_entry, inline=inline)

    def compile_(f):
        if not python_entry and not f.__name__.startswith("_"):
            # numba gives no error for a Python call of such a function: it crashes the
            # interpreter. Private names keep that risk inside the module that owns them.
            raise ValueError(f"kernel {f.__qualname__}: python_entry=False is for private "
                             "(underscore) helpers that only compiled code calls")
        return njit(**opts)(f)

    return compile_ if fn is None else compile_(fn)
