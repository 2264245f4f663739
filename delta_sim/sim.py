"""The propagator's entry point: fly vehicles with their autopilot sections as written.

Users call :func:`delta_sim.simulate` (delta_sim/api.py), which flies the designed autopilot
by default (``autopilot="file"``: what this module's :func:`simulate` does) and then this::

    import delta_sim
    res = delta_sim.simulate(delta_sim.load_vehicle("vehicles/representative_booster.yaml"))
    res.status, res.summary["max_q_pa"], res.channels["tank.lox.y_m"], res.to_pandas()

A list of vehicles is one batch advanced in lockstep by one compiled propagator; each
vehicle's arithmetic is independent of its batch-mates (bit-identical results whatever the
batch). Failures are data: ``status`` is "ok", "nonfinite" or "limits" with a message.
The flight ends at first-stage burnout (or at ``duration_s`` if earlier).
"""

from __future__ import annotations

import math
import sys
import threading
from dataclasses import dataclass, field, replace
from typing import Callable, Optional

import numpy as np

from delta_sim.dynamics import precompile as _precompile
from delta_sim.dynamics import propagate as _prop
from delta_sim.dynamics import vehicle_rhs as _rhs
from delta_sim.errors import InputError
from delta_sim.kernel_interface import (
    D_T_CUT, D_X0, DG_CLAT, DG_SLAT, P_AP_NX, P_ATT_ERR_MAX, P_EARTH_RATE, TP_RADIUS, StateLayout,
    CP_SIZE, CT_BLOCK, LANES, channel_columns, diag_size, record_size, ws_size,
)
from delta_sim.slosh import registry as _slosh_registry
from delta_sim.vehicle import Vehicle
from delta_sim.vehicle.arrays import CompiledBatch, compile_batch

#: slosh model names accepted by :func:`simulate` ("none": all liquid rigid)
SLOSH_MODELS = _slosh_registry.choices("vehicle")

#: steps per compiled call when a progress callback is given
CHUNK_STEPS = 2000


@dataclass(frozen=True)
class FlightResult:
    """One flight. ``channels``: (K,) arrays named with units; ``summary``: scalars;
    ``meta``: how it was flown (vehicle, source, slosh_model, dt_s; autopilot via the API)."""

    status: str
    message: str
    t_s: np.ndarray
    channels: dict = field(default_factory=dict)
    summary: dict = field(default_factory=dict)
    tanks: tuple = ()
    meta: dict = field(default_factory=dict)
    #: a staged flight (delta_sim.ascent): per stage {name, ignition_s, burnout_s, separation_s, tanks}
    stages: tuple = ()
    #: a staged flight's orbit insertion (delta_sim.environment.orbit.insertion_record), None if not reached
    insertion: Optional[dict] = None

    def to_pandas(self):
        """The history as a DataFrame: ``t_s`` then every channel (SI, unit in the name)."""
        from delta_sim.export import flight_frame

        return flight_frame(self)

    def to_parquet(self, path) -> None:
        """Write the history to parquet, with status, message, summary and ``meta`` in the
        schema metadata (:func:`delta_sim.export.write_flight_parquet`)."""
        from delta_sim.export import write_flight_parquet

        write_flight_parquet(self, path)

    def plot(self, path=None, title: str | None = None):
        """One page of plots (:func:`delta_sim.plotting.flight.plot_flight`); PNG at ``path``
        if given. Returns the matplotlib Figure; the global backend is left alone."""
        from delta_sim.plotting.flight import plot_flight

        if title is None:
            title = f"{self.meta.get('vehicle', '')}  (slosh: {self.meta.get('slosh_model', '?')})"
        return plot_flight(self, path, title=title)


