"""The campaign machinery around the flights (issue 15): what the parent process does per
chunk, the worker pool's hand-out, and the per-vehicle autopilot schedule a chunk's models
share. Each shortcut is checked against the slow path it replaced."""

from __future__ import annotations

import dataclasses
import shutil
from pathlib import Path

import math

import numpy as np
import pandas as pd
import pyarrow as pa
import pytest

from delta_sim.vehicle import arrays
from delta_sim.vehicle.loader import load_vehicle
from montecarlo.executors import WorkerPool
from montecarlo.runner import STATUS_OK, flagged_run_ids, row_columns, run_chunk, tabulate
from montecarlo.schema import load_campaign
from montecarlo.testing import FAKE_BACKEND

DATA = Path(__file__).parent / "data" / "campaigns"
ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("machinery")
    shutil.copy(DATA / "fake_vehicle.yaml", tmp / "fake_vehicle.yaml")
    shutil.copy(DATA / "fake_campaign.yaml", tmp / "c.yaml")
    return load_campaign(tmp / "c.yaml", backend=FAKE_BACKEND)


def _is_flagged(row: dict) -> bool:
    """The row-by-row definition the parent used before (the oracle of flagged_run_ids)."""
    return bool(row["rotary"] or row["unstable"] or row["diverged"] or row["status"] != STATUS_OK)


def _row_by_row(df):
    return {int(r["run_id"]) for r in df.to_dict("records") if _is_flagged(r)}


def test_flagged_run_ids_agrees_with_the_row_by_row_definition(campaign):
    table = run_chunk(campaign, [0, 1, 2, 3], FAKE_BACKEND).rows
    rows = table.to_pandas()
    assert flagged_run_ids(table) == flagged_run_ids(rows) == _row_by_row(rows)
    clean = rows.copy()
    for c in ("rotary", "unstable", "diverged"):
        clean[c] = False
    clean["status"] = STATUS_OK
    assert flagged_run_ids(clean) == set() == _row_by_row(clean)
    # each reason alone flags its run (one row of the pair is enough)
    for col, value in (("rotary", True), ("unstable", True), ("diverged", True), ("status", "limits")):
        df = clean.copy()
        df.loc[df.index[3], col] = value
        want = {int(df.loc[df.index[3], "run_id"])}
        assert flagged_run_ids(df) == want == _row_by_row(df), col
    assert flagged_run_ids(rows.iloc[:0]) == set() == flagged_run_ids(table.slice(0, 0))


def test_the_pool_hands_out_the_next_chunk_before_the_caller_stores_one(campaign):
    """While the parent stores a chunk (the caller's work between two results) the worker
    already flies the next one: it was sent before the result was yielded."""
    pool = WorkerPool(1)
    chunks = [[0, 1], [2, 3], [4, 5]]
    held_at_yield = []
    got = []
    for result in pool.run(campaign, chunks, FAKE_BACKEND):
        held_at_yield.append([held for _, held in pool.procs.values()])
        got.append(result.run_ids)
    assert got == chunks
    assert held_at_yield == [[[2, 3]], [[4, 5]], [None]]


def test_a_vehicles_schedule_is_built_once_for_all_the_models_of_a_chunk():
    veh = load_vehicle(ROOT / "vehicles" / "representative_booster.yaml")
    arrays._SCHEDULES.clear()
    first = arrays._schedule_of(veh.model)
    assert arrays._schedule_of(veh.model) is first  # the same object: not rebuilt
    ref = arrays.discrete_schedule(veh.model)
    assert len(first) == len(ref) > 10
    for a, b in zip(first, ref):
        assert a["time_s"] == b["time_s"]
        for k in "abcd":
            assert np.array_equal(a[k], b[k])
    # another model object (an equal copy: a dispersed draw is another object) is its own entry
    other = load_vehicle(ROOT / "vehicles" / "representative_booster.yaml")
    assert arrays._schedule_of(other.model) is not first
    # a batch compiled from the memo equals one compiled from scratch, array for array
    hit = arrays.compile_batch([veh, other], 1)
    arrays._SCHEDULES.clear()
    fresh = arrays.compile_batch([veh, other], 1)
    for name in ("P", "ap_t", "ap_m"):
        assert np.array_equal(getattr(hit, name), getattr(fresh, name)), name


