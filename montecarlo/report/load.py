"""Read a campaign results directory into one table, finished or not.

The layout (written by the campaign engine, ``montecarlo.store``):

* ``runs.parquet``: one row per ``(run_id, model)``; columns ``run_id``, ``model``,
  ``status`` (``"ok"`` or a failure kind), ``message``, each dispersed value under its
  dotted vehicle path (``tanks.lox.zeta_r``), ``rotary`` (any tank) and per tank
  ``<tank>.rotary``, ``<tank>.rotary_onset_s``, ``<tank>.max_amplitude_m``,
  ``<tank>.unstable``, ... (the fields of :class:`montecarlo.detect.TankFlags`), plus
  vehicle-level measures such as ``max_roll_rate_deg_s``. The parquet schema metadata holds
  the provenance (package version, git revision, config hash).
* ``parts/*.parquet``: the same rows, one file per finished chunk, while a campaign runs
  or after it was interrupted (then ``runs.parquet`` may be missing).
* ``manifest.json`` and ``manifest.journal`` (:func:`montecarlo.store.read_manifest`): the
  chunks completed and the files each wrote (a part file the manifest does not list belongs
  to a chunk killed while being written and is ignored);
  ``campaign.yaml`` and ``vehicle.yaml`` (the files as run); ``provenance.json``.
* ``histories/``: a parquet dataset partitioned by model (``model=bauer/...``), rows
  ``run_id, t_s, <channel>...``, often only for flagged runs.

Everything the report knows about the directory goes through :func:`load_results`; the
rest of the report works on the :class:`CampaignResults` it returns and never reads files.

**Memory.** The table is read as a ``pyarrow.dataset`` (``runs.parquet``, or the listed part
files under one unified schema) and never held whole: :attr:`CampaignResults.runs` holds
only the *core* columns every section needs (run id, model, status and the rotary /
unstable / diverged flags, a few bytes a row), and any other column is read when a section
asks for it, for the rows it asks for (:meth:`CampaignResults.with_columns`: column
projection, then the rows by position), one or a few columns at a time. The peak memory
therefore grows with the draws by a few columns of floats, not by the whole table
(``benchmarks/bench_campaign.py --report-rows``; docs/campaigns.md, "Scale: memory").
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.dataset as pads
import pyarrow.parquet as pq
import yaml

from delta_sim.errors import InputError, parse_yaml
from montecarlo.detect import FLAG_DTYPES
from montecarlo.store import META_KEY, RUNS, read_manifest_files

#: Per-tank detector fields, stored as ``<tank>.<field>`` (:class:`montecarlo.detect.TankFlags`).
TANK_FIELDS = tuple(FLAG_DTYPES)

#: Columns that are neither dispersed values nor per-tank fields.
BOOK_KEEPING = ("run_id", "model", "status", "message", "seed", "chunk", "wall_s")

RUNS_FILE = RUNS
PARTS_DIR = "parts"
HISTORIES_DIR = "histories"
CAMPAIGN_FILE = "campaign.yaml"
VEHICLE_FILE = "vehicle.yaml"
PROVENANCE_FILE = "provenance.json"
#: Prefix of the vehicle-level flight summary columns (``flight.max_roll_rate_rad_s``).
FLIGHT_PREFIX = "flight."
#: Flags held in memory for every row (any tank, and ``<tank>.<flag>`` per tank): the core.
CORE_FLAGS = ("rotary", "unstable", "diverged")


@dataclass(frozen=True)
class CampaignResults:
    """A campaign's completed runs and what is known about the plan."""

    directory: Path  #: the results directory, absolute
    #: one row per completed (run_id, model), sorted by model then run_id; only the core
    #: columns (run_id, model, status, the flags); index: the row's position in the table
    #: read (what :meth:`with_columns` reads other columns by)
    runs: pd.DataFrame
    source: str  #: where the rows came from ("runs.parquet" or "parts/ (k files)")
    finished: bool  #: True when runs.parquet exists (the campaign wrote its final table)
    models: tuple[str, ...]  #: models in campaign order
    tanks: tuple[str, ...]  #: tank names found in the per-tank columns
    dispersed: tuple[str, ...]  #: dispersed-value columns (dotted vehicle paths)
    draws_planned: int | None  #: draws the campaign file asks for (None when unknown)
    provenance: dict = field(default_factory=dict)
    campaign: dict | None = None  #: the campaign file as run (parsed YAML)
    tank_radius_m: dict = field(default_factory=dict)  #: nominal radius per tank, m
    #: a staged vehicle's tanks -> their stage's name ({} for a one-stage vehicle)
    tank_stage: dict = field(default_factory=dict)
    histories: Path | None = None  #: the histories dataset, when kept
    stopped: dict | None = None  #: the stopping rule's decision (manifest "stopped"), if it stopped
    columns: tuple[str, ...] = ()  #: every column of the table, in the file's order
    table: pads.Dataset | None = field(default=None, repr=False, compare=False)  #: the table on disk
    flag: str = "directory"  #: the argument named when a file turns out damaged
    #: history files found damaged (path relative to the directory -> why), skipped: the
    #: numbers never depend on histories, only some figures do (filled as they are read)
    damaged_histories: dict = field(default_factory=dict, compare=False)

    @property
    def n_planned(self) -> int | None:
        """Runs planned: draws x models (None when the plan is unknown); a campaign its
        stopping rule ended plans the draws it stopped at."""
        if self.stopped and isinstance(self.stopped.get("draws"), int):
            return self.stopped["draws"] * len(self.models)
        if self.draws_planned is None:
            return None
        return self.draws_planned * len(self.models)

    @property
    def n_complete(self) -> int:
        return len(self.runs)

    @property
    def partial(self) -> bool:
        """True unless the final table exists and holds every planned run."""
        if not self.finished:
            return True
        return self.n_planned is not None and self.n_complete < self.n_planned

    def model_runs(self, model: str, columns=()) -> pd.DataFrame:
        """The rows of ``model`` (core columns, plus ``columns`` read from the table)."""
        return self.with_columns(self.runs[self.runs["model"] == model], columns)

    def with_columns(self, frame: pd.DataFrame, columns) -> pd.DataFrame:
        """``frame`` (rows of :attr:`runs`) with ``columns`` added, read from the table for
        those rows only (column projection and ``Dataset.take`` by position). A name the
        table does not have is skipped."""
        want = [c for c in dict.fromkeys(columns) if c not in frame.columns and c in self.columns]
        if not want or self.table is None:
            return frame
        try:
            got = self.table.take(pa.array(frame.index.to_numpy(dtype=np.int64)), columns=["run_id", *want])
        except Exception as exc:  # noqa: BLE001 - a file damaged after its footer was read
            raise InputError(self.flag, f"the results table in {self.directory} could not be read "
                                        f"({type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}): it was "
                                        "damaged or replaced (a campaign writing there?) since the report began; "
                                        "run the report again once it has ended") from None
        if not np.array_equal(got.column("run_id").to_numpy(), frame["run_id"].to_numpy()):
            # the rows are read by position: the files were replaced since load_results read them
            raise InputError(self.flag, f"the results in {self.directory} changed while the report read them "
                                        "(a campaign writing there?): run the report again once it has ended")
        extra = got.drop_columns(["run_id"]).to_pandas().set_axis(frame.index)
        del got
        _release()
        return pd.concat([frame, extra], axis=1)

    def is_numeric(self, column: str, bool_too: bool = False) -> bool:
        """Whether ``column`` holds numbers (integers or floats; booleans with ``bool_too``)."""
        if self.table is None or column not in self.columns:
            return False
        t = self.table.schema.field(column).type
        return pa.types.is_integer(t) or pa.types.is_floating(t) or (bool_too and pa.types.is_boolean(t))

    def history(self, run_id: int, model: str) -> pd.DataFrame | None:
        """The stored history of one run of one model, sorted by time (None if not kept)."""
        frames = []
        for f in self._history_files(model, run_id):
            t = self._read_history(f, filters=[("run_id", "==", int(run_id))])
            if t is not None and t.num_rows:
                frames.append(t.to_pandas())
        if not frames:
            return None
        df = pd.concat(frames, ignore_index=True)
        return df.sort_values("t_s").reset_index(drop=True)

    def history_runs(self) -> set[tuple[int, str]]:
        """The (run_id, model) pairs whose histories were kept."""
        out = set()
        for model in self.models:
            for f in self._history_files(model):
                t = self._read_history(f, columns=["run_id"])
                if t is not None:
                    out.update((int(r), model) for r in np.unique(t.column("run_id").to_numpy()))
        return out

    def _read_history(self, path: Path, **kw) -> pa.Table | None:
        """One history file (``pq.read_table`` arguments ``kw``), or None when it is damaged
        (recorded in :attr:`damaged_histories`; ``delta-sim campaign --resume`` re-flies its
        chunk)."""
        rel = path.relative_to(self.directory).as_posix()
        if rel in self.damaged_histories:
            return None
        try:
            return pq.read_table(path, **kw)
        except Exception as exc:  # noqa: BLE001 - any failure to read is damage
            first = str(exc).splitlines()[0] if str(exc) else ""
            self.damaged_histories[rel] = f"{type(exc).__name__}: {first}"
            return None

    def _history_files(self, model: str, run_id: int | None = None) -> list[Path]:
        """Parquet files of one model's partition (``histories/model=<model>/``).

        Files are read one by one, not as one dataset, because chunks (and models) may hold
        different channel sets. A file named ``part-<first>-<last>.parquet`` (the store's
        naming) holds runs ``first .. last`` only, which spares reading the others.
        """
        if self.histories is None:
            return []
        d = self.histories / f"model={model}"
        files = sorted(f for f in d.glob("*.parquet") if not f.name.startswith((".", "_"))) if d.is_dir() else []
        files = [f for f in files if f.relative_to(self.directory).as_posix() not in self.damaged_histories]
        if run_id is None:
            return files
        out = []
        for f in files:
            m = _PART_RANGE.fullmatch(f.name)
            if m is None or int(m.group(1)) <= run_id <= int(m.group(2)):
                out.append(f)
        return out


