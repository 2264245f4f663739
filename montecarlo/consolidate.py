"""Writing ``runs.parquet`` from the chunks' part files with bounded memory.

The table is sorted by ``(run_id, model)``. A part file holds the rows of one chunk, a run of
consecutive run ids (``montecarlo.engine.plan_chunks``), and chunks never share a run id, so
the parts sorted by their first run id, each sorted within itself, are the table in order:
the parts are streamed through a ``pyarrow.parquet.ParquetWriter``, never all held at once.
They are gathered into row groups of about ``ROW_GROUP_ROWS`` rows: a row group per chunk
would make the file's footer (statistics of every column of every row group, a few hundred
bytes each) grow with the draws, about 20 MB at 20,000 draws in chunks of 50, in the
writer's memory and in every reader's. Memory: one row group plus the writer's buffers,
whatever the number of draws (benchmarks/bench_campaign.py ``--memory``).

Column order and types: the campaign's fixed columns (``montecarlo.runner.row_columns``),
then every ``flight.*`` column any part holds, sorted, as float64 (a part whose runs all
failed before flying has none: its values are null there). The file is the same, value
for value and type for type, as concatenating the parts in memory.
"""

from __future__ import annotations

from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq

from delta_sim import files
from montecarlo.columns import ARROW_TYPES

#: Rows per row group of runs.parquet (~ 20 MB of float columns at 130 columns).
ROW_GROUP_ROWS = 20_000


def _part_keys(path: Path) -> tuple[int, list[str]]:
    """A part's first run id and its column names, from its footer alone where its statistics
    give the id (the writer's default), else by reading the column."""
    with pq.ParquetFile(path) as f:
        meta = f.metadata
    names = meta.schema.to_arrow_schema().names
    if meta.num_rows == 0:
        return -1, names
    j = names.index("run_id")
    stats = [meta.row_group(g).column(j).statistics for g in range(meta.num_row_groups)]
    if all(st is not None and st.has_min_max for st in stats):
        return int(min(st.min for st in stats)), names
    t = read_part(path, select=lambda _: ["run_id"])
    return int(pa.compute.min(t.column("run_id")).as_py()), names


def read_part(path: Path, select=None) -> pa.Table:
    """A part file's table; ``select``: a function of the part's column names giving the
    columns to read (default all). ``ParquetFile.read`` rather than ``pq.read_table``: the
    same table (a single file, no partitioning in its path), without the dataset layer that
    ``read_table`` builds for every call: 1.9 against 4.6 ms for a chunk of 16 rows and 77
    columns, ~0.3 ms per draw of a campaign (issue 15, the machinery's share)."""
    with pq.ParquetFile(path) as f:
        columns = None if select is None else select(f.schema_arrow.names)
        return f.read(columns=columns, use_threads=False)


def _conformed(part: pa.Table, schema: pa.Schema) -> pa.Table:
    """A part's rows in ``schema``'s columns and types, sorted by (run_id, model): a column the
    part lacks is nulls, one it stored as arrow's null type (no value in that chunk) is cast.
    (Arrow alone: a pandas round trip per part cost ~30 ms, 4 s at the end of 1000 draws.)"""
    n = part.num_rows
    have = set(part.column_names)
    cols = [part.column(f.name).cast(f.type) if f.name in have else pa.nulls(n, f.type) for f in schema]
    table = pa.Table.from_arrays(cols, schema=schema)
    return table.take(pa.compute.sort_indices(table, sort_keys=[("run_id", "ascending"), ("model", "ascending")]))


def _pandas_metadata(schema: pa.Schema) -> dict:
    """The schema metadata pandas gives a frame of ``schema``'s columns and types (what
    ``read_parquet`` restores the dtypes from), from an empty frame of those types. It had
    been read off the first part (``read_parquet`` of it, ~16 ms a campaign; the same
    metadata for the parts tested), so it depended on that part's values: a string column
    with no value in the first chunk read as pandas' ``empty`` object column."""
    empty = schema.empty_table().to_pandas()
    return dict(pa.Table.from_pandas(empty, schema=schema, preserve_index=False).schema.metadata or {})


def dictionary_columns(schema: pa.Schema) -> list[str]:
    """The columns of ``schema`` worth dictionary-encoding in a Parquet file: all but the
    floating-point ones. A float channel has about as many distinct values as rows, so
    pyarrow's default attempt at a dictionary for every column is wasted work: a chunk's
    history part (3,191 rows, 21 float channels) took 3.9 ms to write and 625 kB with it,
    0.8 ms and 524 kB without (issue 15: the campaign machinery's share)."""
    return [f.name for f in schema if not pa.types.is_floating(f.type)]


def write_runs(parts: list[Path], out: Path, fixed: dict[str, str], metadata: dict[bytes, bytes],
               row_group_rows: int = ROW_GROUP_ROWS) -> None:
    """Stream ``parts`` into ``out`` (atomically: :func:`delta_sim.files.replacing`).

    ``fixed``: the fixed columns and their dtypes (``row_columns``); ``metadata``: schema
    metadata added to the file's (provenance, the campaign and vehicle texts).
    """
    keys = {p: _part_keys(p) for p in parts}
    parts = sorted(parts, key=lambda p: keys[p][0])
    extra = sorted({n for p in parts for n in keys[p][1]} - set(fixed))
    names = list(fixed) + extra
    dtypes = {**fixed, **{c: "float64" for c in extra}}
    schema = pa.schema([pa.field(c, ARROW_TYPES[dtypes[c]]) for c in names])
    writer = None
    buffer: list[pa.Table] = []

    def flush():
        if buffer:
            writer.write_table(pa.concat_tables(buffer), row_group_size=sum(t.num_rows for t in buffer) or 1)
            buffer.clear()

    with files.replacing(out) as tmp:  # renamed over out once the writer has closed it
        try:
            for p in parts or [None]:
                table = _conformed(read_part(p), schema) if p is not None else schema.empty_table()
                if writer is None:
                    meta = _pandas_metadata(schema)
                    meta.update(metadata)
                    writer = pq.ParquetWriter(tmp, schema.with_metadata(meta),
                                              use_dictionary=dictionary_columns(schema))
                buffer.append(table.replace_schema_metadata(writer.schema.metadata))
                if sum(t.num_rows for t in buffer) >= row_group_rows:
                    flush()
            flush()
        finally:
            if writer is not None:
                writer.close()
