"""How the package compiles its numeric kernels: one decorator, one set of numba options.

Every compiled function of the package is ``@kernel`` (or ``@kernel(...)``)::

    @kernel
    def us76(alt_m): ...

    @kernel(refcount=False, python_entry=False)
    def solve6_coupled(...): ...

Options, and why (measured on the 2-core box with an empty cache; docs/vehicle.md section 8):

* ``cache=True``: compiled code is kept on disk (``__pycache__`` beside the source, or
  ``NUMBA_CACHE_DIR``); :mod:`delta_sim._numba_cache` (run when this module is imported)
  drops it when a compiled source changes.
* ``error_model="numpy"``: IEEE arithmetic (x / 0 gives inf or nan, which the propagator
  reports as a non-finite state) instead of a zero test and a Python exception path per
  division: less code to compile and no branch in the hot path. Results are unchanged
  wherever the divisor is non-zero.
* **Fused multiply-adds, by the source (:func:`fused_source`), not by LLVM.** Every
  ``a * b + c`` written in a kernel (also ``c + a * b``, ``a * b - c``, ``c - a * b`` and
  ``t += a * b``; of ``a * b + c * d``, the left product) is compiled as one fused
  multiply-add, ``fma(a, b, c)``: the product and the sum rounded once (LLVM's ``llvm.fma``;
  integer operands as written). No other licence is given (``fastmath`` empty: no
  reassociation, no reciprocals, NaN and inf kept, so the propagator's non-finite checks
  still see every NaN). The fifth pass had let LLVM contract (``fastmath={"contract"}``), but
  which products LLVM fuses depends on the code around them: a refactor of the RHS moved a
  flight's round-off, a batch's vectorised loop fused other pairs than the single flight, and a
  host without FMA reproduced nothing (docs/vehicle.md section 8, tenth pass).
  Written in the source, the rounding is a function of the expressions alone: the same bits
  after any refactor that keeps them, in a vectorised loop as in scalar code, and on every
  x86-64 host (one without an FMA unit computes ``fma`` in software: the same bits, slowly).
  Functions that are not module-level (closures, functions defined in a function) compile
  as written, unfused.

  How: :func:`kernel` recompiles each module-level kernel from its source lines
  (:func:`fused_source`) with those expressions turned into calls of
  :func:`fused_multiply_add`. numba compiles that to the ``llvm.fma`` intrinsic when the three
  are numbers and one is a float, and to its own operations for integers (index arithmetic)
  and arrays. In Python (a kernel's ``py_func``, which a few conversions call) it rounds once
  in exact arithmetic, so the twin gives the compiled kernel's bits. numba calls it rather
  than inlining it (inlined by numba, its ~500 call sites cost ~5 s of a cold start); LLVM
  inlines the call. The translations are kept on disk beside numba's cache of each module
  (:func:`_translated`): made afresh, they are ~60 ms of every start.
* ``no_cfunc_wrapper=True``: no C-ABI entry point. Nothing here takes a kernel's address;
  numba builds one for every function otherwise (~15 ms of compilation each).
* ``python_entry=False`` (numba's ``no_cpython_wrapper``) for private helpers that only
  compiled code calls: no Python entry point (~20 ms less compilation each). A Python call
  of such a function crashes the interpreter (numba does not check), so it is allowed only
  for underscore names, and ``tests/test_jit.py`` checks that no plain Python code calls one.
* ``refcount=False`` (numba's ``_nrt=False``) for allocation-free functions on the per-step
  path: no atomic reference-count updates of the array arguments and views (they were a fifth
  of the flight's time). A function that allocates must keep the default.
* ``inline=True`` (numba's ``inline="always"``) for a small function that takes a compiled
  function as an argument (:func:`delta_sim.integrate.rk4_step`): numba inlines its IR into
  each caller, so the argument is a known function there and nothing extra is compiled.
  Also for a hot callee of the RHS that LLVM leaves as a call (:func:`delta_sim.slosh.models.slosh_accel`,
  :func:`delta_sim.environment.atmosphere.us76`, :func:`delta_sim.dynamics.vehicle_rhs.solve6_coupled`):
  inlined, the call's argument and tuple traffic goes (-14.3 M and -9.4 M instructions of a
  ~550 M booster flight, bit-identical results; docs/vehicle.md "Performance"). A Python call
  still compiles it as a normal function. (numba's inliner refuses a call with ~40 scalar
  arguments: ``solve6_coupled`` takes its matrix and right-hand side as two tuples. Inlining
  ``tank_fill_rates`` was measured and made the flight 1.3 M instructions dearer.)
"""

from __future__ import annotations

import ast
import hashlib
import importlib.util
import linecache
import marshal
import math
import sys
import types as types_
from fractions import Fraction
from pathlib import Path

