"""runs.parquet is streamed from the part files one at a time (montecarlo.consolidate): the
same table as concatenating the parts in memory, in row groups of a bounded size."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from montecarlo.consolidate import write_runs

FIXED = {"run_id": "int64", "model": "string", "status": "string", "message": "string", "x": "float64",
         "lox.rotary": "bool", "lox.rotary_direction": "int8"}


def _part(ids, flight=True):
    rows = []
    for r in ids:
        for m in ("pendulum", "bauer_split"):  # not sorted by model within the part
            row = {"run_id": r, "model": m, "status": "ok", "message": "", "x": r * 0.5,
                   "lox.rotary": bool(r % 2), "lox.rotary_direction": np.int8(r % 3 - 1)}
            if flight:
                row["flight.b"] = float(r)
                row["flight.a"] = -float(r)
            rows.append(row)
    df = pd.DataFrame(rows).astype({"lox.rotary_direction": "int8"})
    return df


def test_streamed_table_equals_the_in_memory_concatenation(tmp_path):
    parts = {"p2.parquet": _part([4, 5]), "p0.parquet": _part([0, 1]), "p1.parquet": _part([2, 3], flight=False)}
    for name, df in parts.items():
        pq.write_table(pa.Table.from_pandas(df, preserve_index=False), tmp_path / name)
    out = tmp_path / "runs.parquet"
    write_runs([tmp_path / n for n in parts], out, FIXED, {b"k": b"v"}, row_group_rows=8)
    got = pd.read_parquet(out)
    ref = pd.concat(list(parts.values()), ignore_index=True)
    ref = ref[list(FIXED) + ["flight.a", "flight.b"]].sort_values(["run_id", "model"], kind="stable").reset_index(drop=True)
    for c in ("flight.a", "flight.b"):
        ref[c] = ref[c].astype("float64")
    pd.testing.assert_frame_equal(got, ref, check_exact=True)
    f = pq.ParquetFile(out)
    # parts of 4 rows gathered into row groups of at least 8 rows: [0-1 + 2-3], [4-5]
    assert [f.metadata.row_group(i).num_rows for i in range(f.num_row_groups)] == [8, 4]
    assert f.schema_arrow.metadata[b"k"] == b"v"
    assert got.loc[got.run_id.isin([2, 3]), "flight.a"].isna().all()  # a part without flight columns
    assert not any(p.name.startswith(".") for p in tmp_path.iterdir())  # no temporary left


def test_a_part_with_an_all_null_column_or_no_statistics(tmp_path):
    """A chunk whose every message is None stores that column as arrow's null type, and a
    part written without column statistics gives its first run id by reading the column:
    the file is still the in-memory concatenation (the parts are conformed in arrow)."""
    quiet = _part([2, 3])
    quiet["message"] = None
    parts = {"a.parquet": _part([4, 5]), "b.parquet": quiet, "c.parquet": _part([0, 1])}
    for name, df in parts.items():
        pq.write_table(pa.Table.from_pandas(df, preserve_index=False), tmp_path / name,
                       write_statistics=name != "a.parquet")
    assert pq.read_schema(tmp_path / "b.parquet").field("message").type == pa.null()
    assert pq.ParquetFile(tmp_path / "a.parquet").metadata.row_group(0).column(0).statistics is None
    out = tmp_path / "runs.parquet"
    write_runs([tmp_path / n for n in parts], out, FIXED, {}, row_group_rows=100)
    got = pd.read_parquet(out)
    ref = pd.concat(list(parts.values()), ignore_index=True)
    ref = ref[list(FIXED) + ["flight.a", "flight.b"]].sort_values(["run_id", "model"], kind="stable").reset_index(drop=True)
    ref["message"] = ref["message"].astype(got["message"].dtype)  # the concatenation's None made it object
    pd.testing.assert_frame_equal(got, ref, check_exact=True)
    assert list(got.run_id) == [0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 5, 5]
    assert got.loc[got.run_id.isin([2, 3]), "message"].isna().all()
    assert pq.read_schema(out).field("message").type == pa.string()


def test_the_file_keeps_pandas_metadata_for_every_column(tmp_path):
    """runs.parquet's schema carries pandas' metadata (what read_parquet restores dtypes and
    the column order from), derived from the file's column types and naming every column of
    the file, beside the campaign's own keys: what pyarrow gives the DataFrame of the first
    part (how it was derived before), and the same whatever that part holds (a string column
    with no value in it read as pandas' 'empty' object column)."""
    parts = {"p1.parquet": _part([2, 3], flight=False), "p0.parquet": _part([0, 1])}
    for name, df in parts.items():
        pq.write_table(pa.Table.from_pandas(df, preserve_index=False), tmp_path / name)
    out = tmp_path / "runs.parquet"
    write_runs([tmp_path / n for n in parts], out, FIXED, {b"k": b"v"})
    schema = pq.read_schema(out)
    meta = schema.pandas_metadata
    assert meta is not None and schema.metadata[b"k"] == b"v"
    assert [c["name"] for c in meta["columns"]] == schema.names == list(FIXED) + ["flight.a", "flight.b"]
    types = {c["name"]: c["pandas_type"] for c in meta["columns"]}
    assert types["run_id"] == "int64" and types["lox.rotary"] == "bool" and types["flight.a"] == "float64"
    assert meta["index_columns"] == []
    first = pd.read_parquet(tmp_path / "p0.parquet")[list(FIXED) + ["flight.a", "flight.b"]]
    assert pa.Table.from_pandas(first, schema=schema.remove_metadata(), preserve_index=False).schema.pandas_metadata == meta
    quiet = _part([0, 1])
    quiet["message"] = None
    pq.write_table(pa.Table.from_pandas(quiet, preserve_index=False), tmp_path / "p0.parquet")
    assert pq.read_schema(tmp_path / "p0.parquet").field("message").type == pa.null()
    write_runs([tmp_path / n for n in parts], out, FIXED, {b"k": b"v"})
    assert pq.read_schema(out).pandas_metadata == meta
