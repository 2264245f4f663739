"""Campaign results on disk: incremental, atomic, resumable, with provenance.

Layout of an output directory ``DIR``::

    manifest.json        config hash + the chunks completed, as of its last rewrite
    manifest.journal     the chunks completed since: one JSON line each, appended
    campaign.yaml        the campaign file, verbatim
    vehicle.yaml         the vehicle file the campaign flew, verbatim (replay uses it)
    provenance.json      package version, git revision, config hash, versions, start time
    parts/runs-<first>-<last>.parquet             rows of one completed chunk
    histories/model=<model>/part-<first>-<last>.parquet   decimated histories (hive dataset)
    runs.parquet         all rows, sorted by (run_id, model), written when the campaign ends

    .lock                an OS file lock (``fcntl.flock``) held by the campaign writing here
    damaged/             files found damaged by a resume, moved aside (their chunks re-flown)

Every file is written to a temporary name in the same directory, flushed to disk and moved
into place with ``os.replace`` (atomic on POSIX): no file is ever deleted or truncated before
its replacement is complete. A chunk counts as done only once the manifest lists it, with
the size and SHA-256 of each of its files: after the chunk's files are in place, its entry
is appended to ``manifest.journal`` as one line and flushed to disk. The manifest is
``manifest.json`` with the journal's entries applied (:func:`read_manifest`); a final line
without its newline is an append a kill cut short, and its chunk is not done. Rewriting
``manifest.json`` whole after every chunk cost time in proportion to the chunks already
done (a quadratic campaign: ~44 ms a rewrite at 1,250 chunks, 0.34 s at 12,500); it is
rewritten (atomically, and then the journal removed) only when the campaign opens, is
repaired, stops or ends, and on :meth:`ResultStore.close`. A kill between that rewrite and
the removal leaves entries applied twice: the same entry changes nothing, and a chunk the
rewrite had dropped (damaged, or lost with its worker) comes back only to be dropped again by
the next open. Readers take the journal before ``manifest.json``, so that a fold in between
loses nothing. After a kill at any moment, :meth:`ResultStore.open` removes
files the manifest does not list (the chunk that was being written), then checks every
listed file on disk (present, same size and SHA-256; manifests written before checksums
were recorded: a complete parquet read). A chunk with a missing or damaged file is
reported, its files are moved to ``damaged/`` and it is dropped from the manifest, so the
campaign flies it again. Nothing is flown twice and no row is duplicated. Only the main
process writes, and only one campaign at a time per directory (the lock; a second one is
refused with :class:`~delta_sim.errors.InputError`; the lock dies with its process).
"""

from __future__ import annotations

import hashlib
import json
import os
import platform
import subprocess
import sys
from datetime import datetime, timezone
from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from delta_sim import __version__, files
from delta_sim.errors import InputError
from montecarlo.consolidate import dictionary_columns

MANIFEST = "manifest.json"
JOURNAL = "manifest.journal"
RUNS = "runs.parquet"
LOCK = ".lock"
DAMAGED = "damaged"
META_KEY = b"delta_sim.provenance"
CAMPAIGN_KEY = b"delta_sim.campaign_yaml"
VEHICLE_KEY = b"delta_sim.vehicle_yaml"


def atomic_write_table(path: Path, table: pa.Table) -> tuple[int, str]:
    """Write ``table`` to ``path`` (temporary file, fsync, rename); return its size and SHA-256.

    The file is encoded in memory first and the digest taken of those bytes, the ones written
    (reading the file back for it cost ~0.5 ms a part; a campaign chunk writes three)."""
    sink = pa.BufferOutputStream()
    pq.write_table(table, sink, use_dictionary=dictionary_columns(table.schema))
    data = sink.getvalue()
    files.write_bytes(path, data)
    return data.size, hashlib.sha256(data).hexdigest()


