"""Executing a chunk of runs: draw, build vehicles, fly every model, detect, tabulate.

A chunk is a list of run ids. For each model of the campaign the chunk's vehicles are flown
as one lockstep batch (``delta_sim.sim.simulate(list_of_vehicles, ...)``); every run is
flown with every model on the *same* dispersed vehicle (the comparison is paired). The
result of a chunk is a table of rows, one per (run id, model), and the decimated
histories of the runs kept. Nothing here depends on which other runs share the chunk, so
the rows are the same whatever the chunking, worker count or executor.

The simulator is reached through a backend object; :class:`RealBackend`
(:mod:`montecarlo.backend`, the default) calls ``delta_sim.vehicle.Vehicle.from_mapping``
and ``delta_sim.sim.simulate``. Tests of the machinery may inject another backend
honouring the same contract.
"""

from __future__ import annotations

import math
import re
import time
from fnmatch import fnmatchcase
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pyarrow as pa

from delta_sim.errors import InputError
from montecarlo.backend import FlightFacts, RealBackend, default_backend  # noqa: F401  (re-exported)
from montecarlo.detect import FLAG_DTYPES, TankFlags, Thresholds, detect_tank
from montecarlo.sampling import dispersed_mapping
from montecarlo import severity as sev
from montecarlo.columns import (  # noqa: F401  (summary_names, numeric_columns re-exported)
    ARROW_TYPES, dispersion_dtype as _dispersion_dtype, flag_columns as _flag_columns, numeric_columns,
    summary_names, summary_values as _summary_values,
)

STATUS_OK = "ok"
STATUS_INVALID_VEHICLE = "invalid_vehicle"  #: the dispersed mapping failed validation
STATUS_INVALID_INPUT = "invalid_input"  #: simulate rejected the dispersed vehicle
STATUS_WORKER_LOST = "worker_lost"  #: the run kept killing the worker process flying it (no flight result)
STATUS_NONFINITE = "nonfinite"  #: the flight's state became non-finite (its history stops before that)


@dataclass
class ChunkResult:
    """What one chunk produced (plain data: crosses process boundaries)."""

    run_ids: list[int]
    rows: pa.Table  #: one row per (run id, model) (:func:`tabulate`; ``rows.to_pandas()``)
    histories: dict[str, pa.Table]  #: model -> histories of the kept runs (may be empty)
    flight_s: float = 0.0  #: wall time inside simulate, s (benchmark only, not stored in rows)
    total_s: float = 0.0  #: wall time of the whole chunk, s
    timings: dict = field(default_factory=dict)  #: more wall times by stage, s
    flights: dict | None = None  #: model -> (run ids, FlightResults), only with keep_flights
    lost: str = ""  #: why these rows are failures without a flight (lost_chunk), "" for flown chunks


def _empty_flags() -> dict:
    return {
        "rotary": False, "rotary_onset_s": math.nan, "rotary_duration_s": math.nan,
        "rotary_amplitude_m": math.nan, "rotary_direction": 0, "max_amplitude_m": math.nan,
        "max_abs_swirl": math.nan, "unstable": False, "growth_rate_1_s": math.nan,
        "unstable_onset_s": math.nan, "diverged": False, "diverged_s": math.nan, **sev.empty(),
    }


def row_columns(campaign) -> dict[str, str]:
    """Fixed columns of the results table and their dtypes (flight summary columns follow)."""
    cols = {"run_id": "int64", "model": "string", "status": "string", "message": "string"}
    for d in campaign.dispersions:
        dt = _dispersion_dtype(d)
        for p in d.paths:
            cols[p] = dt
    cols.update(_flag_columns(campaign.tank_names))
    return cols


def _text(v) -> str | None:
    """A string column's cell: None for a missing value (None or NaN), else ``str(v)``."""
    return None if v is None or (isinstance(v, float) and math.isnan(v)) else str(v)


