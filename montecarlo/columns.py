"""The per-run columns of a campaign's results table that do not depend on the campaign
schema: the detector and severity columns of each tank, the dtype of a dispersed value, and
the flight-summary columns. Kept apart from :mod:`montecarlo.runner` so that the schema's
requirement validation can name the columns without importing the runner (which imports the
sampling, which imports the schema: a cycle)."""

from __future__ import annotations

import numpy as np
import pyarrow as pa

from montecarlo import severity as sev
from montecarlo.detect import FLAG_DTYPES


#: the Arrow type of each column dtype of the results table (the part files and runs.parquet)
ARROW_TYPES = {"int64": pa.int64(), "int8": pa.int8(), "bool": pa.bool_(), "float64": pa.float64(),
               "string": pa.string()}


def flag_columns(tanks: tuple[str, ...]) -> dict[str, str]:
    """The detector columns (any tank, then per tank, with the severity's) and their dtypes."""
    cols = {"rotary": "bool", "unstable": "bool", "diverged": "bool"}
    for tank in tanks:
        for k, dt in FLAG_DTYPES.items():
            cols[f"{tank}.{k}"] = dt
        for k, dt in sev.SEVERITY_DTYPES.items():
            cols[f"{tank}.{k}"] = dt
    return cols


def dispersion_dtype(d) -> str:
    """The column dtype of a dispersed value: float64, or a choice's bool / string."""
    if d.dist != "choice":
        return "float64"
    vals = d.values
    if all(isinstance(v, bool) for v in vals):
        return "bool"
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in vals):
        return "float64"
    return "string"


def summary_names(backend, vehicle, spec) -> tuple[str, ...]:
    """Names of the flight summary (``flight.<name>`` columns) from a one-second flight."""
    res = backend.simulate([vehicle], slosh_model=spec.models[0], duration_s=1.0, dt_s=spec.dt_s,
                           output_rate_hz=spec.output.sample_rate_hz)
    return tuple(k[len("flight."):] for k in summary_values(res[0].summary))


def numeric_columns(dispersions, tanks: tuple[str, ...], summary_names=None) -> list[str]:
    """The numeric per-run columns a requirement may name: numeric dispersed values, the
    detector and severity columns of every tank, ``flight.<name>`` of each summary name."""
    cols = [p for d in dispersions if d is not None and dispersion_dtype(d) == "float64" for p in d.paths]
    cols += [c for c, dt in flag_columns(tanks).items() if dt != "bool"]
    cols += [f"flight.{k}" for k in (summary_names or ())]
    return cols


def summary_values(summary: dict) -> dict[str, float]:
    """A flight summary's numeric values as ``flight.<name>`` floats."""
    out = {}
    for k, v in (summary or {}).items():
        if isinstance(v, (bool, np.bool_)):
            out[f"flight.{k}"] = float(v)
        elif isinstance(v, (int, float, np.integer, np.floating)):
            out[f"flight.{k}"] = float(v)
    return out