def _fsync_directory(path: Path) -> None:
    """Flush a directory's entries (a rename in it) to disk, where the OS allows it."""
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:  # pragma: no cover - e.g. Windows, where directories cannot be opened
        return
    try:
        os.fsync(fd)
    except OSError:  # pragma: no cover - file systems that refuse a directory fsync
        pass
    finally:
        os.close(fd)


def file_digest(path: Path) -> tuple[int, str]:
    """Size in bytes and SHA-256 (hex) of a file."""
    h = hashlib.sha256()
    size = 0
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
            size += len(block)
    return size, h.hexdigest()


class DirectoryLock:
    """An exclusive OS lock on ``DIR/.lock`` (``fcntl.flock``), held while a campaign writes
    ``DIR``. The kernel releases it when the holding process dies, however it dies, so a
    killed campaign never leaves a stale lock. The file holds the holder's pid (for the
    refusal message only). The descriptor is not inherited by worker processes (PEP 446)."""

    def __init__(self, root: Path, flag: str = "out_dir"):
        self.path = Path(root) / LOCK
        self.fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            if not _try_lock(self.fd):
                holder = os.pread(self.fd, 32, 0).decode(errors="replace").strip() or "?"
                raise InputError(
                    flag,
                    f"{root} is being written by another campaign (process {holder}): wait for it to "
                    "end, or choose another directory",
                )
            os.ftruncate(self.fd, 0)
            os.pwrite(self.fd, f"{os.getpid()}\n".encode(), 0)
        except BaseException:
            os.close(self.fd)
            self.fd = None
            raise

    def release(self) -> None:
        if self.fd is not None:
            os.close(self.fd)  # closing the descriptor releases the lock
            self.fd = None


def _try_lock(fd: int) -> bool:
    if sys.platform == "win32":  # pragma: no cover - POSIX is the supported platform
        import msvcrt

        try:
            msvcrt.locking(fd, msvcrt.LK_NBLCK, 1)
            return True
        except OSError:
            return False
    import fcntl

    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        return True
    except BlockingIOError:
        return False


#: the revision git gave this process (empty until it gave one)
_REVISION: list[str] = []


def git_revision() -> str:
    """``git rev-parse HEAD`` of the source tree (``+dirty`` if modified), or "unknown".

    Asked of git once per process (until it answers): the tree as the first campaign opened,
    so that an edit or a commit while a campaign runs does not give its ``runs.parquet`` a
    revision other than its ``provenance.json`` (and the second pair of git processes cost
    ~5 ms a campaign)."""
    if _REVISION:
        return _REVISION[0]
    rev = _ask_git()
    if rev != "unknown":
        _REVISION.append(rev)
    return rev


def _ask_git() -> str:
    here = Path(__file__).resolve().parent
    try:
        rev = subprocess.run(["git", "rev-parse", "HEAD"], cwd=here, capture_output=True, text=True, timeout=10)
        if rev.returncode != 0:
            return "unknown"
        st = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=here,
                            capture_output=True, text=True, timeout=10)
        return rev.stdout.strip() + ("+dirty" if st.stdout.strip() else "")
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def provenance(campaign) -> dict:
    """What produced the results (deterministic: no time or host, so files compare equal)."""
    import numpy

    return {
        "package": "delta-sim",
        "version": __version__,
        "git_revision": git_revision(),
        "config_hash": campaign.config_hash,
        "campaign": campaign.spec.name,
        "seed": campaign.spec.seed,
        "draws": campaign.spec.draws,
        "models": list(campaign.models),
        "python": platform.python_version(),
        "numpy": numpy.__version__,
        "pyarrow": pa.__version__,
    }


def chunk_name(run_ids: list[int]) -> str:
    return f"{min(run_ids):06d}-{max(run_ids):06d}"


