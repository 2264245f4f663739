"""Compile the flight kernels on both cores when their on-disk cache is cold.

The first flight of a fresh installation compiles about forty numba functions. Most of that
time is one chain: the slosh, environment and vehicle kernels, then :func:`vehicle_rhs`
and its seven parts (~6 s on the 2-core box), then :func:`propagate`, which links it (~1.9 s). The
flight computer and recorder (~1.5 s), and whatever the caller does before its first flight
(``delta-sim fly`` imports python-control, ~1.5 s, and reads the vehicle), do not depend
on that chain. So, when the cache lacks the flight kernels, :func:`start` forks a child that
compiles :func:`vehicle_rhs` (its parts first, each a kernel of its own) and the records'
copy of it, :func:`vehicle_rhs_full` (~0.3 s), into the cache while
this process compiles the RHS's callees and its last part (the child then finds them
cached), the flight computer, the recorder and the kernels the
autopilot design calls, and then goes on with its own work; :func:`finish` (called by
:meth:`delta_sim.sim.Prepared.run` before the first propagation) waits for the child, and
numba then loads both from the cache while it compiles :func:`propagate` (LLVM inlines the
RHS into its RK4 stages). When the batch's kernels are cold too (``start(batch=True)``: a
campaign's first run), this process compiles the batch's RHS meanwhile, and the child, done
with its RHS first, compiles the batch RHS's last two parts and :func:`propagate` (this
process then loads it).

Both processes compile with the garbage collector set for it (:func:`few_collections`).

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
import contextlib
import gc
import os
import signal
import sys
import threading

from numba import config as _numba_config
from numba import types as nt

from delta_sim.dynamics import propagate as _prop
from delta_sim.dynamics import vehicle_rhs as _rhs

from delta_sim.kernel_interface import (
    LANES, FLIGHT_COMPUTER_SIGNATURE, PROPAGATE_BATCH_SIGNATURE, PROPAGATE_SIGNATURE, RECORD_SIGNATURE, RHS_LANES_SIGNATURE,
    RHS_SIGNATURE,
)

_F8 = nt.float64
_I8 = nt.int64
#: a one-vehicle row (state, parameters, workspace) and a table, as the flight passes them
_VEC = nt.Array(_F8, 1, "C")
_TABLE = nt.Array(_F8, 2, "C")


def numba_types(signature) -> tuple:
    """numba argument types of a declared signature (:mod:`delta_sim.kernel_interface`):
    float64 / int64 scalars and C-contiguous arrays."""
    base = {"f8": _F8, "i8": _I8}
    return tuple(base[a.dtype] if a.ndim == 0 else nt.Array(base[a.dtype], a.ndim, "C") for a in signature)


#: argument types of the flight kernels as :class:`delta_sim.sim.Prepared` calls them
#: (tests/test_precompile.py checks they are the ones a flight compiles)
RHS_ARGS = numba_types(RHS_SIGNATURE)
#: :func:`vehicle_rhs_full`'s: the RHS's without the mode
RHS_FULL_ARGS = RHS_ARGS[:-1]
FLIGHT_COMPUTER_ARGS = numba_types(FLIGHT_COMPUTER_SIGNATURE)
RECORD_ARGS = numba_types(RECORD_SIGNATURE)
PROPAGATE_ARGS = numba_types(PROPAGATE_SIGNATURE)
PROPAGATE_BATCH_ARGS = numba_types(PROPAGATE_BATCH_SIGNATURE)
RHS_LANES_ARGS = numba_types(RHS_LANES_SIGNATURE)


def _rhs_callees():
    """The kernels :func:`vehicle_rhs` calls (numba compiles them as it types the RHS), with
    their argument types, in the order the child should find them cached: compiled here right
    after the fork (~2 s), each is in the cache before the child's typing of the RHS, which
    starts ~2 s after the fork, reaches it, and the child loads it instead of compiling it.
    First those of the RHS's first half in the order it calls them, then those of its second
    half, latest call first. (With the second half's alone, ~0.9 s, the child compiled the
    first half's itself, ~1.1 s of a cold fly's critical path: docs/vehicle.md section 8.)"""
    from delta_sim.dynamics import variable_mass as vm
    from delta_sim.dynamics.kinematics import quat_derivative, quat_to_dcm
    from delta_sim.environment.atmosphere import upper_kinetic_temperature
    from delta_sim.environment.gravity import gravity_j2
    from delta_sim.slosh.models import _split_damping, slosh_axial_with
    from delta_sim.vehicle.mass_properties import slosh_frequency, smooth_wall_zeta_fast, tank_fill, tank_fill_rates
    from delta_sim.vehicle.propulsion import table_interp, table_interp2_from, table_slope, thrust_and_flow

    table = _TABLE
    one, two = nt.literal(1), nt.literal(2)
    first = ((_rhs.geodetic_fast, (_F8,) * 3), (upper_kinetic_temperature, (_F8,)),
             (table_interp2_from, (_F8, table, _I8, one, two, _I8)),
             (tank_fill, (_F8,) * 5 + (nt.boolean,)),
             (tank_fill_rates, (_F8,) * 4 + (nt.boolean,) + (_F8,) * 6),
             (gravity_j2, (_F8,) * 6), (quat_to_dcm, (_F8,) * 4), (_rhs.atan2_fast, (_F8,) * 2),
             (table_interp, (_F8, table, _I8, one)), (table_slope, (_F8, table, _I8, one)))
    second = ((quat_derivative, (_F8,) * 8),
              (_rhs.axial_rate_with, (_I8,) + (_F8,) * 7), (_rhs.affine_coefficients_with, (_I8,) + (_F8,) * 6),
              (slosh_axial_with, (_I8,) + (_F8,) * 9), (_split_damping, (_F8,) * 10),
              (smooth_wall_zeta_fast, (_F8,) * 2), (slosh_frequency, (_F8,) * 4),
              (vm.on_axis_terms, (_F8,) * 7),
              (_rhs.sin_cos, (_F8,)), (thrust_and_flow, (_F8,) * 5))
    return first + second


def _tail_types(full, lane, stride) -> tuple:
    """:func:`rhs_tail`'s argument types, with the types its caller gives ``full``, ``lane``
    and ``stride`` (literal where the caller passes a constant)."""
    vec = _VEC
    return (vec, vec, _TABLE, _F8, _F8, _F8, vec, vec, vec, full, vec, vec, lane, stride, _I8)


def _rhs_parts():
    """The compiled parts of :func:`vehicle_rhs` (each inlined into it by LLVM) that this
    process compiles after the callees, with their argument types as the RHS calls them (a
    constant lane and stride: literal): the last part, :func:`rhs_tail` (~0.5 s), which the
    child's typing of the RHS reaches last. This process has its own work after :func:`start`
    (``delta-sim fly``: ~1.5 s of imports and setup before the first flight), so it takes no
    more: with the core's solve as well, a cold fly took longer, the child waiting for nothing
    and this process's setup starting later (docs/vehicle.md section 8, thirteenth pass)."""
    return ((_rhs.rhs_tail, _tail_types(nt.boolean, nt.literal(0), nt.literal(1))),)


