"""Compile the flight kernels on both cores when their on-disk cache is cold.

The first flight of a fresh installation compiles about forty numba functions. Most of that
time is one chain: the slosh, environment and vehicle kernels, then :func:`vehicle_rhs`
(~4 s with them on the 2-core box), then :func:`propagate`, which links it (~2 s). The
flight computer and recorder (~1.5 s), and whatever the caller does before its first flight
(``delta-sim fly`` imports python-control, ~1.5 s, and reads the vehicle), do not depend
on that chain. So, when the cache lacks the flight kernels, :func:`start` forks a child that
compiles :func:`vehicle_rhs` into the cache while this process compiles the RHS's last few
callees (the child then finds them cached), the flight computer and the recorder, and then
goes on with its own work; :func:`finish` (called by
:meth:`delta_sim.sim.Prepared.run` before the first propagation) waits for the child, and
numba then loads :func:`vehicle_rhs` from the cache while it compiles :func:`propagate`.

The compiled code is the same either way (``tests/test_precompile.py`` flies a cold
parallel and a cold serial start and compares every recorded value bit for bit), so this
only moves work between processes. Measured in docs/vehicle.md section 8.

It runs only where it is safe and useful, and otherwise compiles in this process as before:
numba's JIT enabled; Linux (``os.fork`` of a process that has loaded LLVM is not safe
everywhere, e.g. macOS); a single thread in this process (forking a
threaded process can copy locks other threads hold); not inside a worker process of a pool
(``multiprocessing.parent_process()``); ``DELTA_SIM_PARALLEL_COMPILE`` not set to ``0``.
"""

from __future__ import annotations

import atexit
import os
import signal
import sys
import threading

from numba import config as _numba_config
from numba import types as nt

from delta_sim.dynamics import propagate as _prop
from delta_sim.dynamics import vehicle_rhs as _rhs

from delta_sim.kernel_interface import (
    FLIGHT_COMPUTER_SIGNATURE, PROPAGATE_BATCH_SIGNATURE, PROPAGATE_SIGNATURE, RECORD_SIGNATURE, RHS_SIGNATURE,
)

_F8 = nt.float64
_I8 = nt.int64


def numba_types(signature) -> tuple:
    """numba argument types of a declared signature (:mod:`delta_sim.kernel_interface`):
    float64 / int64 scalars and C-contiguous arrays."""
    base = {"f8": _F8, "i8": _I8}
    return tuple(base[a.dtype] if a.ndim == 0 else nt.Array(base[a.dtype], a.ndim, "C") for a in signature)


#: argument types of the flight kernels as :class:`delta_sim.sim.Prepared` calls them
#: (tests/test_precompile.py checks they are the ones a flight compiles)
RHS_ARGS = numba_types(RHS_SIGNATURE)
FLIGHT_COMPUTER_ARGS = numba_types(FLIGHT_COMPUTER_SIGNATURE)
RECORD_ARGS = numba_types(RECORD_SIGNATURE)
PROPAGATE_ARGS = numba_types(PROPAGATE_SIGNATURE)
PROPAGATE_BATCH_ARGS = numba_types(PROPAGATE_BATCH_SIGNATURE)


def _late_callees():
    """Kernels that :func:`vehicle_rhs` calls in the second half of its body, with their
    argument types: compiled here right after the fork (~0.9 s), they are in the cache by the
    time the child's typing of the RHS reaches them (it loads them instead of compiling them),
    which balances the two processes. Latest call first. (The table lookups and the
    aerodynamic table come earlier in the RHS, and the child reaches them ~1 s after the
    fork: left to it. A cold fly's parent waited ~3 s for the child with the first four of
    these alone.)"""
    from delta_sim.dynamics import variable_mass as vm
    from delta_sim.dynamics.kinematics import quat_derivative
    from delta_sim.slosh.models import _split_damping, slosh_axial
    from delta_sim.vehicle.mass_properties import slosh_frequency, smooth_wall_zeta_fast
    from delta_sim.vehicle.propulsion import thrust_and_flow

    return ((quat_derivative, (_F8,) * 8),
            (_rhs.axial_rate, (_I8,) + (_F8,) * 6), (_rhs.affine_coefficients, (_I8,) + (_F8,) * 4),
            (slosh_axial, (_I8,) + (_F8,) * 8), (_split_damping, (_F8,) * 10),
            (smooth_wall_zeta_fast, (_F8,) * 2), (slosh_frequency, (_F8,) * 4),
            (vm.on_axis_terms, (_F8,) * 7),
            (_rhs.sin_cos, (_F8,)), (thrust_and_flow, (_F8,) * 5))