class ResultStore:
    """One campaign's output directory (see the module docstring)."""

    def __init__(self, root: Path, manifest: dict, lock: DirectoryLock | None = None):
        self.root = Path(root)
        self.manifest = manifest
        self.lock = lock
        #: one line per chunk found damaged on resume (and flown again)
        self.repaired: list[str] = []
        self._journaled = 0  # chunks appended to the journal since manifest.json was written

    # ------------------------------------------------------------------ opening
    @classmethod
    def open(cls, root: str | os.PathLike, campaign, *, resume: bool, flag: str = "out_dir") -> "ResultStore":
        """Create ``root`` for ``campaign`` or, with ``resume``, continue the campaign there.

        Refuses (:class:`InputError`) a directory holding another campaign, any campaign
        without ``resume``, and a directory another campaign is writing (its lock is held).
        On ``resume``, damaged or missing chunk files are reported in :attr:`repaired` and
        their chunks are flown again. Call :meth:`close` (releases the lock) at the end.
        """
        root = Path(root)
        mpath = root / MANIFEST
        if root.exists() and not root.is_dir():
            raise InputError(flag, f"{root} exists and is not a directory")
        if mpath.exists() and not resume:
            raise InputError(flag, f"{root} already holds a campaign: resume it (resume=True; delta-sim campaign --resume) or choose another directory")
        if not mpath.exists() and not resume and _foreign_files(root):
            raise InputError(flag, f"{root} is not empty: choose a new or empty directory")
        root.mkdir(parents=True, exist_ok=True)
        lock = DirectoryLock(root, flag)
        try:
            if mpath.exists():  # looked at again under the lock
                if not resume:
                    raise InputError(flag, f"{root} already holds a campaign: resume it (resume=True; delta-sim campaign --resume) or choose another directory")
                manifest = read_manifest(root, flag)
                if manifest.get("config_hash") != campaign.config_hash:
                    raise InputError(
                        "resume",
                        f"{root} holds results of a different campaign configuration (config hash "
                        f"{manifest.get('config_hash', '?')[:12]} there, {campaign.config_hash[:12]} now): "
                        "resume with the same campaign and vehicle files, or use another output directory",
                    )
                store = cls(root, manifest, lock)
                for name in [n for n, c in manifest["chunks"].items() if c.get("lost")]:
                    # rows recorded as failed because the chunk kept killing its worker: try again
                    store.repaired.append(f"chunk {name} lost its worker before ({manifest['chunks'][name]['lost']}); flying it again")
                    del manifest["chunks"][name]
                store._remove_orphans()
                store._check_chunks()
                store._save_manifest()  # the journal folded in
                store._write_campaign_files(campaign)
                return store
            if not resume and _foreign_files(root):
                raise InputError(flag, f"{root} is not empty: choose a new or empty directory")
            manifest = {"format": 1, "config_hash": campaign.config_hash, "chunks": {}}
            store = cls(root, manifest, lock)
            store._save_manifest()
            store._write_campaign_files(campaign)
            return store
        except BaseException:
            lock.release()
            raise

    def close(self) -> None:
        """Fold the journal into ``manifest.json`` and release the directory lock (the store
        may not be written afterwards). Should that rewrite fail (a full disk), the journal
        keeps every chunk and the next read applies it."""
        if self.lock is not None:
            try:
                if self._journaled:
                    self._save_manifest()
            except OSError:
                pass
            finally:
                self.lock.release()
                self.lock = None

    def _write_campaign_files(self, campaign) -> None:
        files.write_bytes(self.root / "campaign.yaml", campaign.text.encode())
        files.write_bytes(self.root / "vehicle.yaml", campaign.vehicle_text.encode())
        prov = dict(provenance(campaign), started_utc=datetime.now(timezone.utc).isoformat(timespec="seconds"))
        files.write_bytes(self.root / "provenance.json", json.dumps(prov, indent=2).encode())

    def _save_manifest(self) -> None:
        """Rewrite ``manifest.json`` whole (atomically), then drop the journal it now holds
        (the directory flushed in between: the new name is on disk before the journal goes)."""
        files.write_bytes(self.root / MANIFEST, json.dumps(self.manifest, indent=1).encode())
        journal = self.root / JOURNAL
        if journal.exists():
            _fsync_directory(self.root)
            journal.unlink()
        self._journaled = 0

    def _append_chunk(self, name: str) -> None:
        """Record chunk ``name`` (already in :attr:`manifest`) as one journal line, on disk
        before this returns."""
        line = json.dumps({"chunk": name, "entry": self.manifest["chunks"][name]}, separators=(",", ":"))
        with open(self.root / JOURNAL, "ab") as f:
            f.write(line.encode() + b"\n")
            f.flush()
            os.fsync(f.fileno())
        self._journaled += 1

    def _listed_files(self) -> set[Path]:
        listed = set()
        for c in self.manifest["chunks"].values():
            listed.update(self.root / f for f in c["files"])
        return listed

    def _remove_orphans(self) -> None:
        """Delete part files and temporaries the manifest does not list (a killed chunk)."""
        listed = self._listed_files()
        for sub in ("parts", "histories"):
            d = self.root / sub
            if not d.exists():
                continue
            for f in sorted(d.rglob("*")):
                if f.is_file() and f not in listed:
                    f.unlink()
        for f in self.root.glob(".*.tmp"):
            f.unlink()
        # runs.parquet stays: consolidate() replaces it atomically once every chunk is stored

    def _file_problem(self, rel: str, chunk: dict) -> str | None:
        """Why the stored file ``rel`` of ``chunk`` cannot be trusted, or None if it is intact."""
        path = self.root / rel
        if not path.is_file():
            return "missing"
        want = chunk.get("sha256", {}).get(rel)
        if want is not None:
            size, digest = file_digest(path)
            if size != chunk["bytes"][rel]:
                return f"{size} bytes where {chunk['bytes'][rel]} were written"
            return None if digest == want else "its content changed (SHA-256 differs)"
        try:  # a manifest without checksums: the file must at least read as parquet
            pq.read_table(path)
        except Exception as exc:  # noqa: BLE001 - any failure to read is damage
            return f"unreadable ({type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''})"
        return None

    def _check_chunks(self) -> None:
        """Check every listed file on disk; move the files of a chunk with a damaged or missing
        one to ``damaged/`` and drop the chunk from the manifest (it is flown again)."""
        bad = {}
        for name, chunk in self.manifest["chunks"].items():
            problems = [(f, p) for f in chunk["files"] if (p := self._file_problem(f, chunk)) is not None]
            if problems:
                bad[name] = problems
        for name, problems in bad.items():
            chunk = self.manifest["chunks"][name]
            for f in chunk["files"]:
                src = self.root / f
                if src.is_file():
                    dst = self.root / DAMAGED / f
                    dst.parent.mkdir(parents=True, exist_ok=True)
                    k = 0
                    while dst.exists():
                        k += 1
                        dst = (self.root / DAMAGED / f).with_name(f"{Path(f).name}.{k}")
                    os.replace(src, dst)
            what = "; ".join(f"{f} {p}" for f, p in problems)
            runs = chunk["run_ids"]
            self.repaired.append(
                f"damaged chunk {name} (runs {runs[0]}-{runs[-1]}): {what}; its files were moved to "
                f"{DAMAGED}/ and its {len(runs)} runs are flown again"
            )
        if bad:
            for name in bad:
                del self.manifest["chunks"][name]
            self._save_manifest()

    # ------------------------------------------------------------------ progress
    def done_run_ids(self) -> set[int]:
        out: set[int] = set()
        for c in self.manifest["chunks"].values():
            out.update(c["run_ids"])
        return out

    def flag_count(self) -> int:
        return sum(c.get("flagged", 0) for c in self.manifest["chunks"].values())

    def write_chunk(self, result, flagged: int) -> None:
        """Store one completed chunk: its parts first, then the manifest entry."""
        if not isinstance(result.rows, pa.Table):
            raise TypeError(f"write_chunk: the chunk's rows must be a pyarrow Table (montecarlo.runner.tabulate), "
                            f"got {type(result.rows).__name__}")
        name = chunk_name(result.run_ids)
        stored = []
        sizes, digests = {}, {}

        def put(path: Path, table: pa.Table) -> None:
            rel = str(path.relative_to(self.root))
            sizes[rel], digests[rel] = atomic_write_table(path, table)
            stored.append(rel)

        for model, table in sorted(result.histories.items()):
            d = self.root / "histories" / f"model={model}"
            d.mkdir(parents=True, exist_ok=True)
            put(d / f"part-{name}.parquet", table)
        parts = self.root / "parts"
        parts.mkdir(exist_ok=True)
        put(parts / f"runs-{name}.parquet", result.rows)
        self.manifest["chunks"][name] = {
            "run_ids": sorted(int(r) for r in result.run_ids),
            "files": stored,
            "bytes": sizes,
            "sha256": digests,
            "flagged": int(flagged),
            "flight_s": round(result.flight_s, 6),
            "total_s": round(result.total_s, 6),
            "timings": {k: round(v, 6) for k, v in result.timings.items()},
        }
        if getattr(result, "lost", ""):
            self.manifest["chunks"][name]["lost"] = result.lost  # failed rows: flown again on resume
        self._append_chunk(name)

    # ------------------------------------------------------------------ the end
    def consolidate(self, campaign) -> None:
        """Write ``runs.parquet``: every chunk's rows sorted by (run_id, model), provenance in
        the schema metadata, streamed part by part (:mod:`montecarlo.consolidate`). Column
        order: fixed columns, then ``flight.*`` sorted."""
        from montecarlo.consolidate import write_runs
        from montecarlo.runner import row_columns

        if self._journaled:
            self._save_manifest()  # manifest.json complete before runs.parquet is
        parts = [self.root / f for c in self.manifest["chunks"].values() for f in c["files"] if f.startswith("parts/")]
        meta = {META_KEY: json.dumps(provenance(campaign), sort_keys=True).encode(),
                CAMPAIGN_KEY: campaign.text.encode(), VEHICLE_KEY: campaign.vehicle_text.encode()}
        write_runs(parts, self.root / RUNS, row_columns(campaign), meta)


