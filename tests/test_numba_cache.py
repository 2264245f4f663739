"""The numba cache guard drops compiled caches exactly when compiled-package sources change,
touches nothing but this package's own cache files, and follows NUMBA_CACHE_DIR; importing
delta_sim patches nothing of numba's."""

import os
import subprocess
import sys
import textwrap
from pathlib import Path

from delta_sim._numba_cache import STAMP, cache_dir, drop_stale_caches

ROOT = Path(__file__).resolve().parents[1]


def _fake_package(tmp_path):
    pkg = tmp_path / "pkg"
    for sub in ("slosh", "dynamics"):
        (pkg / sub).mkdir(parents=True)
    (pkg / "slosh" / "models.py").write_text("A = 1\n")
    (pkg / "dynamics" / "propagate.py").write_text("B = 1\n")
    return pkg


def test_caches_dropped_only_after_a_source_edit(tmp_path):
    pkg = _fake_package(tmp_path)
    cache = pkg / "dynamics" / "__pycache__" / "propagate.propagate-1.py311.nbi"
    cache.parent.mkdir(parents=True)
    cache.write_bytes(b"old")
    assert drop_stale_caches(pkg, cache_root="") is True  # no stamp yet: start clean
    assert not cache.exists()
    cache.write_bytes(b"fresh")
    assert drop_stale_caches(pkg, cache_root="") is False  # nothing changed: keep the cache
    assert cache.exists()
    (pkg / "slosh" / "models.py").write_text("A = 2\n")  # a kernel module another module inlines
    assert drop_stale_caches(pkg, cache_root="") is True
    assert not cache.exists()
    cache.write_bytes(b"fresh")
    assert drop_stale_caches(pkg, cache_root="") is False and cache.exists()
    (pkg / "kernel_interface.py").write_text("P_MASS = 3\n")  # the records' indices the kernels freeze
    assert drop_stale_caches(pkg, cache_root="") is True and not cache.exists()
    cache.write_bytes(b"fresh")
    assert drop_stale_caches(pkg, cache_root="") is False and cache.exists()
    (pkg / "cli.py").write_text("x = 1\n")  # outside the compiled packages: no effect
    cache.write_bytes(b"fresh")
    assert drop_stale_caches(pkg, cache_root="") is False and cache.exists()


def test_only_the_packages_own_cache_files_are_touched(tmp_path):
    pkg = _fake_package(tmp_path)
    pyc = pkg / "dynamics" / "__pycache__"
    pyc.mkdir()
    ours = pyc / "propagate.propagate-1.py311.nbi"
    foreign = [pyc / "other_module.f-3.py311.nbi", pyc / "propagate.cpython-311.pyc",
               pyc / "notes.txt"]
    for f in [ours] + foreign:
        f.write_bytes(b"x")
    assert drop_stale_caches(pkg, cache_root="") is True
    assert not ours.exists() and all(f.exists() for f in foreign)
    assert sorted(p.name for p in pyc.iterdir()) == sorted([f.name for f in foreign] + [STAMP])


def test_a_test_directorys_caches_follow_the_package_sources(tmp_path, monkeypatch):
    """drop_stale_caches_of (tests/conftest.py): a directory outside the package whose compiled
    helpers call the package's kernels (the suite's reference loops) loses its own modules'
    caches when the package's compiled sources change, and keeps them otherwise; found when a
    reference loop of tests/test_integrate.py, cached against the old slosh kernels, failed
    its bit-for-bit comparison after an edit of delta_sim/slosh/models.py."""
    import delta_sim._numba_cache as nc

    pkg = _fake_package(tmp_path)
    monkeypatch.setattr(nc, "_PKG", pkg)
    tests = tmp_path / "tests"
    tests.mkdir()
    (tests / "test_loop.py").write_text("x = 1\n")
    cache = tests / "__pycache__" / "test_loop._ref-10.py311.nbi"
    other = tests / "__pycache__" / "elsewhere._ref-10.py311.nbi"
    cache.parent.mkdir()
    for f in (cache, other):
        f.write_bytes(b"x")
    assert nc.drop_stale_caches_of(tests, cache_root="") is True  # no stamp yet
    assert not cache.exists() and other.exists()
    cache.write_bytes(b"fresh")
    assert nc.drop_stale_caches_of(tests, cache_root="") is False and cache.exists()
    (pkg / "slosh" / "models.py").write_text("A = 3\n")  # the package's kernels changed
    assert nc.drop_stale_caches_of(tests, cache_root="") is True and not cache.exists()


def test_numba_cache_dir_is_honoured(tmp_path):
    pkg = _fake_package(tmp_path)
    root = tmp_path / "numba_cache"
    in_tree = pkg / "slosh" / "__pycache__" / "models.f-1.py311.nbi"
    in_tree.parent.mkdir()
    in_tree.write_bytes(b"not numba's cache when NUMBA_CACHE_DIR is set")
    ours = cache_dir(pkg / "slosh", str(root)) / "models.f-1.py311.nbi"
    other_pkg = root / "site-packages_0123" / "models.f-1.py311.nbi"  # another package's cache
    for f in (ours, other_pkg):
        f.parent.mkdir(parents=True)
        f.write_bytes(b"x")
    assert drop_stale_caches(pkg, cache_root=str(root)) is True
    assert not ours.exists() and other_pkg.exists() and in_tree.exists()
    assert (cache_dir(pkg / "slosh", str(root)) / STAMP).is_file()
    assert not (pkg / "slosh" / "__pycache__" / STAMP).exists()


