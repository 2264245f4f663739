"""delta_sim.files: the one atomic file replacement (temporary beside the target, then rename)."""

from __future__ import annotations

import os
import re
from pathlib import Path

import pytest

from delta_sim import files

ROOT = Path(__file__).resolve().parents[1]


def test_write_bytes_replaces_the_file_and_leaves_no_temporary(tmp_path):
    p = tmp_path / "a.json"
    p.write_bytes(b"old")
    files.write_bytes(p, b"new")
    assert p.read_bytes() == b"new"
    assert sorted(f.name for f in tmp_path.iterdir()) == ["a.json"]
    files.write_bytes(tmp_path / "b.bin", memoryview(b"\x00\x01"))  # any bytes-like object
    assert (tmp_path / "b.bin").read_bytes() == b"\x00\x01"


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path):
    p = tmp_path / "runs.parquet"
    p.write_bytes(b"good")
    with pytest.raises(RuntimeError, match="disk full"):
        with files.replacing(p) as tmp:
            tmp.write_bytes(b"half a fi")
            raise RuntimeError("disk full")
    assert p.read_bytes() == b"good"
    assert sorted(f.name for f in tmp_path.iterdir()) == ["runs.parquet"]
    with pytest.raises(TypeError):  # not bytes: nothing written, nothing left
        files.write_bytes(p, "text")
    assert p.read_bytes() == b"good"
    assert sorted(f.name for f in tmp_path.iterdir()) == ["runs.parquet"]


def test_the_temporary_is_a_dot_tmp_file_beside_the_target_unique_per_call(tmp_path):
    seen = []
    for _ in range(2):
        with files.replacing(tmp_path / "manifest.json") as tmp:
            seen.append(tmp)
            tmp.write_text("{}")
    assert seen[0] != seen[1]
    for tmp in seen:
        assert tmp.parent == tmp_path
        # the pattern montecarlo.store's repair removes after a killed process
        assert tmp.match(".*.tmp") and tmp.name.startswith(f".manifest.json.{os.getpid()}.")


def test_a_written_file_has_the_default_permissions_not_owner_only(tmp_path):
    old = os.umask(0o022)
    try:
        files.write_bytes(tmp_path / "part.parquet", b"x")
    finally:
        os.umask(old)
    assert (tmp_path / "part.parquet").stat().st_mode & 0o777 == 0o644


def test_no_other_module_replaces_a_file_by_its_own_rename():
    # one copy of the idea: every atomic write goes through delta_sim.files. The one other
    # os.replace is montecarlo.store's move of a damaged chunk's files aside (a move, not a write).
    calls = {}
    for sub in ("delta_sim", "montecarlo"):
        for f in sorted((ROOT / sub).rglob("*.py")):
            n = len(re.findall(r"\bos\.replace\(", f.read_text(encoding="utf-8")))
            if n:
                calls[f.relative_to(ROOT).as_posix()] = n
    assert calls == {"delta_sim/files.py": 1, "montecarlo/store.py": 1}
    assert "os.replace(src, dst)" in (ROOT / "montecarlo" / "store.py").read_text(encoding="utf-8")
