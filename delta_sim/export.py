"""A flight's history as a pandas DataFrame and as a parquet file (``FlightResult.to_pandas``,
``FlightResult.to_parquet``; what ``delta-sim fly --out`` writes).

One column per channel, SI units with the unit as the column-name suffix (``_m``, ``_m_s``,
``_rad``, ``_n``, ``_kg``, ``_pa``, ...), time first (``t_s``). The parquet schema metadata
holds the run: ``delta_sim.vehicle``, ``.source``, ``.slosh_model``, ``.dt_s``, ``.autopilot``
(when known), ``.status``, ``.message``, ``.summary`` (JSON) and ``.units``.
"""

from __future__ import annotations

import json
from pathlib import Path

from delta_sim import files

#: the unit convention, stored with every file
UNITS_NOTE = "SI; the unit is the column-name suffix (_m, _m_s, _rad, _n, _kg, _pa, ...)"
#: meta keys written to the parquet metadata (prefixed ``delta_sim.``)
META_KEYS = ("vehicle", "source", "slosh_model", "dt_s", "autopilot")


def flight_frame(res):
    """``t_s`` and every channel of ``res`` (a FlightResult) as a :class:`pandas.DataFrame`."""
    import pandas as pd

    return pd.DataFrame({"t_s": res.t_s, **res.channels})


def write_flight_parquet(res, path) -> None:
    """Write ``res`` to ``path`` (parquet). The file is written beside the target and renamed
    over it when complete, so an existing file is never left half-written."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.Table.from_pandas(flight_frame(res), preserve_index=False)
    meta = dict(table.schema.metadata or {})
    for k in META_KEYS:
        if k in res.meta:
            v = res.meta[k]
            meta[f"delta_sim.{k}".encode()] = (repr(float(v)) if k == "dt_s" else str(v)).encode()
    meta.update({
        b"delta_sim.status": res.status.encode(), b"delta_sim.message": res.message.encode(),
        b"delta_sim.summary": json.dumps(res.summary).encode(), b"delta_sim.units": UNITS_NOTE.encode(),
    })
    with files.replacing(Path(path)) as tmp:
        pq.write_table(table.replace_schema_metadata(meta), tmp)


def read_flight_parquet(path):
    """``(DataFrame, metadata)`` of a file written by :func:`write_flight_parquet`;
    ``metadata`` maps the keys without the ``delta_sim.`` prefix to strings (``summary``
    decoded from JSON, ``dt_s`` to float)."""
    import pyarrow.parquet as pq

    table = pq.read_table(path)
    meta = {}
    for k, v in (table.schema.metadata or {}).items():
        if k.startswith(b"delta_sim."):
            meta[k.decode()[len("delta_sim."):]] = v.decode()
    if "summary" in meta:
        meta["summary"] = json.loads(meta["summary"])
    if "dt_s" in meta:
        meta["dt_s"] = float(meta["dt_s"])
    return table.to_pandas(), meta