def tabulate(campaign, rows: list[dict]) -> pa.Table:
    """Rows as an Arrow table with the fixed columns in order and their types
    (:data:`montecarlo.columns.ARROW_TYPES`), then ``flight.*`` sorted (float64): the table a
    chunk's part file stores. A float or string key a row lacks, and a NaN or None value, is
    null (NaN again in ``table.to_pandas()``, whose text columns are pandas' string dtype).

    Built column by column with numpy, then Arrow, with no pandas DataFrame on the way: the
    DataFrame and pyarrow's conversion of it were ~4.6 ms a chunk of 16 rows and 77 columns
    against ~0.4 ms (issue 15, the machinery's share). The table is pyarrow's conversion of
    the DataFrame of dicts, value for value and type for type (tests/test_campaign_machinery.py),
    with two exceptions: a string column with no value is ``string``, not arrow's ``null``
    type; and in a choice of numbers and words the numbers read ``str(value)`` whatever else
    the chunk drew (the DataFrame of dicts read the int 0 as '0.0' in a chunk with floats and
    no word, so a row depended on its chunk)."""
    fixed = row_columns(campaign)
    extra = sorted({k for r in rows for k in r} - set(fixed))
    names, arrays = [], []
    for c, dt in [*fixed.items(), *((c, "float64") for c in extra)]:
        vals = [r.get(c, math.nan) for r in rows]
        if dt == "string":
            arrays.append(pa.array([_text(v) for v in vals], type=pa.string()))
        else:
            # from_pandas: NaN is a missing value (null), as in pyarrow's conversion of a DataFrame
            arrays.append(pa.array(np.array(vals, dtype=dt), type=ARROW_TYPES[dt], from_pandas=True))
        names.append(c)
    return pa.Table.from_arrays(arrays, names=names)


def _tank_radius(result, tank: str) -> float:
    r = (result.summary or {}).get(f"tank.{tank}.radius_m")
    return float(r) if r is not None else float("nan")


def detect_flight(result, tanks: tuple[str, ...], th: Thresholds, severity=None) -> dict:
    """Flags and rotary severity (``severity``: the campaign's severity options) of every
    tank of one flight, as row columns (``<tank>.<flag>``, any-tank flags)."""
    row: dict[str, Any] = {}
    any_rot = any_unst = any_div = False
    t = np.asarray(result.t_s, dtype=float)
    ch = result.channels
    for tank in tanks:
        key = f"tank.{tank}"
        # a staged flight: judge a tank over the time it is in the stack (its liquid-mass
        # channel is NaN before its stage's phases and after separation)
        here = np.isfinite(ch[f"{key}.liquid_mass_kg"]) if f"{key}.liquid_mass_kg" in ch else None
        if here is not None and not here.all():
            tt, cc = t[here], {k: v[here] for k, v in ch.items()}
        else:
            tt, cc = t, ch
        if f"{key}.y_m" in cc and len(tt) > 1:
            radius = _tank_radius(result, tank)
            f = detect_tank(tt, cc[f"{key}.y_m"], cc[f"{key}.z_m"], cc[f"{key}.ydot_m_s"], cc[f"{key}.zdot_m_s"],
                            radius, th)
            flags = f.as_dict()
            flags.update(sev.episode_severity(tt, cc, tank, f.rotary_onset_s, f.rotary_duration_s,
                                              f.rotary_amplitude_m, radius, severity) if severity is not None
                         else sev.empty())
        else:
            flags = _empty_flags()
        for k, v in flags.items():
            row[f"{tank}.{k}"] = v
        any_rot |= bool(flags["rotary"])
        any_unst |= bool(flags["unstable"])
        any_div |= bool(flags["diverged"])
    if getattr(result, "status", None) == STATUS_NONFINITE:
        # The propagator stops at the first non-finite state and records the history only up
        # to the last finite one, so the detector cannot see it: a non-finite flight has
        # diverged (in the tank its message names, if it names one).
        any_div = True
        tank = _nonfinite_tank(str(getattr(result, "message", "")), tanks)
        if tank is not None and not row[f"{tank}.diverged"]:
            row[f"{tank}.diverged"] = True
            row[f"{tank}.diverged_s"] = _nonfinite_time(result)
    row["rotary"] = any_rot
    row["unstable"] = any_unst
    row["diverged"] = any_div
    return row


