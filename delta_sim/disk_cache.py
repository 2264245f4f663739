"""The package's on-disk store of computed results: where it lives, and how an entry is read
and written (the one copy of these, used by :mod:`delta_sim.design_cache` for designed
autopilots and by :mod:`delta_sim.vehicle.tank_tables` for shaped-tank modal tables).

Location: ``$DELTA_SIM_CACHE_DIR`` if set (``off`` disables the store), else
``$XDG_CACHE_HOME/delta-sim`` or ``~/.cache/delta-sim``; each kind of entry has its own
folder (``autopilot/``, ``tank_tables/``), one JSON file per key.

An entry is ``{"format": FORMAT, "key": k, "value": ...}``. JSON writes a float with
``repr``, which reads back to the same double, so a stored array comes back bit for bit.
Writes are atomic (:func:`delta_sim.files.write_bytes`: a temporary file in the same
folder, flushed and fsync'ed, then :func:`os.replace`), so a killed process never leaves a
half-written entry under a key and never removes a good entry before its replacement is
complete. An entry that cannot be read, is not valid JSON or does not echo its key and
format is ignored (the caller recomputes and overwrites it): a damaged file is never an
error. A store that cannot be written (read-only home, a file where a folder should be) is
silently skipped.

Standard library only: the bottom layer of the package (.importlinter).
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Optional

from delta_sim import files

#: the entry format; bump when the stored layout changes
FORMAT = 1


def cache_dir() -> Optional[Path]:
    """The store's root folder, or None when ``DELTA_SIM_CACHE_DIR=off``."""
    env = os.environ.get("DELTA_SIM_CACHE_DIR")
    if env is not None and env.strip():
        return None if env.strip().lower() == "off" else Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "delta-sim"


def entry_path(kind: str, k: str) -> Optional[Path]:
    """The file of entry ``k`` of ``kind`` in the user's store (None: the store is off)."""
    root = cache_dir()
    return None if root is None else root / kind / f"{k}.json"


def read_entry(path: Optional[Path], k: str):
    """The value of the entry file ``path`` if it holds key ``k`` in this :data:`FORMAT`,
    else None (no file, unreadable, not JSON, another key or format)."""
    if path is None:
        return None
    try:
        entry = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError, UnicodeDecodeError):
        return None
    if not isinstance(entry, dict) or entry.get("key") != k or entry.get("format") != FORMAT or "value" not in entry:
        return None
    return entry["value"]


def write_entry(path: Path, k: str, value) -> bool:
    """Write ``value`` (JSON-able) as the entry ``k`` to ``path`` atomically (module
    docstring); False when it could not be written (nothing is left behind then)."""
    try:
        data = json.dumps({"format": FORMAT, "key": k, "value": value}, allow_nan=True).encode("utf-8")
        path.parent.mkdir(parents=True, exist_ok=True)
        files.write_bytes(path, data)
        return True
    except (OSError, TypeError, ValueError):  # unwritable, or a value JSON cannot hold
        return False


def load(kind: str, k: str):
    """The value stored under ``k`` in the user's store, or None (no store, no entry, or a
    damaged entry)."""
    return read_entry(entry_path(kind, k), k)


def store(kind: str, k: str, value) -> bool:
    """Write ``value`` under ``k`` in the user's store atomically; False when it could not."""
    p = entry_path(kind, k)
    return False if p is None else write_entry(p, k, value)