def _lanes_parts():
    """The parts of the batch's RHS (:func:`vehicle_rhs_lanes`, which compiles each part for
    the batch's constants: the stride ``LANES``, the recorded diagnostics off) that the child
    compiles after :func:`vehicle_rhs` while this process compiles the batch's RHS: the two
    its typing reaches last, the tail and the solve, so that this process finds them cached.

    Not the tanks' terms for any model, which this process's typing reaches right after its
    Bauer and pendulum copies of the same part: numba's cache index has no lock, and two
    processes saving different specialisations of one function within milliseconds of each
    other could leave the index naming one's code for the other's types (found in review).
    Each part's specialisations are saved by one process, or seconds apart: the child saves
    the one-vehicle ones during its RHS (up to ~6 s after the fork) and these two, whose
    other specialisations this process saved in :func:`start` or never does; this process
    saves the batch's others from ~6 s on."""
    stride = nt.literal(LANES)
    return ((_rhs.rhs_tail, _tail_types(nt.literal(False), _I8, stride)),
            (_rhs.coupling_solve, (_VEC, _VEC, _I8, stride, _I8)))


@contextlib.contextmanager
def few_collections():
    """Python's garbage collector set for a numba compilation, and restored after.

    numba's compiler allocates millions of short-lived objects (its inliner deep-copies IR),
    so the collector runs ~1,800 times in a compilation of :func:`vehicle_rhs`, and each of
    its full passes walks every object of the process: in a ``delta-sim fly`` process, with
    python-control and SciPy loaded, ~2 s of a 10 s compilation. Inside this block the objects
    that existed before it are frozen (``gc.freeze``: left out of the passes) and the youngest
    generation is collected at 10,000 allocations instead of 700 (~100 collections): 10.8 ->
    8.5 s, 24 MB more at the peak (docs/vehicle.md section 8). Garbage is still collected;
    only less often. If the process had frozen objects of its own, nothing is frozen here."""
    threshold = gc.get_threshold()
    freeze = gc.get_freeze_count() == 0
    if freeze:
        gc.freeze()
    gc.set_threshold(10_000, 20, 20)
    try:
        yield
    finally:
        gc.set_threshold(*threshold)
        if freeze:
            gc.unfreeze()