def compile_flight(on_cold: Optional[Callable[[], None]] = None) -> bool:
    """Compile the flight kernels into numba's cache now (on both cores when it is cold), or
    load them; True when the cache was cold. For a caller about to start worker processes
    that share the cache (a campaign's process pool): they then load the kernels instead of
    each compiling them. ``on_cold()`` is called first when the cache is cold (to say so)."""
    if on_cold is not None and _precompile.cold(batch=True):
        on_cold()
    return _precompile.compile_flight()


def model_id(slosh_model: str) -> int:
    if slosh_model not in SLOSH_MODELS:
        raise InputError("slosh_model", f"must be one of {', '.join(SLOSH_MODELS)}, got {slosh_model!r}")
    return _rhs.MODEL_NONE if slosh_model == "none" else _slosh_registry.by_name(slosh_model).id


def _steps_ratio(period_s: float, dt_s: float, field_name: str, what: str) -> int:
    k = period_s / dt_s
    if not k < 1e15:  # a period of inf (a rate of 1e-320 Hz) or absurdly many steps
        raise InputError(field_name, f"{what} period {period_s:g} s is not a usable number of steps of "
                                     f"dt = {dt_s:g} s")
    kr = max(int(round(k)), 1)
    if abs(k - kr) > 1e-6 * max(k, 1.0):
        raise InputError(field_name, f"{what} period {period_s:g} s must be a whole number of steps of "
                                     f"dt = {dt_s:g} s")
    return kr


@dataclass
class Prepared:
    """Everything the compiled propagator needs for one batch (built by :func:`prepare`)."""

    batch: CompiledBatch
    model: int
    dt: float
    ap_every: int
    rec_every: int
    t_end: np.ndarray
    X: np.ndarray
    DISC: np.ndarray
    status: np.ndarray
    fail_code: np.ndarray
    fail_t: np.ndarray
    n_done: np.ndarray
    n_total: np.ndarray
    h_last: np.ndarray
    rec: np.ndarray
    n_rec: np.ndarray
    ws: np.ndarray
    diag: np.ndarray
    rk: Optional[np.ndarray] = None  #: (6, n_states) RK4 scratch, allocated on the first run
    #: the lock-step scratch of a batch (propagate_batch's last four arguments), likewise
    lanes: Optional[tuple] = None

    def run(self, n_chunk: int) -> None:
        """Advance every running vehicle by up to ``n_chunk`` steps: one vehicle with
        :func:`~delta_sim.dynamics.propagate.propagate`, a batch in lock-step with
        :func:`~delta_sim.dynamics.propagate.propagate_batch` (the same results bit for bit)."""
        b = self.batch
        n, ns = self.X.shape
        if self.rk is None:
            self.rk = np.empty((6, ns))
            if n > 1:
                self.lanes = (np.zeros((7, LANES * ns)), np.zeros(LANES * CP_SIZE),
                              np.zeros(LANES * CT_BLOCK * b.TP.shape[1]), np.zeros(n, np.int64),
                              np.zeros(LANES, np.int64))
            _precompile.ensure(n > 1)  # a cold cache: compile on both cores (first run only)
        args = (self.model, self.X, self.DISC, self.status, self.fail_code, self.fail_t,
                self.n_done, self.n_total, self.h_last, b.P, b.TP, b.TT, b.aero, b.thr, b.wind,
                b.pitch, b.man, b.ap_t, b.ap_m, self.dt, self.ap_every, self.rec_every,
                int(n_chunk), self.rec, self.n_rec, self.ws, self.diag, self.rk)
        if self.lanes is None:
            _prop.propagate(*args)
        else:
            _prop.propagate_batch(*args, *self.lanes)


#: Most RK4 steps one flight may take, and the measured cost of a step of the representative
#: booster (106 ms for 31,900 steps, docs/campaigns.md "Speed"): 1e8 steps are ~6 CPU-min.
MAX_FLIGHT_STEPS = 100_000_000
S_PER_STEP = 3.3e-6