def _nonfinite_tank(message: str, tanks: tuple[str, ...]) -> str | None:
    """The tank a non-finite flight's message names (``tank.<name>:`` or ``(first:
    tank.<name>.<state>)``, delta_sim.sim), or None (a rigid-body state went first)."""
    for name in re.findall(r"tank\.([^.:\s)]+)", message or ""):
        if name in tanks:
            return name
    return None


def _nonfinite_time(result) -> float:
    """When a non-finite flight failed: the ``t = ... s`` of its message, else the end of its
    recorded history (the last finite state)."""
    m = re.search(r"\bt = ([-+0-9.eE]+) s", str(getattr(result, "message", "") or ""))
    if m:
        return float(m.group(1))
    t = np.asarray(result.t_s, dtype=float)
    return float(t[-1]) if len(t) else math.nan


def flagged_run_ids(rows) -> set[int]:
    """The run ids of a results table (an Arrow table or a DataFrame) with a flagged row:
    rotary, unstable or diverged, or a status other than ok (column-wise: the parent process
    counts each chunk's, and a row-by-row pass cost ~25 ms a chunk)."""
    if not len(rows):
        return set()

    def col(name, dtype):
        return np.asarray(rows[name], dtype=dtype)

    mask = (col("rotary", bool) | col("unstable", bool) | col("diverged", bool)
            | (col("status", object) != STATUS_OK))
    return {int(r) for r in col("run_id", np.int64)[mask]}


def _history_table(run_ids: list[int], results: list, step: int, patterns) -> pa.Table | None:
    """The channels matching ``patterns`` of the kept runs, each ``step``-th sample, one
    table (long format: ``run_id``, ``t_s``, one column per channel)."""
    names = sorted(k for k in {k for r in results for k in r.channels} if any(fnmatchcase(k, p) for p in patterns))
    parts = []
    for rid, res in zip(run_ids, results):
        t = np.asarray(res.t_s, dtype=float)[::step]
        part = {"run_id": np.full(len(t), rid, dtype=np.int64), "t_s": t}
        for n in names:
            a = res.channels.get(n)
            part[n] = np.asarray(a, dtype=float)[::step] if a is not None else np.full(len(t), np.nan)
        parts.append(part)
    if not parts:
        return None
    return pa.table({k: np.concatenate([p[k] for p in parts]) for k in parts[0]})


def _fly(backend, vehicles: list, model: str, spec) -> tuple[list, float]:
    t0 = time.perf_counter()
    res = backend.simulate(
        vehicles,
        slosh_model=model,
        duration_s=spec.duration_s,
        dt_s=spec.dt_s,
        output_rate_hz=spec.output.sample_rate_hz,
    )
    return res, time.perf_counter() - t0