def _design_kernels():
    """The kernels the autopilot's design calls from Python after its nominal flight
    (:mod:`delta_sim.control.vehicle_points`), with their argument types: a cold ``fly``
    compiled them after the first flight, on the way (~0.5 s); the parent compiles them
    while it waits for the child."""
    from delta_sim.environment.atmosphere import us76
    from delta_sim.vehicle.aero import aero_coefficients

    return ((us76, (_F8,)), (aero_coefficients, (_F8, _TABLE, _I8)))


_child_pid: int | None = None
_done = False
_cold = False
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


def start(batch: bool = False) -> bool:
    """Begin compiling the flight kernels (idempotent). True when a child was forked.

    Call it as early as possible in a command that will fly; :func:`finish` completes it.
    ``batch``: the lock-step batch will fly too; while the child compiles :func:`vehicle_rhs`,
    this process compiles the batch's RHS (:func:`vehicle_rhs_lanes`, ~9 s) instead of waiting,
    and the child, once done, compiles the batch RHS's last two parts (:func:`_lanes_parts`)
    and then :func:`propagate` (a campaign's first run: 26.5 -> ~20 -> ~17 s, docs/vehicle.md
    section 8)."""
    global _child_pid, _done, _cold, forked
    if _done or _child_pid is not None:
        return _child_pid is not None
    if is_cached(_prop.propagate, PROPAGATE_ARGS) is not False:
        _done = True  # warm (or unknown): numba loads or compiles as usual
        return False
    _cold = True  # finish compiles the propagator
    # (the child's work: the RHS and the records' copy; either cold is worth the fork)
    if not _parallel_allowed() or (is_cached(_rhs.vehicle_rhs, RHS_ARGS) is not False
                                   and is_cached(_rhs.vehicle_rhs_full, RHS_FULL_ARGS) is not False):
        _done = True
        return False
    lanes = batch and is_cached(_prop.propagate_batch, PROPAGATE_BATCH_ARGS) is False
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
            with few_collections():
                _rhs.vehicle_rhs.compile(RHS_ARGS)
                _rhs.vehicle_rhs_full.compile(RHS_FULL_ARGS)
                if lanes:  # then what this process's batch RHS reaches last, and the propagator
                    for dispatcher, args in _lanes_parts():
                        dispatcher.compile(args)
                    _prop.propagate.compile(PROPAGATE_ARGS)
            code = 0
        finally:
            os._exit(code)
    _child_pid = pid
    forked = True
    atexit.register(_abandon)
    # meanwhile, here: the RHS's callees, then the kernels that do not need the RHS
    with few_collections():
        for dispatcher, args in _rhs_callees() + _rhs_parts():
            dispatcher.compile(args)
        _prop.flight_computer.compile(FLIGHT_COMPUTER_ARGS)
        _prop._record.compile(RECORD_ARGS)
        for dispatcher, args in _design_kernels():
            dispatcher.compile(args)
        if lanes:
            _rhs.vehicle_rhs_lanes.compile(RHS_LANES_ARGS)
    return True


def finish() -> None:
    """Wait for the child of :func:`start`, if any, then compile the propagator if
    :func:`start` found it cold (cheap when there is nothing to do)."""
    global _child_pid, _done, _cold
    if _child_pid is not None:
        try:
            os.waitpid(_child_pid, 0)
        except ChildProcessError:
            pass
        _child_pid = None
    _done = True
    if _cold:
        _cold = False
        with few_collections():  # (the RHS loaded from the child's cache, or compiled here)
            _prop.propagate.compile(PROPAGATE_ARGS)


def ensure(batch: bool = False) -> None:
    """:func:`start` (once) then :func:`finish`: what the first propagation of a process calls."""
    if not _done:
        start(batch)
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
    ensure(batch)
    with few_collections():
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
