"""Keep numba's on-disk caches of this package consistent with the sources of the compiled core.

numba's ``cache=True`` keys a function's cache on its own file only. A compiled function
that calls kernels of another module (``propagate`` -> ``vehicle_rhs`` -> ``slosh.models``,
``excitation`` -> ``slosh.models``) or reads its module-level constants keeps running the old
code after that other file is edited; we met this as stale results and once as a heap
corruption. So, once per interpreter (when :mod:`delta_sim._jit` is first imported, i.e.
before the first kernel is defined), we hash the sources of every package that holds compiled
code and, when the hash differs from the one stored beside a package's caches, delete that
package's compiled caches (they are rebuilt on first use).

What is touched, and only that: for each compiled sub-package, the directory numba caches its
modules in (:func:`cache_dir`, the way numba's own locators choose it: ``NUMBA_CACHE_DIR``
when set, else the ``__pycache__`` beside the sources), and in it only the ``*.nbi`` /
``*.nbc`` files named after the sub-package's own modules, plus the stamp file
:data:`STAMP` there. A read-only or missing cache directory is left alone (numba then caches
elsewhere or not at all; an unchanged installed package matches its stamps after the first
run and pays one hash of about 0.5 MB of source per process).
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

from delta_sim import files

#: Sub-packages whose modules are, or are inlined into, numba-compiled code.
COMPILED_PACKAGES = ("slosh", "environment", "vehicle", "dynamics", "analysis", "guidance")
#: Top-level modules of compiled code inlined into the packages' kernels (the RK4 step), or
#: whose constants the kernels freeze when they compile (the records' indices and sizes:
#: numba keys a cache on the kernel's own file only, so an edit of a ``P_*`` index there
#: would leave kernels reading the old slots; found in review)
COMPILED_MODULES = ("integrate.py", "kernel_interface.py")
#: Top-level modules that decide how that code is compiled (numba's cache key omits the options).
COMPILE_MODULES = ("_jit.py",)
#: Name of the file, in each compiled sub-package's cache directory, holding the sources' hash.
STAMP = "delta_sim_sources.sha1"


#: This package's directory as numba sees its modules: the absolute path, symbolic links kept
#: (numba names a module's cache directory after ``os.path.abspath`` of its file; a resolved
#: path would name another directory when the checkout is reached through a link)
_PKG = Path(os.path.dirname(os.path.abspath(__file__)))


def numba_cache_root() -> str:
    """numba's ``NUMBA_CACHE_DIR`` setting ('' when unset), as numba itself read it."""
    from numba.core import config

    return config.CACHE_DIR or ""


def cache_dir(source_dir: Path, cache_root: str = "") -> Path:
    """Directory numba caches the functions of the modules in ``source_dir`` in.

    With ``cache_root`` (``NUMBA_CACHE_DIR``): ``<root>/<dirname>_<sha1 of the absolute
    directory>`` (numba's ``_CacheLocator.get_suitable_cache_subpath``); else the in-tree
    ``__pycache__`` (numba's ``InTreeCacheLocator``). ``tests/test_numba_cache.py`` checks
    this against where numba writes.
    """
    if not cache_root:
        return Path(source_dir) / "__pycache__"
    sub = os.path.dirname(os.path.abspath(Path(source_dir) / "x.py"))
    name = os.path.split(sub)[-1] + "_" + hashlib.sha1(sub.encode()).hexdigest()
    return Path(cache_root) / name


def sources_digest(pkg: Path) -> str:
    """sha1 of the compiled sub-packages' and the compile-option modules' sources."""
    sources = sorted(f for sub in COMPILED_PACKAGES for f in (pkg / sub).glob("*.py"))
    sources += [pkg / name for name in COMPILE_MODULES if (pkg / name).is_file()]
    sources += [pkg / name for name in COMPILED_MODULES if (pkg / name).is_file()]
    digest = hashlib.sha1()
    for f in sources:
        digest.update(f.name.encode())
        digest.update(f.read_bytes())
    return digest.hexdigest()


def drop_stale_caches(pkg: Path | None = None, cache_root: str | None = None) -> bool:
    """Delete this package's compiled caches where they predate the current sources.

    ``cache_root``: numba's ``NUMBA_CACHE_DIR`` (default: numba's setting). Returns True
    when some cache directory was out of date (or had no stamp yet).
    """
    pkg = _PKG if pkg is None else Path(pkg)
    root = numba_cache_root() if cache_root is None else cache_root
    digest = sources_digest(pkg)
    stale = False
    for sub in COMPILED_PACKAGES:
        stale = _drop_if_stale(pkg / sub, digest, root) or stale
    return stale


def drop_stale_caches_of(source_dir: Path, cache_root: str | None = None) -> bool:
    """The same for a directory outside the package whose modules compile code that calls the
    package's kernels (the test suite's hand-written reference loops, ``tests/conftest.py``):
    its modules' caches are deleted when this package's compiled sources changed since they
    were written. Returns True when they were out of date."""
    root = numba_cache_root() if cache_root is None else cache_root
    return _drop_if_stale(Path(source_dir), sources_digest(_PKG), root)


def _drop_if_stale(src: Path, digest: str, root: str) -> bool:
    where = cache_dir(src, root)
    stamp = where / STAMP
    try:
        if stamp.is_file() and stamp.read_text().strip() == digest:
            return False
        where.mkdir(parents=True, exist_ok=True)  # numba would create it to cache
        own = {f.stem for f in src.glob("*.py")}
        for f in where.iterdir():
            if f.suffix in (".nbi", ".nbc") and f.name.split(".", 1)[0] in own:
                f.unlink(missing_ok=True)
        files.write_bytes(stamp, digest.encode())
    except OSError:  # read-only cache directory: leave it as it is
        pass
    return True