_PART_RANGE = re.compile(r"part-(\d+)-(\d+)\.parquet")


def load_results(directory: str | Path, *, flag: str = "directory") -> CampaignResults:
    """Read ``directory``; raise :class:`InputError` (naming ``flag``) when it holds no results."""
    d = Path(directory)
    if not d.exists():
        raise InputError(flag, f"no such results directory: {d}")
    if not d.is_dir():
        raise InputError(flag, f"not a directory: {d}")
    d = d.resolve()

    # the chunks stored since manifest.json was last rewritten (a running or killed campaign):
    # read_manifest_files reads them first, in the store's order
    journal, manifest = read_manifest_files(d)
    if isinstance(journal, ValueError):
        journal = None  # damaged: the parts are listed as with a damaged manifest (every file)
    if not isinstance(manifest, dict):
        manifest = None  # missing or damaged
    listing = manifest
    if journal is None:
        listing = None
    elif manifest is not None and isinstance(manifest.get("chunks"), dict):
        manifest["chunks"].update(journal)
    runs_path = d / RUNS_FILE
    if runs_path.is_file():
        table, meta = _open_table([runs_path], flag)
        source, finished = RUNS_FILE, True
    else:
        parts = _listed_parts(d, listing)
        if not parts:
            raise InputError(flag, f"no campaign results in {d}: neither {RUNS_FILE} nor completed chunks in {PARTS_DIR}/")
        table, meta = _open_table(parts, flag)
        source, finished = f"{PARTS_DIR}/ ({len(parts)} completed chunk files)", False
    meta = meta or _read_json(d / PROVENANCE_FILE) or {}
    columns = tuple(table.schema.names)
    _verify([runs_path] if finished else parts, flag)  # damage found before anything is written

    missing = [c for c in ("run_id", "model", "status") if c not in columns]
    if missing:
        raise InputError(flag, f"{source} in {d} lacks the column(s) {', '.join(missing)}")
    tanks = tuple(c[: -len(".rotary")] for c in columns if c.endswith(".rotary") and c.count(".") == 1)
    core = ["run_id", "model", "status"] + [c for c in CORE_FLAGS if c in columns]
    core += [f"{t}.{f}" for t in tanks for f in CORE_FLAGS if f"{t}.{f}" in columns]
    try:
        runs = table.to_table(columns=core).to_pandas()
    except Exception as exc:  # noqa: BLE001 - any unreadable file is the user's input
        raise InputError(flag, f"{source} in {d} is not readable: {exc}") from None
    _release()
    if runs.empty:
        raise InputError(flag, f"{source} in {d} holds no completed runs")

    runs["run_id"] = runs["run_id"].astype("int64")
    runs["model"] = runs["model"].astype(str)
    runs["status"] = runs["status"].astype(str)
    # Defensive: should a chunk's rows ever be stored twice, count each run once (the last).
    runs = runs.drop_duplicates(["run_id", "model"], keep="last")

    campaign = _read_yaml(d / CAMPAIGN_FILE)
    campaign = campaign if isinstance(campaign, dict) else None
    models = _models(runs, campaign, meta)
    order = {m: i for i, m in enumerate(models)}
    # (the index stays the row's position in the table: with_columns reads by it)
    runs = runs.sort_values(["model", "run_id"], key=lambda c: c.map(order) if c.name == "model" else c)
    dispersed = _dispersed_columns(columns, campaign, tanks)
    hist = d / HISTORIES_DIR
    has_hist = hist.is_dir() and any(hist.rglob("*.parquet"))
    return CampaignResults(
        directory=d,
        runs=runs,
        source=source,
        finished=finished,
        models=models,
        tanks=tanks,
        dispersed=dispersed,
        draws_planned=_draws_planned(campaign, meta),
        provenance=meta,
        campaign=campaign,
        tank_radius_m=_tank_radii(d, tanks),
        tank_stage=_tank_stages(d, tanks),
        histories=hist if has_hist else None,
        stopped=(manifest or {}).get("stopped") if isinstance((manifest or {}).get("stopped"), dict) else None,
        columns=columns,
        table=table,
        flag=flag,
    )


