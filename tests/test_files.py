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


def test_the_temporary_is_flushed_to_disk_before_the_rename(tmp_path, monkeypatch):
    # what makes runs.parquet and a flight's export durable too (a streaming writer fills them)
    events = []
    fsync, replace = os.fsync, os.replace
    monkeypatch.setattr(os, "fsync", lambda fd: (events.append(("fsync", os.fstat(fd).st_size)), fsync(fd)))
    monkeypatch.setattr(os, "replace", lambda a, b: (events.append(("replace", Path(b).name)), replace(a, b)))
    with files.replacing(tmp_path / "runs.parquet") as tmp:
        with open(tmp, "wb") as f:
            f.write(b"12345")
    files.write_bytes(tmp_path / "manifest.json", b"{}")
    assert events == [("fsync", 5), ("replace", "runs.parquet"), ("fsync", 2), ("replace", "manifest.json")]
    with pytest.raises(FileNotFoundError):  # a block that wrote nothing replaces nothing
        with files.replacing(tmp_path / "runs.parquet"):
            pass
    assert (tmp_path / "runs.parquet").read_bytes() == b"12345"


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
            n = len(re.findall(r"\bos\.(?:replace|rename)\(", f.read_text(encoding="utf-8")))
            if n:
                calls[f.relative_to(ROOT).as_posix()] = n
    assert calls == {"delta_sim/files.py": 1, "montecarlo/store.py": 1}
    assert "os.replace(src, dst)" in (ROOT / "montecarlo" / "store.py").read_text(encoding="utf-8")


@pytest.mark.parametrize("module", ["files.py", "disk_cache.py"])
def test_the_stdlib_only_bottom_modules_import_only_the_standard_library(module):
    # the layer contract (.importlinter) sees only the package's own modules: this checks the rest
    import ast
    import sys

    tree = ast.parse((ROOT / "delta_sim" / module).read_text(encoding="utf-8"))
    names = {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    names |= {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.level == 0}
    top = {n.split(".")[0] for n in names}
    assert top <= set(sys.stdlib_module_names) | {"__future__", "delta_sim"}, top
    if module == "files.py":
        assert "delta_sim" not in top