def check_options(slosh_model: str, duration_s: float | None, dt_s: float, output_rate_hz: float,
                  autopilot_rate_hz: float | None = None, flight_s: float | None = None, *,
                  with_rates: bool = False):
    """Validate :func:`simulate`'s run options without flying (InputError naming the argument).

    Returns the model id; with ``autopilot_rate_hz`` (the vehicle's flight-computer rate, Hz)
    also checks that the autopilot and output periods are whole numbers of steps and returns
    ``(ap_every, rec_every)``, the steps between autopilot samples and between records
    (``with_rates``: that pair even without an autopilot rate, ``ap_every`` 0). With ``flight_s`` (the flight's length, s) refuses more than :data:`MAX_FLIGHT_STEPS`.
    """
    mid = model_id(slosh_model)
    if not (dt_s > 0.0 and math.isfinite(dt_s)) or dt_s > 0.1:
        raise InputError("dt_s", f"must be in (0, 0.1] s, got {dt_s!r}")
    if not (output_rate_hz > 0.0 and math.isfinite(output_rate_hz)):
        raise InputError("output_rate_hz", f"must be a positive rate in Hz, got {output_rate_hz!r}")
    if duration_s is not None and not (duration_s > 0.0 and math.isfinite(duration_s)):
        raise InputError("duration_s", f"must be a positive time in s, got {duration_s!r}")
    if flight_s is not None and flight_s / dt_s > MAX_FLIGHT_STEPS:
        n = flight_s / dt_s
        raise InputError("dt_s", f"{dt_s:g} s gives {n:.3g} RK4 steps for the {flight_s:g} s flight "
                         f"(about {n * S_PER_STEP / 3600:.3g} CPU-hours); at most {MAX_FLIGHT_STEPS:.3g} steps")
    if autopilot_rate_hz is None and not with_rates:
        return mid
    ap_every = 0 if autopilot_rate_hz is None else _steps_ratio(1.0 / autopilot_rate_hz, dt_s, "dt_s", "the autopilot")
    rec_every = _steps_ratio(1.0 / output_rate_hz, dt_s, "output_rate_hz", "the output")
    return ap_every, rec_every


def flight_facts(vehicle: Vehicle, *, slosh_model: str, duration_s, dt_s: float, output_rate_hz: float) -> dict:
    """What a campaign's validation needs to know of a flight before flying it: the run options
    checked against the nominal vehicle (:func:`check_options`), the flight length and steps,
    the recorded channel names, the longest first-mode slosh period of any tank along the
    first 90 % of the burn (each tank's nominal fill every second, with the axial acceleration
    ``(T - p0 A_e) / m``: sea-level back-pressure and no drag, a lower bound, so a longer, safe
    period; the tank's own modes: Eq 1 or its shape table) and the longest guidance transient
    (manoeuvre or pitch kick), s. Later in the burn a nearly empty flat-bottomed tank's period
    rises steeply (to 3.4 s in the last seconds of the flat-tank booster), where no detector
    window fits anyway."""
    from delta_sim.vehicle.arrays import nominal_tank_masses, structure_lump
    from delta_sim.vehicle.propulsion import burnout_time, throttle_table
    from delta_sim.vehicle.tank_tables import fill_of, frequency_of

    m = vehicle.model
    t_bo = burnout_time(m) if m.engines is not None else None
    if t_bo is None and duration_s is None:
        raise InputError("duration_s", "is required for a vehicle without engines (no burnout ends its flight)")
    flight_s = t_bo if duration_s is None else (float(duration_s) if t_bo is None else min(float(duration_s), t_bo))
    rate = m.autopilot.rate_hz if m.autopilot is not None else None
    check_options(slosh_model, duration_s, dt_s, output_rate_hz, rate, flight_s=flight_s, with_rates=True)
    period = 0.0
    if m.engines is not None and m.tanks:
        tab = throttle_table(m)
        dry = structure_lump(m)[0]
        span = min(flight_s, 0.9 * t_bo)
        for t in np.linspace(0.0, span, max(int(span), 1) + 1):
            liquid = {n: max(x, m.tanks[n].residual_kg) for n, x in nominal_tank_masses(m, t).items()}
            thrust = float(np.interp(t, tab[:, 0], tab[:, 1])) * m.engines.thrust_vac_n
            gbar = (thrust - 101325.0 * m.engines.nozzle_exit_area_m2) / (dry + sum(liquid.values()))
            if gbar <= 0:
                continue
            for n, tank in m.tanks.items():
                w = frequency_of(tank, fill_of(tank, liquid[n]), gbar)
                period = max(period, 2.0 * math.pi / w)
    forcing = []
    if m.guidance is not None and m.guidance.mode != "upfg":
        forcing = [mv.duration_s for mv in m.guidance.manoeuvres]
        if m.guidance.pitch_program.mode == "gravity_turn":
            forcing.append(m.guidance.pitch_program.kick_duration_s)
    names = tuple(channel_map(tuple(vehicle.tank_names))) + ("latitude_rad", "longitude_rad")
    return {"flight_s": flight_s, "steps": int(math.ceil(flight_s / dt_s - 1e-9)), "channels": names,
            "slosh_period_max_s": period, "forcing_s": max(forcing, default=0.0), "autopilot_rate_hz": rate}