# ---------------------------------------------------------------------------- helpers
def _listed_parts(d: Path, manifest: dict | None) -> list[Path]:
    """Part files of completed chunks: those the manifest lists (all of parts/ without one)."""
    if manifest and isinstance(manifest.get("chunks"), dict):
        files = []
        for chunk in manifest["chunks"].values():
            files += [d / f for f in chunk.get("files", []) if str(f).startswith(PARTS_DIR + "/")]
        return sorted(f for f in files if f.is_file())
    return sorted((d / PARTS_DIR).glob("*.parquet")) if (d / PARTS_DIR).is_dir() else []


def _release() -> None:
    """Give the memory arrow's pool holds but no longer uses back to the system: its default
    allocator keeps freed buffers, so without this each column read for all rows would stay
    resident (about 5 MiB more per read at 100,000 draws, up to some 70 MiB)."""
    pa.default_memory_pool().release_unused()


def _open_table(paths: list[Path], flag: str) -> tuple[pads.Dataset, dict]:
    """The files as one ``pyarrow.dataset`` (their schemas unified: a part whose runs all
    failed before flying lacks the ``flight.*`` columns, read as nulls) and the provenance
    in their schema metadata. Only the footers are read here."""
    schemas = []
    meta: dict = {}
    for p in paths:
        try:
            schema = pq.read_schema(p)
        except Exception as exc:  # noqa: BLE001 - any unreadable file is the user's input
            raise InputError(flag, f"{p} is not a readable parquet file: {exc}") from None
        meta.update(_decode_metadata(schema.metadata))
        schemas.append(schema)
    try:
        schema = pa.unify_schemas(schemas, promote_options="permissive")
        return pads.dataset([str(p) for p in paths], schema=schema, format="parquet"), meta
    except Exception as exc:  # noqa: BLE001 - parts that cannot form one table
        raise InputError(flag, f"the part files in {paths[0].parent} do not form one table: {exc}") from None