def _foreign_files(root: Path) -> bool:
    """Whether ``root`` holds anything but a lock file (not a new or empty directory)."""
    return root.is_dir() and any(p.name != LOCK for p in root.iterdir())


def read_manifest(root: str | os.PathLike, flag: str = "DIR") -> dict:
    """The manifest of a campaign directory: ``manifest.json`` with the chunks of
    ``manifest.journal`` applied (module docstring); InputError naming ``flag`` when either
    is damaged."""
    journal, manifest = read_manifest_files(root)
    if isinstance(journal, ValueError):
        raise InputError(flag, f"{journal}: restore it or start the campaign in a new directory") from None
    p = Path(root) / MANIFEST
    if isinstance(manifest, Exception):
        raise InputError(flag, f"{p} is damaged or unreadable ({type(manifest).__name__}): "
                               "restore it or start the campaign in a new directory") from None
    if not (isinstance(manifest, dict) and isinstance(manifest.get("chunks"), dict)):
        raise InputError(flag, f"{p} is damaged: not a campaign manifest (no 'chunks' mapping)")
    manifest["chunks"].update(journal)
    return manifest


def read_manifest_files(root: str | os.PathLike) -> tuple[dict | ValueError, object]:
    """``(journal, manifest)``: the chunk entries of ``manifest.journal``, then the content of
    ``manifest.json``, read in that order. Should the campaign fold the journal into
    manifest.json in between, the manifest.json read second holds its chunks (read the other
    way round, they would be lost). Each is what was read or the exception that reading it
    raised (the journal's ValueError; manifest.json's OSError, ValueError or RecursionError;
    a manifest.json that is neither a file nor a directory is not opened: an OSError), so that :func:`read_manifest` can refuse damage and the report
    (:func:`montecarlo.report.load.load_results`) can read around it with one ordering."""
    try:
        journal = journal_entries(root)
    except ValueError as exc:
        journal = exc
    p = Path(root) / MANIFEST
    try:
        if p.exists() and not (p.is_file() or p.is_dir()):
            # a FIFO or a device: reading it would block or never end (a directory fails at once)
            raise OSError(f"not a regular file: {p}")
        manifest = json.loads(p.read_text())
    except (OSError, ValueError, RecursionError) as exc:  # UnicodeDecodeError is a ValueError
        manifest = exc
    return journal, manifest