def test_the_schedule_memo_keeps_the_last_batch(monkeypatch):
    monkeypatch.setattr(arrays, "_SCHEDULES_MIN", 3)
    arrays._SCHEDULES.clear()
    veh = [load_vehicle(ROOT / "vehicles" / "representative_booster.yaml") for _ in range(5)]
    for v in veh:
        arrays._schedule_of(v.model)
    assert len(arrays._SCHEDULES) == 3
    assert [e[0] for e in arrays._SCHEDULES.values()] == [v.model for v in veh[2:]]  # oldest out first
    # a batch larger than the minimum: all of it is kept, so its next slosh model hits
    arrays._SCHEDULES.clear()
    arrays.compile_batch(veh, 1)
    assert [e[0] for e in arrays._SCHEDULES.values()] == [v.model for v in veh]
    kept = [e[1] for e in arrays._SCHEDULES.values()]
    arrays.compile_batch(veh, 2)
    assert [e[1] for e in arrays._SCHEDULES.values()] == kept and all(
        a is b for a, b in zip(kept, (arrays._SCHEDULES[id(v.model)][1] for v in veh)))
    arrays._SCHEDULES.clear()


def _pids(pool):
    return sorted(p.pid for p, _ in pool.procs.values())


def test_the_pool_keeps_its_workers_between_the_runs_of_one_campaign(campaign, tmp_path):
    """A stopping rule runs the pool once per segment: the same workers fly every segment;
    another campaign gets fresh ones, and an interrupted run stops them."""
    pool = WorkerPool(2)
    try:
        assert [r.run_ids for r in pool.run(campaign, [[0, 1], [2, 3]], FAKE_BACKEND)] in ([[0, 1], [2, 3]], [[2, 3], [0, 1]])
        first = _pids(pool)
        assert len(first) == 2 and all(p.is_alive() for p, _ in pool.procs.values())
        assert [r.run_ids for r in pool.run(campaign, [[4, 5]], FAKE_BACKEND)] == [[4, 5]]
        assert set(_pids(pool)) <= set(first)  # no worker was started for the second segment
        from montecarlo.testing import FakeBackend

        assert [r.run_ids for r in pool.run(campaign, [[0, 1]], FakeBackend())] == [[0, 1]]
        second = _pids(pool)
        assert not set(second) & set(first)  # another backend object: new workers
        first = second
        shutil.copy(DATA / "fake_vehicle.yaml", tmp_path / "fake_vehicle.yaml")
        shutil.copy(DATA / "fake_campaign.yaml", tmp_path / "c.yaml")
        other = load_campaign(tmp_path / "c.yaml", backend=FAKE_BACKEND)
        gen = pool.run(other, [[0, 1], [2, 3], [4, 5]], FAKE_BACKEND)
        next(gen)
        assert not set(_pids(pool)) & set(first)  # the other campaign's workers are new
        gen.close()  # interrupted: its workers are stopped
        assert pool.procs == {}
    finally:
        pool.close()


def _tabulate_by_pandas(campaign, rows):
    """The table as it was built before (a DataFrame of the row dicts, then a pandas
    ``astype`` per column): the oracle of :func:`tabulate`."""
    fixed = row_columns(campaign)
    extra = sorted({k for r in rows for k in r} - set(fixed))
    df = pd.DataFrame(rows, columns=list(fixed) + extra)
    for c, dt in fixed.items():
        if dt == "string":
            df[c] = df[c].map(lambda v: None if v is None or (isinstance(v, float) and math.isnan(v)) else str(v)).astype(object)
        else:
            df[c] = df[c].astype(dt)
    for c in extra:
        df[c] = df[c].astype("float64")
    return df