class RecordPool:
    """Memory for the batches' records, reused once no result views it any more.

    A campaign chunk's record is ~19 MB (8 flights x 92 channels x 3,200 samples), and a
    fresh allocation of it is new pages for the kernel to fault in: on the 2-core box (a
    virtual machine) that cost 0.02-0.35 s per 24-draw campaign (six records), up to ~200 ms
    for one record, against 2-3 ms for pages already touched (issue 15; docs/vehicle.md
    section 8). The results of a flight are
    views of its record (:func:`results_from`), so a buffer is free exactly when nothing but
    this pool refers to it: CPython's reference count says so (every numpy view of a
    buffer holds a reference to it, its ``base``).

    ``take(shape)`` returns a NaN-filled float64 array of that shape: a view of the smallest
    free buffer that holds it and is at most twice its size (so that a small batch does not
    keep a large buffer busy), else of a new one; then, while more than ``max_free_bytes``
    lie idle, it releases the largest idle buffer. A record larger than ``max_free_bytes`` is
    not pooled (plain memory, freed with its results). Idle memory can exceed the bound
    between two takes, when results are dropped; the next take, or :meth:`trim`, releases it.
    """

    def __init__(self, max_free_bytes: int = 256 * 2**20):
        self.max_free_bytes = int(max_free_bytes)
        self._buffers: list[np.ndarray] = []
        self._lock = threading.Lock()
        # what the count reads for an array that only a list holds (2 in CPython 3.10-3.13: the
        # list and getrefcount's argument), measured the way _free measures
        self._unused = self._refs([np.empty(1)], 0)

    @staticmethod
    def _refs(buffers: list, i: int) -> int:
        return sys.getrefcount(buffers[i])

    def _free(self) -> list[int]:
        return [i for i in range(len(self._buffers)) if self._refs(self._buffers, i) <= self._unused]

    def take(self, shape: tuple[int, ...]) -> np.ndarray:
        need = math.prod(shape)
        if 8 * need > self.max_free_bytes:
            return np.full(shape, np.nan)
        with self._lock:
            free = [i for i in self._free() if need <= self._buffers[i].size <= 2 * need]
            if free:
                buf = self._buffers[min(free, key=lambda i: self._buffers[i].size)]
            else:
                buf = np.empty(need)
                self._buffers.append(buf)
            rec = buf[:need].reshape(shape)
            del buf
            self._trim(self.max_free_bytes)
        rec.fill(np.nan)
        return rec

    def trim(self, max_free_bytes: int = 0) -> None:
        """Release idle buffers, the largest first, until at most ``max_free_bytes`` lie idle."""
        with self._lock:
            self._trim(max_free_bytes)

    def _trim(self, max_free_bytes: int) -> None:
        idle = sorted(self._free(), key=lambda i: -self._buffers[i].size)
        spare = sum(self._buffers[i].nbytes for i in idle)
        drop = set()
        for i in idle:
            if spare <= max_free_bytes:
                break
            spare -= self._buffers[i].nbytes
            drop.add(i)
        self._buffers = [b for i, b in enumerate(self._buffers) if i not in drop]

    def held_bytes(self) -> tuple[int, int]:
        """(bytes of all buffers the pool holds, of those free)."""
        with self._lock:
            return (sum(b.nbytes for b in self._buffers),
                    sum(self._buffers[i].nbytes for i in self._free()))