def journal_entries(root: str | os.PathLike) -> dict:
    """The chunk entries of ``manifest.journal`` (none when there is no journal), in order.

    Each complete line (ending in a newline) is one chunk; a last line without its newline
    is an append that a kill cut short: its chunk is not done, and it is left out. Raises
    ValueError naming the file and line when a complete line is not a chunk entry."""
    p = Path(root) / JOURNAL
    try:
        data = p.read_bytes()
    except FileNotFoundError:
        return {}
    except OSError as exc:
        raise ValueError(f"{p} is unreadable ({type(exc).__name__})") from None
    out = {}
    for i, line in enumerate(data.split(b"\n")[:-1]):
        try:
            rec = json.loads(line)
            name, entry = rec["chunk"], rec["entry"]
            if not (isinstance(name, str) and _is_chunk_entry(entry)):
                raise TypeError
        except (ValueError, TypeError, KeyError, RecursionError):
            raise ValueError(f"{p} is damaged at line {i + 1}") from None
        out[name] = entry
    return out


def _is_chunk_entry(entry) -> bool:
    """Whether ``entry`` has the fields a chunk's manifest entry is read by: its run ids, its
    files, and a size for every file it has a checksum of."""
    if not (isinstance(entry, dict) and isinstance(entry.get("run_ids"), list) and entry["run_ids"]
            and all(isinstance(r, int) for r in entry["run_ids"])
            and isinstance(entry.get("files"), list) and entry["files"]
            and all(isinstance(f, str) for f in entry["files"])):
        return False
    sha = entry.get("sha256", {})
    return isinstance(sha, dict) and all(isinstance(entry.get("bytes"), dict) and f in entry["bytes"] for f in sha)