_child_pid: int | None = None
_done = False
#: True once this process has forked a compiling child (for tests and diagnostics)
forked = False


def is_cached(dispatcher, args) -> bool | None:
    """Whether numba's on-disk cache holds ``dispatcher`` compiled for ``args`` (None: unknown).

    Reads the cache index the way numba does before compiling (private numba API, hence
    the None on any surprise)."""
    try:
        cache = dispatcher._cache
        key = cache._index_key(tuple(args), dispatcher.targetctx.codegen())
        return key in cache._cache_file._load_index()
    except Exception:
        return None


def cold(batch: bool = False) -> bool:
    """True when the cache lacks the compiled flight (a first run will compile for seconds):
    the one-flight propagator, or (``batch``) it or the batch's."""
    return (is_cached(_prop.propagate, PROPAGATE_ARGS) is False
            or (batch and is_cached(_prop.propagate_batch, PROPAGATE_BATCH_ARGS) is False))


def _parallel_allowed() -> bool:
    return (os.environ.get("DELTA_SIM_PARALLEL_COMPILE", "1") != "0"
            and not _numba_config.DISABLE_JIT
            and sys.platform.startswith("linux")  # fork after LLVM and numba are loaded: Linux only
            and threading.active_count() == 1
            and _not_a_child())


def _not_a_child() -> bool:
    # multiprocessing imported here, on the cold path only: ~90 ms of a warm command's start
    import multiprocessing

    return multiprocessing.parent_process() is None


def start() -> bool:
    """Begin compiling the flight kernels (idempotent). True when a child was forked.

    Call it as early as possible in a command that will fly; :func:`finish` completes it."""
    global _child_pid, _done, forked
    if _done or _child_pid is not None:
        return _child_pid is not None
    if is_cached(_prop.propagate, PROPAGATE_ARGS) is not False:
        _done = True  # warm (or unknown): numba loads or compiles as usual
        return False
    if not _parallel_allowed() or is_cached(_rhs.vehicle_rhs, RHS_ARGS) is not False:
        _done = True
        return False
    sys.stdout.flush()
    sys.stderr.flush()
    try:
        pid = os.fork()
    except OSError:  # no process to spare: compile here, as without this module
        _done = True
        return False
    if pid == 0:  # the child: compile the RHS chain into the cache, then leave at once
        code = 1
        try:
            signal.signal(signal.SIGINT, signal.SIG_DFL)
            _rhs.vehicle_rhs.compile(RHS_ARGS)
            code = 0
        finally:
            os._exit(code)
    _child_pid = pid
    forked = True
    atexit.register(_abandon)
    # meanwhile, here: a share of the RHS's callees, then the kernels that do not need the RHS
    for dispatcher, args in _late_callees():
        dispatcher.compile(args)
    _prop.flight_computer.compile(FLIGHT_COMPUTER_ARGS)
    _prop._record.compile(RECORD_ARGS)
    return True


def finish() -> None:
    """Wait for the child of :func:`start`, if any (cheap when there is none)."""
    global _child_pid, _done
    if _child_pid is not None:
        try:
            os.waitpid(_child_pid, 0)
        except ChildProcessError:
            pass
        _child_pid = None
    _done = True


def ensure() -> None:
    """:func:`start` then :func:`finish`: what the first propagation of a process calls."""
    if not _done:
        start()
        finish()


def compile_flight() -> bool:
    """Compile every flight kernel into the cache now, on both cores when it is cold (True
    when it was cold): the one-flight propagator and the lock-step batch's. For a parent
    about to start worker processes that share the cache (a campaign's process pool): they
    then load the kernels instead of each compiling them."""
    one = is_cached(_prop.propagate, PROPAGATE_ARGS) is False
    batch = is_cached(_prop.propagate_batch, PROPAGATE_BATCH_ARGS) is False
    if not (one or batch):
        return False
    ensure()
    if one:
        _prop.propagate.compile(PROPAGATE_ARGS)
    if batch:
        _prop.propagate_batch.compile(PROPAGATE_BATCH_ARGS)
    return True


def _abandon() -> None:
    """At exit before :func:`finish`: stop the child (numba writes cache files atomically)."""
    global _child_pid
    if _child_pid is not None:
        try:
            os.kill(_child_pid, signal.SIGTERM)
            os.waitpid(_child_pid, 0)
        except (ProcessLookupError, ChildProcessError):
            pass
        _child_pid = None
