"""Atomic file replacement: the one way the package and its campaigns write a file that a
reader, or a process killed halfway, may only ever see whole.

:func:`replacing` hands out a temporary name in the target's folder and, when the block ends
normally, renames it over the target (:func:`os.replace`: atomic on POSIX, and on Windows
within one volume); when the block raises, it removes the temporary and leaves the target as
it was. So a file is never half-written under its name, and a good file is never removed
before its replacement is complete (DEVELOPERS.md, "Bad input and faults"). The temporary
is flushed to disk (``fsync``) before the rename, so that after a power loss the name holds
the old file or the whole new one.

The temporary's name, ``.<name>.<pid>.<12 hex digits>.tmp``, is unique per process and call:
two processes writing one target at once (two campaign workers storing the same tank table)
never write into each other's temporary. It starts with a dot and ends in ``.tmp``: the
campaign store's repair removes such files after a killed process
(``ResultStore._remove_orphans``). Files get the process's default permissions (its umask),
not ``tempfile.mkstemp``'s owner-only 0600.

Used by :mod:`delta_sim.disk_cache` (cache entries), :mod:`delta_sim._numba_cache` (its
stamp), :mod:`delta_sim.export` (a flight's parquet), :mod:`montecarlo.store` (a campaign's
parts, manifest, provenance) and :mod:`montecarlo.consolidate` (``runs.parquet``). Standard
library only: the bottom layer of the package (.importlinter).
"""

from __future__ import annotations

import os
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

__all__ = ["replacing", "write_bytes"]


@contextmanager
def replacing(path) -> Iterator[Path]:
    """``with replacing(path) as tmp:`` write the new file to ``tmp`` (not yet created) and
    close it; on normal exit ``tmp`` is flushed to disk and renamed over ``path``, on an
    exception it is removed and the exception propagates (``path`` untouched). The folder
    must exist."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{os.urandom(6).hex()}.tmp")
    try:
        yield tmp
        fd = os.open(tmp, os.O_RDWR)  # (Windows flushes only a handle open for writing)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def write_bytes(path, data) -> None:
    """Replace ``path`` with ``data`` (bytes-like) atomically and durably (:func:`replacing`).
    Raises OSError when it cannot (no file is then left behind)."""
    with replacing(path) as tmp:
        with open(tmp, "xb") as f:
            f.write(data)