def test_tabulate_equals_the_dataframe_of_dicts(campaign, monkeypatch):
    import montecarlo.runner as runner

    seen = {}
    monkeypatch.setattr(runner, "tabulate", lambda c, rows: seen.setdefault("rows", rows) and tabulate(c, rows))
    run_chunk(campaign, [0, 1, 2], FAKE_BACKEND)
    rows = [dict(r) for r in seen["rows"]]
    assert len(rows) == 6 and any(k.startswith("flight.") for k in rows[0])
    # missing values of every kind: a key absent, None and NaN in strings and numbers
    flight = sorted(k for k in rows[0] if k.startswith("flight."))[0]
    del rows[0][flight]
    rows[1]["message"] = None
    rows[2]["message"] = math.nan
    rows[3][flight] = None
    del rows[4]["status"]
    del rows[5]["rotary"]
    for case in (rows, seen["rows"], []):
        got, want = tabulate(campaign, case), _tabulate_by_pandas(campaign, case)
        # the part file's table: pyarrow's conversion of the DataFrame of dicts, column for
        # column and type for type (without the pandas metadata, which the part no longer
        # stores: reading it back gives the same dtypes, and runs.parquet's metadata comes
        # from the file's column types, montecarlo.consolidate)
        arrow = pa.Table.from_pandas(want, preserve_index=False).replace_schema_metadata(None)
        if not case:  # no rows: pyarrow gave the string columns its null type; the table keeps string
            assert [f.type for f in got.schema if f.name == "model"] == [pa.string()]
            arrow = arrow.cast(got.schema)
        assert got.equals(arrow)
        if case:  # and a part file read back: the same DataFrame as from the part stored before
            pd.testing.assert_frame_equal(pd.read_parquet(_parquet_bytes(got)),
                                          pd.read_parquet(_parquet_bytes(pa.Table.from_pandas(want, preserve_index=False))),
                                          check_exact=True)
    got = tabulate(campaign, rows).to_pandas()
    assert pd.isna(got.loc[1, "message"]) and pd.isna(got.loc[2, "message"]) and pd.isna(got.loc[4, "status"])
    assert math.isnan(got.loc[0, flight]) and math.isnan(got.loc[3, flight])
    assert got["run_id"].dtype == np.int64 and got["rotary"].dtype == bool


def test_a_part_file_is_the_chunks_table_without_pandas_metadata(campaign, tmp_path):
    """write_chunk stores tabulate's table as it is (no pandas schema metadata: ~half of a
    part's bytes), refuses anything else in one line, and the store reads it back as the
    rows; a campaign's runs.parquet still carries pandas' metadata (montecarlo.consolidate)."""
    import pyarrow.parquet as pq

    from montecarlo.engine import run_campaign
    from montecarlo.store import ResultStore

    res = run_chunk(campaign, [0, 1], FAKE_BACKEND)
    store = ResultStore.open(tmp_path / "o", campaign, resume=False)
    try:
        with pytest.raises(TypeError, match="pyarrow Table .* got DataFrame"):
            store.write_chunk(dataclasses.replace(res, rows=res.rows.to_pandas()), 0)
        assert not (tmp_path / "o" / "parts").exists()  # refused before anything was written
        store.write_chunk(res, 0)
    finally:
        store.close()
    part = next((tmp_path / "o" / "parts").glob("runs-*.parquet"))
    stored = pq.read_table(part)
    assert stored.schema.metadata is None and stored.equals(res.rows)
    run_campaign(campaign, tmp_path / "c", workers=1, backend=FAKE_BACKEND, progress=False)
    assert pq.read_schema(tmp_path / "c" / "runs.parquet").pandas_metadata is not None


def test_git_is_asked_once_per_process_until_it_answers(monkeypatch):
    import montecarlo.store as store

    calls = []
    answers = iter(["unknown", "abc123", "def456"])
    monkeypatch.setattr(store, "_REVISION", [])
    monkeypatch.setattr(store, "_ask_git", lambda: calls.append(1) or next(answers))
    assert store.git_revision() == "unknown"  # no answer (a timeout): asked again next time
    assert [store.git_revision() for _ in range(3)] == ["abc123"] * 3
    assert len(calls) == 2


def _parquet_bytes(table):
    """An Arrow table as a Parquet file in memory (as a part is stored)."""
    import io

    import pyarrow.parquet as pq

    buf = io.BytesIO()
    pq.write_table(table, buf)
    buf.seek(0)
    return buf