#: Values decoded at a time when the table is verified (a few MB of floats).
VERIFY_VALUES = 200_000


def _verify(paths: list[Path], flag: str) -> None:
    """Decode every value of every file once, a few columns of one row group at a time, so a
    damaged file is reported (one line) before the report writes anything, and the memory
    does not grow with the table."""
    for p in paths:
        try:
            f = pq.ParquetFile(p)
            names = f.schema_arrow.names
            for i in range(f.num_row_groups):
                step = max(1, VERIFY_VALUES // max(f.metadata.row_group(i).num_rows, 1))
                for k in range(0, len(names), step):
                    f.read_row_group(i, columns=names[k:k + step], use_threads=False)
            _release()
        except Exception as exc:  # noqa: BLE001 - any failure to decode is damage
            first = str(exc).splitlines()[0] if str(exc) else ""
            raise InputError(flag, f"{p} is damaged ({type(exc).__name__}: {first}): delta-sim campaign "
                                   "--resume checks the directory, flies damaged chunks again and rewrites "
                                   "runs.parquet") from None


def _decode_metadata(raw: dict | None) -> dict:
    """The provenance in the schema metadata (a JSON object), or {}."""
    raw = raw or {}
    value = raw.get(META_KEY)
    if value is None:
        return {}
    try:
        out = json.loads(value.decode(errors="replace"))
    except ValueError:
        return {}
    return out if isinstance(out, dict) else {}


def _read_yaml(path: Path):
    if not path.is_file():
        return None
    try:
        return parse_yaml(path.read_text(), yaml.SafeLoader)
    except (OSError, yaml.YAMLError):
        return None


def _read_json(path: Path) -> dict | None:
    if not path.is_file():
        return None
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError, RecursionError):
        return None
    return data if isinstance(data, dict) else None