_WHERE_NUMBA_WRITES = textwrap.dedent("""
    import sys
    from pathlib import Path
    sys.path.insert(0, sys.argv[1])
    import cachedmod
    cachedmod.f(1.0)
    from delta_sim._numba_cache import cache_dir, numba_cache_root
    where = cache_dir(Path(sys.argv[1]), numba_cache_root())
    print(sorted(p.name.split(".")[0] for p in where.glob("*.nbi")))
""")


def test_cache_dir_is_where_numba_writes(tmp_path):
    src = tmp_path / "src"
    src.mkdir()
    (src / "cachedmod.py").write_text("import numba\n\n@numba.njit(cache=True)\ndef f(x):\n    return 2 * x\n")
    root = tmp_path / "numba_cache"
    env = dict(os.environ, NUMBA_CACHE_DIR=str(root))
    out = subprocess.run([sys.executable, "-c", _WHERE_NUMBA_WRITES, str(src)], env=env,
                         cwd=ROOT, check=True, capture_output=True, text=True)
    assert out.stdout.split() == ["['cachedmod']"]
    assert not (src / "__pycache__").exists() or not list((src / "__pycache__").glob("*.nbi"))


_UNPATCHED = textwrap.dedent("""
    import inspect, sys
    import numba, numba.core.types.functions, numba.core.typing.templates, numba.core.dispatcher
    import numba.core.caching, numba.core.compiler, numba.core.typing.context

    def snapshot():
        out = {}
        for name, mod in list(sys.modules.items()):
            if not name.startswith("numba") or mod is None:
                continue
            for cname, cls in list(vars(mod).items()):
                if inspect.isclass(cls) and cls.__module__ == name:
                    # (__slotnames__: copyreg's memo, written when numba pickles a cache entry)
                    out[(name, cname)] = {k: id(v) for k, v in vars(cls).items() if k != "__slotnames__"}
        return out

    def changed(before):
        after = snapshot()
        return sorted(f"{m}.{c}" for (m, c), attrs in before.items() if after.get((m, c)) != attrs)

    before = snapshot()
    import delta_sim, delta_sim.sim, delta_sim.cli, montecarlo  # noqa: F401
    from delta_sim.slosh import models
    models.model_stiffness(models.BAUER, 4.0, 9.8)  # a kernel compiled (or loaded)
    found = changed(before)
    # the check sees a patch like the operator-typing memo delta_sim once installed
    F = numba.core.types.functions.BaseFunction
    original = F.get_call_type
    F.get_call_type = lambda self, context, args, kws: original(self, context, args, kws)
    seen = changed(before)
    F.get_call_type = original
    print(len(before), seen == ["numba.core.types.functions.BaseFunction"], found)
""")


def test_importing_delta_sim_leaves_numba_unpatched(tmp_path):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    out = subprocess.run([sys.executable, "-c", _UNPATCHED], env=env, cwd=ROOT, check=True,
                         capture_output=True, text=True)
    n, detects, changed = out.stdout.split(" ", 2)
    assert int(n) > 200  # numba's typing, dispatch and caching classes were all looked at
    assert detects == "True"
    assert changed.strip() == "[]"


_THROUGH_A_LINK = textwrap.dedent("""
    import sys
    from pathlib import Path
    sys.path.insert(0, sys.argv[1])
    import delta_sim._jit  # noqa: F401  (runs the cache guard)
    import delta_sim._numba_cache as nc
    from delta_sim.slosh import models
    models.model_stiffness(models.BAUER, 4.0, 9.8)  # numba writes this module's cache
    print(Path(nc.__file__).parent == Path(sys.argv[1]) / "delta_sim")
    print(sorted(str(p.relative_to(nc.numba_cache_root())) for p in Path(nc.numba_cache_root()).glob("slosh_*/*")
                 if p.name == nc.STAMP or p.name.startswith("models.model_stiffness")) != [])
    here = nc.cache_dir(Path(sys.argv[1]) / "delta_sim" / "slosh", nc.numba_cache_root())
    print((here / nc.STAMP).is_file(), any(here.glob("models.model_stiffness*.nbi")))
""")


def test_the_guard_stamps_the_directory_numba_uses_through_a_symlinked_checkout(tmp_path):
    """A checkout reached through a symbolic link, with NUMBA_CACHE_DIR: numba names the cache
    directory after the link's path (abspath), so the guard must too (it resolved the link,
    and so watched a directory numba never used)."""
    site = tmp_path / "site"
    site.mkdir()
    (site / "delta_sim").symlink_to(ROOT / "delta_sim", target_is_directory=True)
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"), PYTHONDONTWRITEBYTECODE="1")
    out = subprocess.run([sys.executable, "-c", _THROUGH_A_LINK, str(site)], env=env, cwd=tmp_path,
                         check=True, capture_output=True, text=True)
    assert out.stdout.split() == ["True", "True", "True", "True"], out.stdout + out.stderr