def test_a_mixed_choice_reads_the_same_whatever_the_chunking(tmp_path):
    """A choice of numbers and a word (``zeta_t: [0, 0.002, smooth_wall]``) is a string
    column. The DataFrame of dicts turned the int 0 into 0.0 in a chunk that drew no word, so
    the same draw read '0.0' or '0' by chunking; column by column it is str(value) always."""
    shutil.copy(DATA / "fake_vehicle.yaml", tmp_path / "fake_vehicle.yaml")
    text = (DATA / "fake_campaign.yaml").read_text()
    old = """  - path: tanks.hutton.zeta_t
    dist: truncnormal
    mean: 0.00184
    std: 0.0005
    low: 0.0005
    high: 0.004
"""
    assert old in text
    text = text.replace(old, """  - path: tanks.hutton.zeta_t
    dist: choice
    values: [0, 0.002, smooth_wall]
""")
    (tmp_path / "c.yaml").write_text(text)
    c = load_campaign(tmp_path / "c.yaml", backend=FAKE_BACKEND)
    col = "tanks.hutton.zeta_t"
    assert row_columns(c)[col] == "string"
    whole = run_chunk(c, list(range(12)), FAKE_BACKEND).rows.to_pandas()
    values = set(whole[col])
    assert {"0", "0.002", "smooth_wall"} <= values and "0.0" not in values
    # a chunk that draws 0 and 0.002 but no word (the old table read 0 as '0.0' there)
    first = {v: int(whole.run_id[whole[col] == v].iloc[0]) for v in ("0", "0.002")}
    pair = run_chunk(c, sorted(first.values()), FAKE_BACKEND).rows.to_pandas()
    for v, r in first.items():
        assert set(pair.loc[pair.run_id == r, col]) == {v}


def test_released_workers_exit_on_their_own_while_the_caller_goes_on(campaign):
    """The campaign releases its workers before consolidating its table: they exit by
    themselves meanwhile (normally), close() only reaps them, and a later run starts anew."""
    import time

    pool = WorkerPool(2)
    try:
        assert len(list(pool.run(campaign, [[0, 1], [2, 3]], FAKE_BACKEND))) == 2
        procs = [p for p, _ in pool.procs.values()]
        assert len(procs) == 2
        pool.release()
        assert pool.procs == {} and len(pool.leaving) == 2
        deadline = time.monotonic() + 20.0
        while any(p.is_alive() for p in procs) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert [p.exitcode for p in procs] == [0, 0]  # exited, not killed, before any close
        assert [r.run_ids for r in pool.run(campaign, [[4, 5]], FAKE_BACKEND)] == [[4, 5]]
        assert not {p.pid for p, _ in pool.procs.values()} & {p.pid for p in procs}
    finally:
        pool.close()
    assert pool.procs == {} and pool.leaving == []