def _models(runs: pd.DataFrame, campaign: dict | None, meta: dict) -> tuple[str, ...]:
    planned: list[str] = []
    for src in (campaign, meta):
        if src and isinstance(src.get("models"), list):
            planned = [str(m) for m in src["models"]]
            break
    seen = sorted(m for m in pd.unique(runs["model"]) if m not in planned)
    return tuple(planned + seen)


def _draws_planned(campaign: dict | None, meta: dict) -> int | None:
    for src in (campaign, meta):
        v = (src or {}).get("draws")
        if isinstance(v, int) and not isinstance(v, bool) and v > 0:
            return v
    return None


def _dispersed_columns(columns: tuple[str, ...], campaign: dict | None, tanks: tuple[str, ...]) -> tuple[str, ...]:
    """Dispersed-value columns: the campaign's dispersion paths, else dotted vehicle paths."""
    if campaign and isinstance(campaign.get("dispersions"), list):
        paths = []
        for disp in campaign["dispersions"]:
            if isinstance(disp, dict):
                ps = disp.get("paths") if isinstance(disp.get("paths"), list) else [disp.get("path")]
                paths += [str(p) for p in ps if p is not None]
        return tuple(p for p in paths if p in columns)
    out = []
    for c in columns:
        if c in BOOK_KEEPING or "." not in c or c.startswith(FLIGHT_PREFIX):
            continue
        if c.partition(".")[0] in tanks and c.count(".") == 1:
            continue  # a per-tank detector field
        out.append(c)
    return tuple(out)


def _vehicle_tanks(d: Path) -> dict:
    """The tank mappings of the vehicle file kept with the results, each with the stage it
    belongs to (``"_stage"``: None for a one-stage vehicle; a staged vehicle's from ``stages``)."""
    data = _read_yaml(d / VEHICLE_FILE)
    out = {}
    if not isinstance(data, dict):
        return out
    if isinstance(data.get("stages"), list):
        for st in data["stages"]:
            if isinstance(st, dict) and isinstance(st.get("tanks"), dict):
                for name, t in st["tanks"].items():
                    if isinstance(t, dict):
                        out[name] = {**t, "_stage": str(st.get("name"))}
    elif isinstance(data.get("tanks"), dict):
        for name, t in data["tanks"].items():
            if isinstance(t, dict):
                out[name] = {**t, "_stage": None}
    return out


def _tank_radii(d: Path, tanks: tuple[str, ...]) -> dict:
    """Nominal tank radius per tank, m: the vehicle file kept with the results."""
    vt = _vehicle_tanks(d)
    out = {}
    for name in tanks:
        r = (vt.get(name) or {}).get("radius_m")
        if isinstance(r, (int, float)) and math.isfinite(r) and r > 0:
            out[name] = float(r)
    return out


def _tank_stages(d: Path, tanks: tuple[str, ...]) -> dict:
    """The stage of each tank of a staged vehicle ({} for a one-stage vehicle)."""
    vt = _vehicle_tanks(d)
    return {n: vt[n]["_stage"] for n in tanks if n in vt and vt[n]["_stage"] is not None}


def tank_radius(results: "CampaignResults", run_id: int, model: str, tank: str) -> float | None:
    """The radius of ``tank`` in one run, m: its flight summary (dispersed radius), else nominal."""
    col = f"{FLIGHT_PREFIX}tank.{tank}.radius_m"
    if col in results.columns:
        rows = results.runs[(results.runs["run_id"] == run_id) & (results.runs["model"] == model)]
        sel = results.with_columns(rows, [col])[col]
        if len(sel) and np.isfinite(float(sel.iloc[0])) and float(sel.iloc[0]) > 0:
            return float(sel.iloc[0])
    return results.tank_radius_m.get(tank)


def any_true(frame: pd.DataFrame, columns: list[str]) -> pd.Series:
    """Row-wise OR of boolean columns (missing values count as False)."""
    if not columns:
        return pd.Series(False, index=frame.index)
    return frame[columns].fillna(False).astype(bool).any(axis=1)