from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic, overload

from delta_sim import files
from delta_sim._numba_cache import cache_dir, drop_stale_caches, numba_cache_root

# Before the first kernel of the package is defined: drop this package's numba caches that
# predate an edit of a compiled source (numba keys each cache on its own file only).
drop_stale_caches()

BASE_OPTIONS = {"cache": True, "error_model": "numpy", "no_cfunc_wrapper": True, "fastmath": set()}

#: the name a fused kernel's source calls for ``a * b + c`` (module docstring)
FMA_NAME = "_delta_sim_fma"


_SCALARS = (types.Integer, types.Boolean)


@intrinsic
def _fma(typingctx, a, b, c):
    """One ``llvm.fma.f64`` of three numbers, at least one a float (the others converted to
    float64 first)."""
    if not (all(isinstance(t, (types.Float,) + _SCALARS) for t in (a, b, c))
            and any(isinstance(t, types.Float) for t in (a, b, c))):
        return None

    def codegen(context, builder, sig, args):
        f64 = ir.DoubleType()
        x, y, z = (context.cast(builder, v, t, types.float64) for v, t in zip(args, sig.args))
        fn = builder.module.declare_intrinsic("llvm.fma", [f64], ir.FunctionType(f64, [f64, f64, f64]))
        return builder.call(fn, [x, y, z])

    return types.float64(a, b, c), codegen


def fused_multiply_add(a, b, c):
    """``a * b + c`` rounded once. In Python (a fused kernel's ``py_func``): exact rational
    arithmetic, then one rounding to the nearest float, which is what ``llvm.fma`` computes;
    integers, arrays and anything else as written. Compiled: :func:`_fma` for numbers of which
    one is a float, numba's own operations otherwise."""
    if all(isinstance(v, (float, int)) for v in (a, b, c)) and any(isinstance(v, float) for v in (a, b, c)):
        if math.isfinite(a) and math.isfinite(b) and math.isfinite(c):
            return float(Fraction(a) * Fraction(b) + Fraction(c))
        return float(a) * float(b) + float(c)  # inf and NaN as IEEE arithmetic gives them
    return a * b + c


@overload(fused_multiply_add)
def _fused_multiply_add_compiled(a, b, c):
    numbers = (types.Float, types.Integer, types.Boolean)
    if all(isinstance(t, numbers) for t in (a, b, c)) and any(isinstance(t, types.Float) for t in (a, b, c)):
        return lambda a, b, c: _fma(a, b, c)
    # integers (index arithmetic), arrays and anything else: numba's own operations, as written
    return lambda a, b, c: a * b + c


class _FuseMultiplyAdd(ast.NodeTransformer):
    """``a * b + c`` -> ``FMA_NAME(a, b, c)`` (module docstring), innermost first."""

    @staticmethod
    def _call(a, b, c, at):
        name = ast.copy_location(ast.Name(FMA_NAME, ast.Load()), at)
        return ast.copy_location(ast.Call(func=name, args=[a, b, c], keywords=[]), at)

    @staticmethod
    def _neg(x):
        return ast.copy_location(ast.UnaryOp(ast.USub(), x), x)

    @staticmethod
    def _product(node):
        return isinstance(node, ast.BinOp) and isinstance(node.op, ast.Mult)

    def visit_BinOp(self, node):
        self.generic_visit(node)
        if not isinstance(node.op, (ast.Add, ast.Sub)):
            return node
        add = isinstance(node.op, ast.Add)
        if self._product(node.left):  # a * b + c, a * b - c
            return self._call(node.left.left, node.left.right, node.right if add else self._neg(node.right), node)
        if self._product(node.right):  # c + a * b, c - a * b
            a = node.right.left if add else self._neg(node.right.left)
            return self._call(a, node.right.right, node.left, node)
        return node

    def visit_AugAssign(self, node):
        self.generic_visit(node)
        if not (isinstance(node.op, (ast.Add, ast.Sub)) and self._product(node.value)
                and isinstance(node.target, (ast.Name, ast.Subscript))):
            return node
        t = node.target
        load = ast.Name(t.id, ast.Load()) if isinstance(t, ast.Name) else ast.Subscript(t.value, t.slice, ast.Load())
        ast.copy_location(load, t)
        a = node.value.left if isinstance(node.op, ast.Add) else self._neg(node.value.left)
        return ast.copy_location(ast.Assign([t], self._call(a, node.value.right, load, node)), node)


#: version of the rule: part of each cached code object's key, so that a change of the rule
#: (this module's transformer) is never served an old translation
_RULE = "fma-1"