def test_stored_tables_encode_only_non_float_columns_as_dictionaries(tmp_path):
    """The store writes float columns plainly (a float channel has about as many distinct
    values as rows: pyarrow's default dictionary attempt made a history part 4-5x slower to
    write and 16 % larger) and keeps dictionaries for the others; the data read back is the
    table written."""
    import pyarrow.parquet as pq

    from montecarlo.store import atomic_write_table

    n = 500
    table = pa.table({"run_id": pa.array(np.repeat(np.arange(5), n // 5)),
                      "model": pa.array(["bauer_split"] * n),
                      "t_s": pa.array(np.arange(n) * 0.1), "y_m": pa.array(np.sin(np.arange(n)))})
    path = tmp_path / "part.parquet"
    size, digest = atomic_write_table(path, table)
    from montecarlo.store import file_digest

    assert (size, digest) == file_digest(path)  # taken of the bytes written: those on disk
    assert not list(tmp_path.glob(".*.tmp"))
    meta = pq.ParquetFile(path).metadata.row_group(0)
    enc = {meta.column(i).path_in_schema: meta.column(i).encodings for i in range(meta.num_columns)}
    assert not any("DICTIONARY" in e for e in enc["t_s"] + enc["y_m"]), enc
    assert any("DICTIONARY" in e for e in enc["model"]), enc
    assert pq.read_table(path).equals(table)
    # the consolidation's writer the same
    from montecarlo.consolidate import write_runs

    out = tmp_path / "runs.parquet"
    write_runs([path], out, {"run_id": "int64", "model": "string"}, {})
    meta = pq.ParquetFile(out).metadata.row_group(0)
    enc = {meta.column(i).path_in_schema: meta.column(i).encodings for i in range(meta.num_columns)}
    assert not any("DICTIONARY" in e for e in enc["t_s"] + enc["y_m"]), enc
    assert any("DICTIONARY" in e for e in enc["model"]), enc
    assert pq.read_table(out).select(table.column_names).to_pydict() == table.to_pydict()


def test_results_are_read_only_views_of_the_record():
    """``results_from`` hands out each channel as a read-only view of the batch's record
    (its ~90 copies per flight were ~1.5 ms, most of it fresh pages): the same values as the
    copies it replaced, and no result can write into another's record."""
    from delta_sim import sim
    from delta_sim.kernel_interface import channel_columns

    vs = [load_vehicle(ROOT / "vehicles" / "representative_booster.yaml")] * 2
    prep = sim.prepare(vs, slosh_model="bauer", duration_s=1.0)
    sim.run_prepared(prep)
    results = sim.results_from(prep)
    cols = channel_columns(prep.batch.tanks)
    for i, r in enumerate(results):
        n = int(prep.n_rec[i])
        assert len(r.t_s) == n == 21  # 0 to 1 s at the default 20 Hz
        for name, col in cols.items():
            if name == "time_s":
                continue
            a = r.channels[name]
            np.testing.assert_array_equal(a, prep.rec[i, col, :n].copy())
            assert np.shares_memory(a, prep.rec) and not a.flags.writeable
        with pytest.raises(ValueError):
            r.channels["altitude_m"][0] = 0.0


def test_record_memory_is_reused_only_when_no_result_views_it():
    """The records come from a pool (``delta_sim.sim.RecordPool``: fresh pages cost up to
    ~200 ms per campaign chunk's record on the 2-core box): a record some result still views is never handed
    out again, so earlier results keep their values; once the results are gone, the next
    batch reuses the memory; and idle memory stays within the pool's bound."""
    import gc

    from delta_sim import sim

    pool = sim.RecordPool(max_free_bytes=3 * 8 * 1000)
    a = pool.take((2, 10, 50))
    assert a.shape == (2, 10, 50) and np.isnan(a).all()
    a[:] = 1.0
    view = a[1, 3]  # as a FlightResult's channel is
    del a
    b = pool.take((2, 10, 50))
    assert not np.shares_memory(b, view) and np.isnan(b).all() and (view == 1.0).all()
    address = b.__array_interface__["data"][0]
    del b
    c = pool.take((1, 10, 50))  # smaller: a view of the free buffer
    assert c.__array_interface__["data"][0] == address and np.isnan(c).all()
    del view, c
    gc.collect()
    held, free = pool.held_bytes()
    assert held == free == 2 * 8000
    d = pool.take((3, 10, 50))  # larger than both free buffers: a third one
    e = pool.take((3, 10, 50))  # and a fourth
    del d, e
    assert pool.held_bytes() == (40000, 40000)
    f = pool.take((1, 10, 50))  # a take releases idle buffers beyond the bound, the largest first
    # the smallest free buffer (8000 B) serves it; idle 8000 + 2 x 12000 > 24000: one 12000 goes
    assert pool.held_bytes() == (28000, 20000)
    del f
    g = pool.take((1, 10, 10))  # 800 B: no free buffer is at most twice it, so a new one
    assert g.__array_interface__["data"][0] not in {b.__array_interface__["data"][0] for b in pool._buffers[:-1]}
    # f's 8000 B came free: idle 2 x 8000 + 12000 > 24000, so the 12000 went
    assert pool.held_bytes() == (16800, 16000)
    big = pool.take((4, 10, 100))  # 32000 B > the bound: plain memory, not pooled
    assert big.base is None and np.isnan(big).all() and pool.held_bytes() == (16800, 16000)
    pool.trim()  # every idle buffer released; the busy one (g's) kept
    assert pool.held_bytes() == (800, 0)
    del g, big

    # the propagator's own pool: a result kept across later batches is untouched by them
    vs = [load_vehicle(ROOT / "vehicles" / "representative_booster.yaml")] * 2
    kept = sim.simulate(vs, slosh_model="bauer", duration_s=0.5)
    before = {k: v.copy() for k, v in kept[1].channels.items()}
    for model in ("pendulum", "bauer", "none"):
        sim.simulate(vs, slosh_model=model, duration_s=0.5)
    for k, v in before.items():
        np.testing.assert_array_equal(kept[1].channels[k], v, err_msg=k)
    assert any(kept[0].t_s.base is b for b in sim.RECORDS._buffers)  # a view of a pool buffer
    owners = [id(b) for b in sim.RECORDS._buffers]  # ids only: a reference would keep them busy
    del kept, before
    gc.collect()
    again = sim.simulate(vs, slosh_model="bauer", duration_s=0.5)
    assert id(again[0].t_s.base) in owners  # the memory was reused, not allocated again
