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
  ``a * b + c`` written in a kernel (also ``c + a * b``, ``a * b - c``, ``c - a * b``,
  ``t += a * b`` and ``t -= a * b``; of ``a * b + c * d``, the left product) is compiled as one
  fused multiply-add when the three are numbers of which one is a float64 (integers are
  converted to float64 first): the product and the sum rounded once (LLVM's ``llvm.fma``).
  Integers alone (index arithmetic), float32, arrays and tuples are computed as written, and
  ``t += a * b`` still updates an array ``t`` in place. No other licence is given
  (``fastmath`` empty: no reassociation, no reciprocals, NaN and inf kept, so the
  propagator's non-finite checks still see every NaN). The fifth pass had let LLVM contract
  (``fastmath={"contract"}``), but which products LLVM fuses depends on the code around them:
  a refactor of the RHS moved a flight's round-off, a batch's vectorised loop fused other pairs
  than the single flight, and a host without FMA reproduced nothing (docs/vehicle.md section
  8, tenth pass). Written in the source, the rounding is a function of the expressions alone:
  the same bits after any refactor that keeps them, in a vectorised loop as in scalar code,
  and on every x86-64 host (one without an FMA unit computes ``fma`` in software: the same
  bits, slowly).
  A function defined inside another compiles as written; a kernel whose source is not at
  a module's top level, or cannot be read, compiles as written with a warning.

  How: :func:`kernel` recompiles each top-level kernel from its module's source
  (:func:`fused_source`) with those expressions turned into calls of the five helpers of
  :data:`FUSED`. numba compiles each to the ``llvm.fma`` intrinsic for fusable numbers (the
  operands converted to float64, then negated where the form needs it) and to its own
  operations otherwise (an index is left as written: numba indexes by integers alone). In
  Python (a kernel's ``py_func``, which a few conversions call) they round once in exact
  arithmetic, with IEEE's zeros, infinities and NaN, so the twin gives the compiled kernel's
  bits. numba calls them rather than inlining them (inlined by numba, the
  ~500 call sites cost ~5 s of a cold start); LLVM inlines the calls. An ``x[i] += a * b``
  whose index calls a function is left as written (its index would be evaluated twice). The
  translations are kept on disk beside numba's cache of each module (:func:`_translated`):
  made afresh, they are ~60 ms of every start.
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
  now its ``slosh_accel_with`` form with ``bauer_shared``,
  :func:`delta_sim.environment.atmosphere.us76`, :func:`delta_sim.dynamics.vehicle_rhs.solve6_coupled`):
  inlined, the call's argument and tuple traffic goes (-14.3 M and -9.4 M instructions of a
  ~550 M booster flight, bit-identical results; docs/vehicle.md "Performance"). A Python call
  still compiles it as a normal function. (numba's inliner refuses a call with ~40 scalar
  arguments: ``solve6_coupled`` takes its matrix and right-hand side as two tuples. Inlining
  ``tank_fill_rates`` was measured and made the flight 1.3 M instructions dearer.)
* ``llvm_inline=True`` (numba's ``forceinline``) for a part of a large kernel: compiled on its
  own, as a function of its own with its own cache entry, and marked ``alwaysinline``, so that
  LLVM inlines it into each caller when the caller is linked. The machine code is that of one
  function, as with splicing (below), but numba types and lowers each part separately, so
  the parts of one kernel can be compiled in two processes at once and each compilation is
  smaller: the RHS's seven parts (:mod:`delta_sim.dynamics.vehicle_rhs`) made a cold
  ``delta-sim fly`` 1-2 s shorter (docs/vehicle.md section 8, thirteenth pass). A part
  called with a constant argument (a lane, a stride, a model id) is compiled for that
  constant, as when it was written out in its caller.
* **Splicing.** An inline kernel called as a statement (``f(...)``, ``x = f(...)``,
  ``a, b = f(...)``) by a kernel of the same module is spliced into the caller's source when
  it is translated (:class:`_Splice`): the callee's arguments bound to its parameters in the
  order of the call, its names renamed apart, its body, its return value assigned to the
  call's target. numba then compiles one function, as if the callee had been written out
  there, and its inliner is not involved: that inliner deep-copies each of the callee's blocks
  with the callee's whole scope of variables, a cost of blocks x variables that was ~3.8 s of
  a cold start for the RHS in parts (docs/vehicle.md section 8, twelfth pass). The semantics
  are a call's (each argument evaluated once, before the body; the callee's locals its own;
  its globals the same module's), and a callee that would need more (a return before its last
  statement, keyword or default arguments, a scope of its own, a global the caller shadows
  with a local) is left to numba's inliner, as is a call inside an expression, a call of a
  name the caller binds itself, and a kernel whose name the module binds again.
"""

from __future__ import annotations

import __future__
import ast
import copy
import hashlib
import importlib.util
import linecache
import marshal
import math
import sys
import types as types_
import warnings
from fractions import Fraction
from pathlib import Path

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic, overload

from delta_sim import files
from delta_sim._numba_cache import cache_dir, drop_stale_caches, numba_cache_root

# Before the first kernel of the package is defined: drop this package's numba caches that
# predate an edit of a compiled source (numba keys each cache on its own file only).
drop_stale_caches()

BASE_OPTIONS = {"cache": True, "error_model": "numpy", "no_cfunc_wrapper": True, "fastmath": set()}


def _fused_intrinsic(neg_product: bool, neg_addend: bool):
    """An intrinsic computing ``(+-a) * b + (+-c)`` as one ``llvm.fma.f64``; the operands are
    converted to float64 first and negated there (exact), so that unsigned integers and
    booleans keep their values."""

    @intrinsic
    def fused(typingctx, a, b, c):
        def codegen(context, builder, sig, args):
            f64 = ir.DoubleType()
            x, y, z = (context.cast(builder, v, t, types.float64) for v, t in zip(args, sig.args))
            if neg_product:
                x = builder.fneg(x)
            if neg_addend:
                z = builder.fneg(z)
            fn = builder.module.declare_intrinsic("llvm.fma", [f64], ir.FunctionType(f64, [f64, f64, f64]))
            return builder.call(fn, [x, y, z])

        return types.float64(a, b, c), codegen

    return fused


def _fusable_types(*ts) -> bool:
    """Numbers of which one is a float64 and none a narrower float: fused. Anything else
    (integers alone, float32, arrays, tuples) is computed as written."""
    numbers = (types.Integer, types.Boolean, types.Float)
    return (all(isinstance(t, numbers) and (not isinstance(t, types.Float) or t == types.float64) for t in ts)
            and any(t == types.float64 for t in ts))


def _fusable_values(*vs) -> bool:
    """:func:`_fusable_types` of Python values."""
    numbers = (bool, int, float, np.bool_, np.integer, np.float64)
    return all(isinstance(v, numbers) for v in vs) and any(isinstance(v, float) for v in vs)


def _fma_exact(x: float, y: float, z: float) -> float:
    """``x * y + z`` rounded once, as ``llvm.fma`` gives it: exact rational arithmetic, one
    rounding to nearest; IEEE's zeros, infinities and NaN."""
    if not (math.isfinite(x) and math.isfinite(y)):
        return x * y + z  # an infinite or NaN product: as IEEE arithmetic gives it
    if not math.isfinite(z):
        return z  # a finite product added to an infinity or NaN
    exact = Fraction(x) * Fraction(y) + Fraction(z)
    if exact == 0:
        # an exact zero is +0, except the sum of two zeros that are both negative
        if (x == 0.0 or y == 0.0) and z == 0.0:
            product_negative = math.copysign(1.0, x) * math.copysign(1.0, y) < 0.0
            return -0.0 if product_negative and math.copysign(1.0, z) < 0.0 else 0.0
        return 0.0
    try:
        return float(exact)
    except OverflowError:
        return math.inf if exact > 0 else -math.inf


def _as_written_add(a, b, c):
    return a * b + c


def _as_written_sub(a, b, c):
    return a * b - c


def _as_written_rsub(a, b, c):
    return c - a * b


def _as_written_iadd(a, b, c):
    c += a * b
    return c


def _as_written_isub(a, b, c):
    c -= a * b
    return c


def _form(name: str, doc: str, neg_product: bool, neg_addend: bool, as_written):
    """One of the forms a kernel's source is rewritten to (:class:`_FuseMultiplyAdd`):
    ``(+-a) * b + (+-c)`` rounded once for fusable numbers (:func:`_fusable_types`), else
    ``as_written`` (numba's own operations; an array updated in place by the ``+=`` forms).
    The Python twin (a fused kernel's ``py_func``) rounds in exact arithmetic, so that it gives
    the compiled kernel's bits; the compiled form is the ``llvm.fma`` intrinsic."""
    sp = -1.0 if neg_product else 1.0
    sc = -1.0 if neg_addend else 1.0

    def twin(a, b, c):
        if _fusable_values(a, b, c):
            return _fma_exact(sp * float(a), float(b), sc * float(c))
        return as_written(a, b, c)

    twin.__name__ = twin.__qualname__ = name
    twin.__doc__ = doc
    fused = _fused_intrinsic(neg_product, neg_addend)

    @overload(twin)
    def _compiled(a, b, c):
        if _fusable_types(a, b, c):
            return lambda a, b, c: fused(a, b, c)
        return as_written

    return twin


fused_multiply_add = _form("fused_multiply_add", "``a * b + c`` (:func:`_form`).", False, False, _as_written_add)
fused_multiply_subtract = _form("fused_multiply_subtract", "``a * b - c`` (:func:`_form`).", False, True,
                                _as_written_sub)
fused_negative_multiply_add = _form("fused_negative_multiply_add", "``c - a * b`` (:func:`_form`).", True, False,
                                    _as_written_rsub)
fused_add_into = _form("fused_add_into", "``c += a * b``, returning c (:func:`_form`).", False, False,
                       _as_written_iadd)
fused_subtract_into = _form("fused_subtract_into", "``c -= a * b``, returning c (:func:`_form`).", True, False,
                            _as_written_isub)

#: the global names a fused kernel's source calls, and what they are
FUSED = {"_delta_sim_fma": fused_multiply_add, "_delta_sim_fms": fused_multiply_subtract,
         "_delta_sim_fnma": fused_negative_multiply_add, "_delta_sim_fma_into": fused_add_into,
         "_delta_sim_fnma_into": fused_subtract_into}


class _FuseMultiplyAdd(ast.NodeTransformer):
    """``a * b + c`` and its forms -> calls of :data:`FUSED` (module docstring), innermost first."""

    @staticmethod
    def _call(name, a, b, c, at):
        fn = ast.copy_location(ast.Name(name, ast.Load()), at)
        return ast.copy_location(ast.Call(func=fn, args=[a, b, c], keywords=[]), at)

    @staticmethod
    def _product(node):
        return isinstance(node, ast.BinOp) and isinstance(node.op, ast.Mult)

    def visit_BinOp(self, node):
        self.generic_visit(node)
        if not isinstance(node.op, (ast.Add, ast.Sub)):
            return node
        add = isinstance(node.op, ast.Add)
        if self._product(node.left):  # a * b + c, a * b - c
            name = "_delta_sim_fma" if add else "_delta_sim_fms"
            return self._call(name, node.left.left, node.left.right, node.right, node)
        if self._product(node.right):  # c + a * b, c - a * b
            name = "_delta_sim_fma" if add else "_delta_sim_fnma"
            return self._call(name, node.right.left, node.right.right, node.left, node)
        return node

    def visit_Subscript(self, node):
        # an index is integer arithmetic (numba indexes by integers alone), which the helpers
        # would compute as written: it stays as written, so that numba types and lowers no call
        # for it (~270 of the RHS's multiply-adds were its exchange's indices, f * stride + m).
        # A call, a comparison or a conditional inside an index, int(a * b + c), may be of
        # floats: it is rewritten as anywhere else (_InIndex).
        node.value = self.visit(node.value)
        node.slice = _InIndex(self).visit(node.slice)
        return node

    def visit_AugAssign(self, node):
        # (its index is left as written: visit_Subscript)
        pure = not any(isinstance(n, (ast.Call, ast.NamedExpr, ast.Await)) for n in ast.walk(node.target))
        self.generic_visit(node)
        if not (isinstance(node.op, (ast.Add, ast.Sub)) and self._product(node.value)):
            return node
        add = isinstance(node.op, ast.Add)
        t = node.target
        if isinstance(t, ast.Name):  # t += a * b: in place for an array, as += is
            load = ast.copy_location(ast.Name(t.id, ast.Load()), t)
            name = "_delta_sim_fma_into" if add else "_delta_sim_fnma_into"
        elif isinstance(t, ast.Subscript) and pure:
            # x[i] += a * b -> x[i] = fma(a, b, x[i]): the index is evaluated twice, so only an
            # index without calls (no side effect)
            load = ast.copy_location(ast.Subscript(t.value, t.slice, ast.Load()), t)
            name = "_delta_sim_fma" if add else "_delta_sim_fnma"
        else:
            return node
        call = self._call(name, node.value.left, node.value.right, load, node)
        return ast.copy_location(ast.Assign([t], call), node)


class _InIndex(ast.NodeTransformer):
    """An index's own arithmetic left as written; the calls, subscripts, comparisons,
    conditionals and boolean operations in it handed back to :class:`_FuseMultiplyAdd`
    (``x[int(a * b + c)]``, ``x[y[i * n + j]]``, ``x[0 if a * b + c > 0.0 else 1]``)."""

    def __init__(self, outer: _FuseMultiplyAdd):
        self.outer = outer

    def visit_Call(self, node):
        return self.outer.visit(node)

    def visit_Subscript(self, node):
        return self.outer.visit(node)

    # a comparison, a conditional or a boolean operation in an index may be of floats
    # (x[0 if a * b + c >= 0.0 else 1]): rewritten as anywhere else
    visit_Compare = visit_IfExp = visit_BoolOp = visit_Call


def _is_inline_kernel(fn: ast.FunctionDef) -> bool:
    """Whether a top-level definition is decorated ``@kernel(inline=True)`` (and by nothing else)."""
    if len(fn.decorator_list) != 1:
        return False
    d = fn.decorator_list[0]
    return (isinstance(d, ast.Call) and isinstance(d.func, ast.Name) and d.func.id == "kernel"
            and any(k.arg == "inline" and isinstance(k.value, ast.Constant) and k.value.value is True
                    for k in d.keywords))


def _module_bindings(stmt) -> set:
    """The module-level names a top-level statement binds (definitions, assignments, imports;
    not the names bound inside the functions or classes it defines)."""
    names = set()
    todo = [stmt]
    while todo:
        node = todo.pop()
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            names.add(node.name)
            continue
        if isinstance(node, ast.Lambda):
            continue
        if isinstance(node, ast.Name) and isinstance(node.ctx, (ast.Store, ast.Del)):
            names.add(node.id)
        elif isinstance(node, (ast.Import, ast.ImportFrom)):
            names.update((a.asname or a.name).split(".")[0] for a in node.names)
        todo.extend(ast.iter_child_nodes(node))
    return names


def _inlinable(tree: ast.Module) -> dict:
    """The module's inline kernels that a call by name reaches: decorated ``@kernel(inline=True)``
    and bound by no other top-level statement (a later ``def``, assignment or import of the same
    name would be what a call finds)."""
    found = {}  # name -> its one binding, the definition; None once bound twice or otherwise
    for stmt in tree.body:
        for name in _module_bindings(stmt):
            only = name not in found and isinstance(stmt, ast.FunctionDef) and stmt.name == name
            found[name] = stmt if only else None
    return {name: fn for name, fn in found.items() if fn is not None and _is_inline_kernel(fn)}


_NO_SPLICE = (ast.Lambda, ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef, ast.Global, ast.Nonlocal,
              ast.Yield, ast.YieldFrom, ast.Await, ast.ListComp, ast.SetComp, ast.DictComp, ast.GeneratorExp,
              ast.Try, ast.With)


def _stored_names(nodes) -> set:
    return {n.id for node in nodes for n in ast.walk(node) if isinstance(n, ast.Name) and isinstance(n.ctx, ast.Store)}


class _Rename(ast.NodeTransformer):
    def __init__(self, names: set, prefix: str):
        self.names = names
        self.prefix = prefix

    def visit_Name(self, node):
        if node.id in self.names:
            return ast.copy_location(ast.Name(self.prefix + node.id, node.ctx), node)
        return node


class _Splice:
    """Calls of the same module's inline kernels, made as statements (``f(...)`` or ``x = f(...)``,
    ``a, b = f(...)``), replaced by the callee's body (module docstring): its arguments bound
    to its parameters in the order of the call, its names renamed apart, its return value
    assigned to the call's target. A call in any other place, or of a callee that returns
    before its last statement, takes keyword or default arguments, or defines a scope of its
    own, is left to numba's inliner; so is a callee that reads a global the caller has a
    local of the same name for, and a call of a name the caller binds (a parameter holding
    another function). The renamed names start with a prefix no name of the caller or the
    callees starts with."""

    def __init__(self, inlinable: dict, caller: ast.FunctionDef):
        self.inlinable = inlinable
        a = caller.args
        params = a.posonlyargs + a.args + a.kwonlyargs + [x for x in (a.vararg, a.kwarg) if x is not None]
        self.caller_locals = {p.arg for p in params} | _stored_names(caller.body)
        self.caller = caller
        self.stem = None  # the renaming's prefix, chosen at the first splice (_prefix)
        self.count = 0

    def _prefix(self) -> str:
        """``_s<n>_``, with as many underscores after the ``s`` as make it the start of no name
        in the caller or the module's inline kernels."""
        if self.stem is None:
            taken = {n.id for fn in [self.caller, *self.inlinable.values()] for n in ast.walk(fn)
                     if isinstance(n, ast.Name)}
            self.stem = "_s"
            while any(t.startswith(self.stem) for t in taken):
                self.stem += "_"
        self.count += 1
        return f"{self.stem}{self.count}_"

    def body(self, stmts: list, depth: int = 0) -> list:
        out = []
        for st in stmts:
            if isinstance(st, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                out.append(st)  # a scope of its own: its calls are left to numba
                continue
            for field in ("body", "orelse"):
                inner = getattr(st, field, None)
                if isinstance(inner, list) and inner and isinstance(inner[0], ast.stmt):
                    setattr(st, field, self.body(inner, depth))
            spliced = self._statement(st, depth)
            out.extend([st] if spliced is None else spliced)
        return out

    def _statement(self, st, depth):
        if isinstance(st, ast.Expr):
            call, target = st.value, None
        elif isinstance(st, ast.Assign) and len(st.targets) == 1:
            call, target = st.value, st.targets[0]
        else:
            return None
        if not (isinstance(call, ast.Call) and isinstance(call.func, ast.Name)
                and call.func.id in self.inlinable and call.func.id not in self.caller_locals
                and not call.keywords and not any(isinstance(a, ast.Starred) for a in call.args)
                and depth < 8):  # (a kernel that calls itself: numba's to refuse)
            return None
        fn = self.inlinable[call.func.id]
        a = fn.args
        params = [p.arg for p in a.args]
        if a.posonlyargs or a.vararg or a.kwonlyargs or a.kwarg or a.defaults or len(params) != len(call.args):
            return None
        last = fn.body[-1]
        returns = isinstance(last, ast.Return)
        rest = fn.body[:-1] if returns else fn.body
        if rest and isinstance(rest[0], ast.Expr) and isinstance(rest[0].value, ast.Constant):
            rest = rest[1:]  # its docstring
        if any(isinstance(n, (ast.Return,) + _NO_SPLICE) for node in rest for n in ast.walk(node)):
            return None
        if returns and any(isinstance(n, _NO_SPLICE) for n in ast.walk(last)):
            return None
        if target is not None and not (returns and last.value is not None):
            return None
        names = set(params) | _stored_names(fn.body)
        free = {n.id for n in ast.walk(fn) if isinstance(n, ast.Name) and n.id not in names}
        if free & self.caller_locals:
            return None
        prefix = self._prefix()
        new = [ast.copy_location(ast.Assign([ast.Name(prefix + p, ast.Store())], arg), st)
               for p, arg in zip(params, call.args)]
        rename = _Rename(names, prefix)
        body = [rename.visit(copy.deepcopy(node)) for node in rest]
        new.extend(self.body(body, depth + 1))
        if returns and last.value is not None:
            value = rename.visit(copy.deepcopy(last.value))
            new.append(ast.copy_location(ast.Assign([target], value) if target is not None else ast.Expr(value), last))
        for node in new:
            ast.fix_missing_locations(node)
        return new


#: what a translation depends on besides the kernel's file: this module's source (the rule)
#: and the optimisation level (``python -O`` drops asserts and docstrings)
_RULE = hashlib.sha1(Path(__file__).read_bytes()).hexdigest() + f"-O{sys.flags.optimize}"
_FUTURE_FLAGS = __future__.annotations.compiler_flag


def fused_source(f):
    """``f`` recompiled from its source with every ``a * b + c`` fused (module docstring): a new
    function with f's globals, name, defaults, attributes and line numbers (numba's cache and
    error messages point at the file). ``f`` itself when it is defined inside a function; with
    a warning when its source cannot be read or is not at a module's top level (it then
    compiles unfused). The translation is kept on disk beside numba's cache of the module
    (:func:`_translated`), so that a warm process pays only for reading it."""
    code = f.__code__
    if code.co_freevars or "<locals>" in f.__qualname__:
        return f
    text = _source_text(code.co_filename, f.__globals__)
    new_code = _translated(code.co_filename, text, f.__qualname__, code.co_firstlineno,
                           code.co_flags & _FUTURE_FLAGS) if text else None
    if new_code is None:
        warnings.warn(f"kernel {f.__module__}.{f.__qualname__}: no top-level source to read; compiled "
                      "with its multiply-adds as LLVM leaves them (unfused)", RuntimeWarning, stacklevel=3)
        return f
    g = f.__globals__
    for name, helper in FUSED.items():
        g.setdefault(name, helper)
    scope: dict = {}
    exec(new_code, g, scope)  # noqa: S102 (our own source): binds the function in scope
    new = scope[f.__name__]
    new.__qualname__ = f.__qualname__
    new.__defaults__ = f.__defaults__
    new.__kwdefaults__ = f.__kwdefaults__
    new.__dict__.update(f.__dict__)
    return new


#: this process's translations: filename -> (cache file, {qualname: (key, code)}); sources:
#: filename -> (linecache's lines, their text, its digest); parsed sources: filename ->
#: (digest, {first line: FunctionDef})
_TRANSLATIONS: dict = {}
_SOURCES: dict = {}
_PARSED: dict = {}


def _source_text(filename: str, module_globals) -> str:
    """The current text of a kernel's file ('' when unreadable), joined once per version of
    the file: a module's kernels share it (linecache re-reads a file whose size or time
    changed, and hands out the same list of lines until then)."""
    linecache.checkcache(filename)
    lines = linecache.getlines(filename, module_globals)
    known = _SOURCES.get(filename)
    if known is None or known[0] is not lines:
        text = "".join(lines)
        known = (lines, text, hashlib.sha1(text.encode()).hexdigest())
        _SOURCES[filename] = known
    return known[1]


def _digest(filename: str, text: str) -> str:
    """sha1 of ``text``, the one :func:`_source_text` took when it is that text."""
    known = _SOURCES.get(filename)
    return known[2] if known is not None and known[1] is text else hashlib.sha1(text.encode()).hexdigest()


def _translated(filename: str, text: str, qualname: str, first: int, flags: int):
    """The module-level code that defines the fused function whose definition (its first
    decorator) starts on line ``first`` of ``filename``, whose source is ``text``; None when
    there is no top-level function of that name there.

    Kept in a per-module file beside numba's cache. An entry's key is a digest of the rule
    (:data:`_RULE`), the file's path and its whole text, so that an edit of the file, a moved
    checkout or an edit of the rule translates again (the code object holds its file's path,
    which numba's cache reads). A damaged, foreign or unwritable file is ignored (translated in
    memory). Written by :func:`delta_sim.files.replacing`: a reader sees the old file or the new
    one, never a part of either."""
    digest = _digest(filename, text)
    key = hashlib.sha1(f"{_RULE}\0{filename}\0{digest}\0{first}\0{flags}".encode()).digest()
    known = _TRANSLATIONS.get(filename)
    if known is None:
        path, entries = _translation_file(filename), {}
        if path is not None:
            try:
                loaded = marshal.loads(path.read_bytes())
                if isinstance(loaded, dict):
                    entries = loaded
            except Exception:  # noqa: BLE001 (damaged: marshal may raise anything, MemoryError too)
                pass
        known = _TRANSLATIONS[filename] = (path, entries)
    path, entries = known
    hit = entries.get(qualname)
    if isinstance(hit, tuple) and len(hit) == 2 and hit[0] == key and isinstance(hit[1], types_.CodeType):
        return hit[1]
    code = _translate(filename, text, digest, qualname.rpartition(".")[2], first, flags)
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


def _translate(filename: str, text: str, digest: str, name: str, first: int, flags: int):
    """:func:`_translated`'s translation: the file parsed once per process, the function's
    definition rewritten (:class:`_FuseMultiplyAdd`) and compiled alone."""
    parsed = _PARSED.get(filename)
    if parsed is None or parsed[0] != digest:
        try:
            tree = ast.parse(text, filename)
        except SyntaxError:
            return None
        defs = {}
        for node in tree.body:
            if isinstance(node, ast.FunctionDef):
                defs[min([node.lineno] + [d.lineno for d in node.decorator_list])] = node
        inlinable = _inlinable(tree)
        parsed = (digest, defs, inlinable)
        _PARSED[filename] = parsed
    fn = parsed[1].get(first)
    if fn is None or fn.name != name:
        return None
    fn = copy.deepcopy(fn)
    fn.body = _Splice(parsed[2], fn).body(fn.body)
    fn = _FuseMultiplyAdd().visit(fn)
    fn.decorator_list = []
    return compile(ast.Module([fn], type_ignores=[]), filename, "exec", flags=flags, dont_inherit=True)


def _translation_file(filename: str):
    """``<numba's cache directory of the module>/<module>.fused.<python tag>.bin`` (None when
    the module is not a file)."""
    src = Path(filename)
    if not src.is_file():
        return None
    tag = f"{sys.implementation.cache_tag}-{importlib.util.MAGIC_NUMBER.hex()}"
    return cache_dir(src.parent, numba_cache_root()) / f"{src.stem}.fused.{tag}.bin"


def kernel_options(*, refcount: bool = True, python_entry: bool = True, inline: bool = False,
                   llvm_inline: bool = False) -> dict:
    """The numba options :func:`kernel` passes for these choices."""
    if inline and llvm_inline:
        raise ValueError("a kernel is inlined by numba (inline) or by LLVM (llvm_inline), not both")
    opts = dict(BASE_OPTIONS)
    if inline:
        opts["inline"] = "always"
    # always explicit: numba passes an unset forceinline down from the caller that compiles a
    # kernel first, so the callees of an llvm_inline part would be forced inline too, or not,
    # by the order of compilation (found in review)
    opts["forceinline"] = llvm_inline
    if not refcount:
        opts["_nrt"] = False
    if not python_entry:
        opts["no_cpython_wrapper"] = True
    return opts


def kernel(fn=None, *, refcount: bool = True, python_entry: bool = True, inline: bool = False,
           llvm_inline: bool = False):
    """``numba.njit`` with the package's options (module docstring); bare or with arguments."""
    opts = kernel_options(refcount=refcount, python_entry=python_entry, inline=inline, llvm_inline=llvm_inline)

    def compile_(f):
        if not python_entry and not f.__name__.startswith("_"):
            # numba gives no error for a Python call of such a function: it crashes the
            # interpreter. Private names keep that risk inside the module that owns them.
            raise ValueError(f"kernel {f.__qualname__}: python_entry=False is for private "
                             "(underscore) helpers that only compiled code calls")
        return njit(**opts)(fused_source(f))

    return compile_ if fn is None else compile_(fn)