def fused_source(f):
    """``f`` recompiled from its source with every ``a * b + c`` fused (module docstring): a new
    function with f's globals, name, defaults and line numbers (numba's cache and error
    messages point at the file). ``f`` itself when it is not a module-level function or its
    source cannot be read. The translation (~1 ms a kernel: parse, rewrite, compile) is kept
    on disk beside numba's cache of the module (:func:`_translated`), so that a warm process
    pays only for reading it."""
    code = f.__code__
    if code.co_freevars or "<locals>" in f.__qualname__:
        return f
    lines = linecache.getlines(code.co_filename, f.__globals__)
    first = code.co_firstlineno  # the first decorator's line
    last = max((p[1] for p in code.co_positions() if p[1] is not None), default=first)
    if not lines or last > len(lines):
        return f
    source = "".join(lines[first - 1:last])
    new_code = _translated(code.co_filename, f.__qualname__, first, source)
    if new_code is None:
        return f
    g = f.__globals__
    g.setdefault(FMA_NAME, fused_multiply_add)
    scope: dict = {}
    exec(new_code, g, scope)  # noqa: S102 (our own source): binds the function in scope
    new = scope[f.__name__]
    new.__qualname__ = f.__qualname__
    new.__defaults__ = f.__defaults__
    new.__kwdefaults__ = f.__kwdefaults__
    return new


def _translate(filename: str, name: str, first: int, source: str):
    """The module-level code that defines the fused function (None: not a function named so)."""
    # the function's lines at their own line numbers (no re-numbering walk of the tree)
    tree = ast.parse("\n" * (first - 1) + source, filename)
    fn = tree.body[0]
    if not (isinstance(fn, ast.FunctionDef) and fn.name == name):
        return None
    fn.decorator_list = []
    return compile(_FuseMultiplyAdd().visit(tree), filename, "exec")


#: translations read from disk this process: cache file -> {qualname: (key, code)}
_TRANSLATIONS: dict = {}


def _translated(filename: str, qualname: str, first: int, source: str):
    """:func:`_translate`, through a per-module file of translations beside numba's cache.

    The key of an entry is a digest of the rule's version, the file's path, the function's first
    line and its source lines, so an edited or moved function (or rule) is translated again
    (the code object holds its file's path for numba's cache); a damaged, foreign or
    unwritable file is ignored (translated in memory). Written by :func:`delta_sim.files.replacing`:
    a reader sees the old file or the new one, never a part."""
    key = hashlib.sha1(f"{_RULE}\0{filename}\0{first}\0{source}".encode()).digest()
    path = _translation_file(filename)
    entries = _TRANSLATIONS.get(path)
    if entries is None:
        entries = {}
        if path is not None:
            try:
                loaded = marshal.loads(path.read_bytes())
                if isinstance(loaded, dict):
                    entries = loaded
            except (OSError, ValueError, EOFError, TypeError):
                pass
        _TRANSLATIONS[path] = entries
    hit = entries.get(qualname)
    if isinstance(hit, tuple) and len(hit) == 2 and hit[0] == key and isinstance(hit[1], types_.CodeType):
        return hit[1]
    code = _translate(filename, qualname.rpartition(".")[2], first, source)
    if code is None:
        return None
    entries[qualname] = (key, code)
    if path is not None:
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            with files.replacing(path) as tmp:
                tmp.write_bytes(marshal.dumps(entries))
        except OSError:
            pass  # a read-only cache: translated again by the next process
    return code


def _translation_file(filename: str):
    """``<numba's cache directory of the module>/<module>.fused.<python tag>.bin`` (None when
    the module is not a file)."""
    src = Path(filename)
    if not src.is_file():
        return None
    tag = f"{sys.implementation.cache_tag}-{importlib.util.MAGIC_NUMBER.hex()}"
    return cache_dir(src.parent, numba_cache_root()) / f"{src.stem}.fused.{tag}.bin"


def kernel_options(*, refcount: bool = True, python_entry: bool = True, inline: bool = False) -> dict:
    """The numba options :func:`kernel` passes for these choices."""
    opts = dict(BASE_OPTIONS)
    if inline:
        opts["inline"] = "always"
    if not refcount:
        opts["_nrt"] = False
    if not python_entry:
        opts["no_cpython_wrapper"] = True
    return opts


def kernel(fn=None, *, refcount: bool = True, python_entry: bool = True, inline: bool = False):
    """``numba.njit`` with the package's options (module docstring); bare or with arguments."""
    opts = kernel_options(refcount=refcount, python_entry=python_entry, inline=inline)

    def compile_(f):
        if not python_entry and not f.__name__.startswith("_"):
            # numba gives no error for a Python call of such a function: it crashes the
            # interpreter. Private names keep that risk inside the module that owns them.
            raise ValueError(f"kernel {f.__qualname__}: python_entry=False is for private "
                             "(underscore) helpers that only compiled code calls")
        return njit(**opts)(fused_source(f))

    return compile_ if fn is None else compile_(fn)