def read_runs(root: str | os.PathLike, columns: list[str] | None = None, flag: str = "DIR",
              run_id: int | None = None) -> pd.DataFrame:
    """The consolidated results table of a campaign directory (optionally some columns, or
    the rows of one ``run_id`` only: read with a filter, row group by row group);
    InputError naming ``flag`` when it is missing or damaged."""
    p = Path(root) / RUNS
    if not p.exists():
        raise InputError(str(root), f"no {RUNS}: not a finished campaign directory (finish it with delta-sim campaign --resume)")
    try:
        if run_id is not None:
            return pd.read_parquet(p, columns=columns, filters=[("run_id", "==", int(run_id))])
        return pd.read_parquet(p, columns=columns)
    except Exception as exc:  # noqa: BLE001 - pyarrow raises several kinds for a damaged file
        raise InputError(flag, f"{p} is damaged or not a parquet file ({type(exc).__name__}): "
                               "delta-sim campaign --resume rewrites it from parts/") from None


def read_provenance(root: str | os.PathLike) -> dict:
    meta = pq.read_schema(Path(root) / RUNS).metadata
    return json.loads(meta[META_KEY])


def read_histories(root: str | os.PathLike, run_id: int | None = None) -> pd.DataFrame:
    """Stored histories (column ``model`` from the partition), optionally of one run."""
    d = Path(root) / "histories"
    if not d.exists():
        return pd.DataFrame()
    filters = [("run_id", "=", int(run_id))] if run_id is not None else None
    t = pq.read_table(d, filters=filters, partitioning="hive")
    return t.to_pandas()