def run_chunk(campaign, run_ids: list[int], backend=None, keep_flights: bool = False) -> ChunkResult:
    """Fly runs ``run_ids`` with every model of the campaign; detect; tabulate.

    A run whose dispersed vehicle fails validation is recorded with status
    ``invalid_vehicle`` and the validator's message; a run that fails in flight carries the
    flight's status and message, with flags from the history up to the failure.
    ``keep_flights`` returns the flight results too (replay plots them).
    """
    backend = backend or default_backend()
    t_start = time.perf_counter()
    spec = campaign.spec
    th = Thresholds.from_options(spec.detection)
    tanks = campaign.tank_names
    step = int(round(spec.output.sample_rate_hz / spec.output.history_rate_hz))
    timings = {"build_s": 0.0, "detect_s": 0.0, "flight_s": 0.0, "tables_s": 0.0}

    t0 = time.perf_counter()
    values: dict[int, dict] = {}
    vehicles: dict[int, Any] = {}
    invalid: dict[int, str] = {}
    for rid in run_ids:
        mapping, vals = dispersed_mapping(campaign, rid)
        values[rid] = vals
        try:
            vehicles[rid] = backend.build_vehicle(mapping, f"run {rid}")
        except InputError as exc:
            invalid[rid] = str(exc)
    timings["build_s"] += time.perf_counter() - t0

    rows: list[dict] = []
    flown: dict[str, tuple[list[int], list]] = {}
    for model in campaign.models:
        ids = [r for r in run_ids if r in vehicles]
        results: list = []
        if ids:
            try:
                results, dt = _fly(backend, [vehicles[r] for r in ids], model, spec)
                timings["flight_s"] += dt
            except InputError:
                # simulate rejected something in the batch: fly one by one to find it
                results = []
                for r in ids:
                    try:
                        res, dt = _fly(backend, [vehicles[r]], model, spec)
                        timings["flight_s"] += dt
                        results.append(res[0])
                    except InputError as exc:
                        results.append(exc)
        flown[model] = (ids, results)
        t0 = time.perf_counter()
        for rid in run_ids:
            row = {"run_id": rid, "model": model, **values[rid]}
            if rid in invalid:
                row.update(status=STATUS_INVALID_VEHICLE, message=invalid[rid])
                row.update(detect_flight(_NoFlight, tanks, th))
            else:
                res = results[ids.index(rid)]
                if isinstance(res, InputError):
                    row.update(status=STATUS_INVALID_INPUT, message=str(res))
                    row.update(detect_flight(_NoFlight, tanks, th))
                else:
                    row.update(status=str(res.status), message=str(res.message or ""))
                    row.update(detect_flight(res, tanks, th, spec.severity))
                    row.update(_summary_values(res.summary))
            rows.append(row)
        timings["detect_s"] += time.perf_counter() - t0

    t0 = time.perf_counter()
    keep = spec.output.keep_histories
    runs = tabulate(campaign, rows)
    flagged_runs = flagged_run_ids(runs)
    histories: dict[str, pa.Table] = {}
    if keep != "none":
        for model, (ids, results) in flown.items():
            pairs = [
                (r, res) for r, res in zip(ids, results)
                if not isinstance(res, InputError) and (keep == "all" or r in flagged_runs)
            ]
            table = _history_table([p[0] for p in pairs], [p[1] for p in pairs], step, spec.output.history_channels)
            if table is not None and table.num_rows:
                histories[model] = table
    timings["tables_s"] += time.perf_counter() - t0
    return ChunkResult(
        run_ids=list(run_ids),
        rows=runs,
        histories=histories,
        flight_s=timings["flight_s"],
        total_s=time.perf_counter() - t_start,
        timings=timings,
        flights=flown if keep_flights else None,
    )


def lost_chunk(campaign, run_ids: list[int], message: str) -> ChunkResult:
    """Failed rows (status ``worker_lost``, ``message``) for runs that could not be flown
    because their worker process kept dying: the dispersed values (drawn here: they depend
    on the seed and run id only) and no flags, for every model."""
    tanks = campaign.tank_names
    th = Thresholds.from_options(campaign.spec.detection)
    rows = []
    for model in campaign.models:
        for rid in run_ids:
            _, vals = dispersed_mapping(campaign, rid)
            row = {"run_id": rid, "model": model, **vals, "status": STATUS_WORKER_LOST, "message": message}
            row.update(detect_flight(_NoFlight, tanks, th))
            rows.append(row)
    return ChunkResult(run_ids=list(run_ids), rows=tabulate(campaign, rows), histories={}, lost=message)


class _NoFlightType:
    t_s = np.empty(0)
    channels: dict = {}
    summary: dict = {}


_NoFlight = _NoFlightType()