#: The records of :func:`prepare`.
RECORDS = RecordPool()


def prepare(vehicles: list[Vehicle], slosh_model: str = "bauer", duration_s: float | None = None,
            dt_s: float = 0.005, output_rate_hz: float = 20.0,
            batch: CompiledBatch | None = None, end_s: np.ndarray | None = None) -> Prepared:
    """Validate the run options and allocate a batch's arrays (``batch`` may be pre-built and
    edited, e.g. by tests that switch gravity off). ``end_s`` (N,): each vehicle's flight
    length, s, instead of burnout / ``duration_s`` (a phase of a staged flight)."""
    mid = check_options(slosh_model, duration_s, dt_s, output_rate_hz)
    b = batch if batch is not None else compile_batch(vehicles, mid)
    rates = set(b.ap_rate_hz.tolist())
    if len(rates) != 1:
        raise InputError("autopilot.rate_hz", f"a batch needs one flight-computer rate, got {sorted(rates)}")
    rate = rates.pop()
    # no autopilot (rate 0): the flight computer samples once, at t = 0 (ap_every set below)
    ap_every, rec_every = check_options(slosh_model, duration_s, dt_s, output_rate_hz, rate if rate > 0.0 else None,
                                        with_rates=True)
    n = b.n
    if end_s is not None:
        t_end = np.asarray(end_s, dtype=float).copy()
    else:
        t_end = b.burnout_s.copy() if duration_s is None else np.minimum(b.burnout_s, float(duration_s))
    if not np.all(np.isfinite(t_end)):
        raise InputError("duration_s", "is required for a vehicle without engines (no burnout ends its flight)")
    check_options(slosh_model, duration_s, dt_s, output_rate_hz, flight_s=float(t_end.max()))  # work limit
    n_total = np.ceil(t_end / dt_s - 1e-9).astype(np.int64)
    if ap_every == 0:  # no autopilot (rate 0): the flight computer samples once, at t = 0
        ap_every = int(n_total.max()) + 1
    h_last = t_end - (n_total - 1) * dt_s
    K = int(n_total.max() // rec_every) + 2
    nt = len(b.tanks)
    nd = diag_size(nt)
    nx = int(b.P[0, P_AP_NX])
    disc = np.zeros((n, D_X0 + 2 * nx))
    disc[:, D_T_CUT] = math.inf  # no engine cut-off unless closed-loop guidance sets one
    return Prepared(
        batch=b, model=mid, dt=float(dt_s), ap_every=ap_every, rec_every=rec_every, t_end=t_end,
        X=b.x0.copy(), DISC=disc, status=np.zeros(n, np.int64),
        fail_code=np.zeros(n, np.int64), fail_t=np.full(n, np.nan), n_done=np.zeros(n, np.int64),
        n_total=n_total, h_last=h_last, rec=RECORDS.take((n, record_size(nt), K)),
        n_rec=np.zeros(n, np.int64), ws=np.zeros((n, ws_size(nt))), diag=np.zeros((n, nd)),
    )


def simulate(vehicles: Vehicle | list[Vehicle], *, slosh_model: str = "bauer",
             duration_s: float | None = None, dt_s: float = 0.005, output_rate_hz: float = 20.0,
             progress: Optional[Callable[[int, int], None]] = None):
    """Fly one vehicle (-> FlightResult) or a batch (list -> list of FlightResult).

    slosh_model: one of :data:`SLOSH_MODELS` ("none", or a model name of
    :mod:`delta_sim.slosh.registry`), the same for every tank. duration_s: stop earlier than
    burnout, s. dt_s: RK4 step, s (the autopilot and output periods must be whole numbers of
    steps). output_rate_hz: recorded samples per
    second (plus the final state). progress(steps_done, steps_total): optional callback
    between compiled chunks (the CLI's progress bar).
    """
    single = isinstance(vehicles, Vehicle)
    vlist = [vehicles] if single else list(vehicles)
    for i, v in enumerate(vlist):
        if not isinstance(v, Vehicle):
            raise InputError(f"vehicles[{i}]", f"must be a Vehicle, got {type(v).__name__}")
    prep = prepare(vlist, slosh_model, duration_s, dt_s, output_rate_hz)
    run_prepared(prep, progress)
    results = [replace(r, meta={"vehicle": v.name, "source": v.source, "slosh_model": slosh_model,
                                "dt_s": float(dt_s)}) for r, v in zip(results_from(prep), vlist)]
    return results[0] if single else results


def run_prepared(prep: Prepared, progress: Optional[Callable[[int, int], None]] = None) -> None:
    total = int(prep.n_total.sum())
    if progress is None:
        prep.run(int(prep.n_total.max()) + 1)
        return
    while np.any(prep.status == _prop.RUNNING):
        prep.run(CHUNK_STEPS)
        progress(int(np.minimum(prep.n_done, prep.n_total).sum()), total)


def channel_map(tanks: tuple[str, ...]) -> dict[str, int]:
    """Index of each named channel in a recorded sample (:func:`delta_sim.kernel_interface.channel_columns`)."""
    return channel_columns(tanks)


def _message(prep: Prepared, i: int, lay: StateLayout) -> tuple[str, str]:
    st = int(prep.status[i])
    t = prep.fail_t[i]
    if st == _prop.DONE:
        end = "first-stage burnout" if prep.t_end[i] >= prep.batch.burnout_s[i] - 1e-9 else "the requested duration"
        return "ok", f"flew to {prep.t_end[i]:.3f} s ({end})"
    if st == _prop.NONFINITE:
        code = int(prep.fail_code[i])
        if code >= _prop.TANK_FAIL:
            tank = lay.tanks[code - _prop.TANK_FAIL]
            return "nonfinite", (f"tank.{tank}: the slosh model returned a non-finite acceleration at "
                                 f"t = {t:.3f} s (its state left the model's domain, e.g. a spherical "
                                 "pendulum beyond its hemisphere)")
        name = lay.names()[code]
        return "nonfinite", f"the state became non-finite at t = {t:.3f} s (first: {name})"
    if st == _prop.LIMITS:
        what = {_prop.LIM_GROUND: "the vehicle hit the ground",
                _prop.LIM_ATTITUDE: f"attitude error above {math.degrees(prep.batch.P[i, P_ATT_ERR_MAX]):.0f} deg "
                                    "(loss of control)",
                _prop.LIM_GUIDANCE: "the closed-loop guidance (UPFG) did not converge at ignition"
                }[int(prep.fail_code[i])]
        return "limits", f"{what} at t = {t:.3f} s"
    return "incomplete", "the propagation was not run to the end"


def results_from(prep: Prepared) -> list[FlightResult]:
    """FlightResult of each vehicle of a propagated batch. The recorded channels (and ``t_s``)
    are read-only views of the batch's record ``prep.rec``, which they keep alive."""
    tanks = prep.batch.tanks
    cmap = channel_map(tanks)
    lay = StateLayout(tanks)
    out = []
    for i in range(prep.batch.n):
        # the flight's (record_size, samples) block of the batch's record: each channel is a
        # row of it, a contiguous view (no copy: the ~90 copies per flight cost ~1.2-1.4 ms in
        # a campaign's loop; the record is written once and not touched after)
        cols = prep.rec[i, :, : int(prep.n_rec[i])]
        n_s = cols.shape[1]
        cols.flags.writeable = False
        ch = {name: cols[col] for name, col in cmap.items()}
        ch.pop("time_s")
        ch["latitude_rad"] = np.arctan2(cols[1 + lay.size + DG_SLAT], cols[1 + lay.size + DG_CLAT])
        # Earth-fixed longitude: ECI = ECEF at t = 0, the Earth turns at EARTH_RATE
        we = float(prep.batch.P[i, P_EARTH_RATE])
        lon = np.arctan2(cols[1 + lay.pos.start + 1], cols[1 + lay.pos.start]) - we * cols[0]
        ch["longitude_rad"] = (lon + np.pi) % (2.0 * np.pi) - np.pi
        status, msg = _message(prep, i, lay)
        att = np.sqrt(ch["attitude_error_roll_rad"] ** 2 + ch["attitude_error_pitch_rad"] ** 2
                      + ch["attitude_error_yaw_rad"] ** 2)

        def mx(a):
            return float(np.nanmax(a)) if a.size else float("nan")

        summ = {
            "burnout_time_s": float(prep.batch.burnout_s[i]) if (status == "ok" and prep.t_end[i] >= prep.batch.burnout_s[i] - 1e-9) else float("nan"),
            "final_time_s": float(cols[0, -1]) if n_s else float("nan"),
            "altitude_m": float(ch["altitude_m"][-1]) if n_s else float("nan"),
            "speed_m_s": float(ch["speed_m_s"][-1]) if n_s else float("nan"),
            "inertial_speed_m_s": float(ch["inertial_speed_m_s"][-1]) if n_s else float("nan"),
            "mach": float(ch["mach"][-1]) if n_s else float("nan"),
            "max_q_pa": mx(ch["q_pa"]),
            "max_attitude_error_deg": math.degrees(mx(att)),
            "max_roll_rate_deg_s": math.degrees(mx(np.abs(ch["roll_rate_rad_s"]))),
            "max_gimbal_deg": math.degrees(mx(np.maximum(np.abs(ch["gimbal_pitch_rad"]), np.abs(ch["gimbal_yaw_rad"])))),
        }
        for k, t in enumerate(tanks):
            amp = np.hypot(ch[f"tank.{t}.y_m"], ch[f"tank.{t}.z_m"])
            summ[f"tank.{t}.max_slosh_amplitude_m"] = mx(amp)
            summ[f"tank.{t}.radius_m"] = float(prep.batch.TP[i, k, TP_RADIUS])
        out.append(FlightResult(status=status, message=msg, t_s=cols[0], channels=ch,
                                summary=summ, tanks=tanks))
    return out


def nominal_flight(vehicle: Vehicle, *, dt_s: float = 0.005, output_rate_hz: float = 10.0) -> FlightResult:
    """The nominal flight the autopilot is designed on (:mod:`delta_sim.control.vehicle_points`).

    ``vehicle`` flown by this module's propagator from lift-off to burnout with its own
    autopilot (the file's ``autopilot`` section), no dispersion, all liquid rigid
    (``slosh_model="none"``: the linearisation point of the rigid vehicle; the slosh modes
    enter the linear plant separately), recorded at ``output_rate_hz``. Raises InputError
    (field ``vehicle``) when that flight does not reach burnout.
    """
    res = simulate(vehicle, slosh_model="none", dt_s=dt_s, output_rate_hz=output_rate_hz)
    if res.status != "ok":
        raise InputError("vehicle", f"the nominal flight (the file's autopilot, slosh 'none') did not reach "
                                    f"burnout: {res.status}: {res.message}")
    return res
