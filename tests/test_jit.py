"""The package's one way of compiling (delta_sim._jit.kernel) and its safety rule.

A kernel compiled without a Python entry point (numba's ``no_cpython_wrapper``) crashes the
interpreter when plain Python calls it, so such kernels must be private and only compiled
code may call them: checked here over every source file of the project."""

import ast
import importlib
import math
import pkgutil
from pathlib import Path

import numpy as np
import pytest
from numba.core.registry import CPUDispatcher

import delta_sim
from delta_sim import _jit
from delta_sim._jit import BASE_OPTIONS, kernel

ROOT = Path(__file__).resolve().parents[1]
SOURCE_DIRS = ("delta_sim", "montecarlo", "tests", "benchmarks", "tools")


def _is_kernel_decorator(node) -> bool:
    target = node.func if isinstance(node, ast.Call) else node
    return isinstance(target, ast.Name) and target.id == "kernel"


def _no_entry(node) -> bool:
    return isinstance(node, ast.Call) and any(
        k.arg == "python_entry" and isinstance(k.value, ast.Constant) and k.value.value is False
        for k in node.keywords)


def _sources():
    for d in SOURCE_DIRS:
        yield from sorted((ROOT / d).rglob("*.py"))


def test_private_kernels_are_called_only_from_compiled_code():
    trees = {f: ast.parse(f.read_text(), filename=str(f)) for f in _sources()}
    no_entry = set()
    kernels = set()
    for tree in trees.values():
        for node in ast.walk(tree):
            if isinstance(node, ast.FunctionDef):
                for dec in node.decorator_list:
                    if _is_kernel_decorator(dec):
                        kernels.add(node.name)
                        if _no_entry(dec):
                            no_entry.add(node.name)
    assert no_entry, "expected some private kernels (the check would be vacuous)"
    offenders = []
    for f, tree in trees.items():
        def visit(node, in_kernel):
            for child in ast.iter_child_nodes(node):
                inside = in_kernel
                if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
                    inside = isinstance(child, ast.FunctionDef) and any(
                        _is_kernel_decorator(d) for d in child.decorator_list)
                if (isinstance(child, ast.Call) and isinstance(child.func, (ast.Name, ast.Attribute))
                        and not in_kernel):
                    name = child.func.id if isinstance(child.func, ast.Name) else child.func.attr
                    if name in no_entry:
                        offenders.append(f"{f.relative_to(ROOT)}:{child.lineno} calls {name}")
                visit(child, inside)
        visit(tree, False)
    assert not offenders, "Python code calls kernels without a Python entry point: " + "; ".join(offenders)


def test_python_entry_false_is_refused_for_public_names():
    with pytest.raises(ValueError, match="private"):
        kernel(python_entry=False)(lambda x: x)

    def public(x):
        return x

    with pytest.raises(ValueError, match="public"):
        kernel(public, python_entry=False)


def test_every_compiled_function_of_the_package_uses_the_package_options():
    found = []
    for mod in pkgutil.walk_packages(delta_sim.__path__, "delta_sim."):
        if mod.name.startswith("delta_sim.cli") or mod.name.endswith("__main__"):
            continue
        m = importlib.import_module(mod.name)
        for name, obj in vars(m).items():
            if isinstance(obj, CPUDispatcher) and obj.py_func.__module__ == mod.name:
                found.append(obj)
                for k, v in BASE_OPTIONS.items():
                    if k == "cache":  # a dispatcher attribute, not a target option
                        assert type(obj._cache).__name__ != "NullCache", f"{mod.name}.{name}: not cached"
                    else:
                        assert obj.targetoptions.get(k) == v, f"{mod.name}.{name}: {k} = {obj.targetoptions.get(k)!r}"
    assert len(found) >= 40


# ---- fused multiply-adds by the source (delta_sim._jit module docstring) -------------------------
# module-level kernels: a function defined inside a test would compile as written, unfused


@kernel
def _fma_forms(a, b, c, d):
    t = 0.0
    t += a * b
    u = c
    u -= a * b
    return a * b + c, c + a * b, a * b - c, c - a * b, t, u, a * b + c * d


@kernel
def _int_forms(i, j, k):
    return i * j + k, k - i * j


@kernel
def _vector_loop(a, b, c, d, out):
    for i in range(a.shape[0]):
        out[i] = a[i] * b[i] + c[i] * d[i]


@kernel
def _scalar_form(a, b, c, d):
    return a * b + c * d


def _once(a, b, c):
    """a * b + c rounded once (exact rational arithmetic, one rounding)."""
    from fractions import Fraction
    return float(Fraction(a) * Fraction(b) + Fraction(c))


def test_a_written_multiply_add_is_rounded_once_compiled_and_in_python():
    # 0.1 (the double) times 10 is 1 + 2^-54 exactly: rounded first it is 1.0, and 1.0 - 1.0 = 0
    a, b, c, d = 0.1, 10.0, -1.0, 3.0
    assert a * b + c == 0.0 and _once(a, b, c) == 2.0 ** -54
    expected = (_once(a, b, c), _once(a, b, c), _once(a, b, -c), _once(-a, b, c), _once(a, b, 0.0),
                _once(-a, b, c), _once(a, b, c * d))
    assert _fma_forms(a, b, c, d) == expected
    assert _fma_forms.py_func(a, b, c, d) == expected  # a kernel's Python twin rounds the same
    assert expected[0] != a * b + c  # the check could fail: unfused, the first form gives 0.0


def test_integer_multiply_adds_stay_integers():
    assert _int_forms(3, 4, 5) == (17, -7)
    assert _int_forms(2 ** 40, 2 ** 20, 1) == (2 ** 60 + 1, 1 - 2 ** 60)  # exact, no float on the way


def test_a_vectorised_loop_rounds_as_the_scalar_code():
    # which products LLVM fused used to depend on the code around them (contraction); written
    # in the source, the vector loop and the scalar function give the same bits
    rng = np.random.default_rng(7)
    a, b, c, d = (rng.standard_normal(257) for _ in range(4))
    out = np.empty(257)
    _vector_loop(a, b, c, d, out)
    assert np.array_equal(out, [_scalar_form(*v) for v in zip(a, b, c, d)])
    assert np.array_equal(out, [_once(v[0], v[1], v[2] * v[3]) for v in zip(a, b, c, d)])


def test_non_finite_values_keep_their_ieee_meaning():
    inf, nan = math.inf, math.nan
    for args in ((inf, 1.0, 1.0), (nan, 1.0, 0.0), (inf, 0.0, 1.0), (1.0, 1.0, -inf)):
        got = _fma_forms(*args, 1.0)[0]
        py = _fma_forms.py_func(*args, 1.0)[0]
        want = args[0] * args[1] + args[2]
        assert (math.isnan(got) and math.isnan(want)) or got == want
        assert (math.isnan(py) and math.isnan(want)) or py == want


def test_a_translation_is_read_back_from_disk_and_redone_when_its_source_changes(tmp_path, monkeypatch):
    from delta_sim import _jit
    target = tmp_path / "cache" / "mod.fused.bin"
    monkeypatch.setattr(_jit, "_translation_file", lambda filename: target)
    monkeypatch.setattr(_jit, "_TRANSLATIONS", {})
    mod = str(tmp_path / "mod.py")
    src = "def g(a, b, c):\n    return a * b + c\n"
    code = _jit._translated(mod, src, "g", 1, 0)
    assert target.is_file() and not list(target.parent.glob(".*.tmp"))
    monkeypatch.setattr(_jit, "_TRANSLATIONS", {})  # a new process: only the file
    calls = []
    real = _jit._translate
    monkeypatch.setattr(_jit, "_translate", lambda *a: calls.append(a) or real(*a))
    again = _jit._translated(mod, src, "g", 1, 0)
    assert calls == [] and again.co_code == code.co_code  # read back, not translated
    edited = src.replace("+ c", "- c")
    assert _jit._translated(mod, edited, "g", 1, 0) is not None and len(calls) == 1
    ns = dict(_jit.FUSED)
    exec(_jit._translated(mod, edited, "g", 1, 0), ns)
    assert ns["g"](0.1, 10.0, 1.0) == _once(0.1, 10.0, -1.0)  # the edit is what runs
    # a damaged file is ignored (translated again), and replaced
    target.write_bytes(b"\x00garbage")
    monkeypatch.setattr(_jit, "_TRANSLATIONS", {})
    assert _jit._translated(mod, src, "g", 1, 0) is not None and len(calls) == 2
    # a function that is not at the top level is not translated (its kernel compiles unfused)
    assert _jit._translated(mod, "if True:\n    def g(a, b, c):\n        return a * b + c\n", "g", 2, 0) is None


@kernel
def _in_place(x, a, b):
    x += a * b
    return x


@kernel
def _indexed(x, o, s, a, b):
    x[o + 2 * s] += a * b
    x[o + 3 * s] -= a * b


@kernel
def _unsigned(i, x, c):
    return c - i * x, i * x - c


@kernel
def _zero_sign(a, b, c):
    return a * b + c


def test_the_rewrite_keeps_what_the_operators_meant():
    # an array accumulated with += is updated in place, as += does
    x = np.zeros(3)
    out = _in_place(x, np.ones(3), np.full(3, 2.0))
    assert out is x or np.shares_memory(out, x)
    assert np.array_equal(x, [2.0, 2.0, 2.0])
    y = np.zeros(3)
    _in_place.py_func(y, np.ones(3), np.full(3, 2.0))
    assert np.array_equal(y, [2.0, 2.0, 2.0])
    # an element accumulated with += or -= rounds once, whatever arithmetic its index holds
    # (the rule's own calls in the index, o + 2 * s, are no side effect to keep it as written)
    for run in (_indexed, _indexed.py_func):
        x = np.array([0.0, 0.0, -1.0, 1.0])
        run(x, 0, 1, 0.1, 10.0)
        assert x[2] == _once(0.1, 10.0, -1.0) == 2.0 ** -54 and x[3] == _once(-0.1, 10.0, 1.0), run
    # an unsigned operand is converted before it is negated: c - i x and i x - c as written
    for i in (np.uint64(1), np.uint8(1)):
        assert _unsigned(i, 3.0, 10.0) == (7.0, -7.0)
        assert _unsigned.py_func(i, 3.0, 10.0) == (7.0, -7.0)
    # IEEE's zeros and overflow, compiled and in Python alike
    for args in ((-0.0, 1.0, -0.0), (0.0, -1.0, 0.0), (1e308, 10.0, 0.0), (1e308, 10.0, -math.inf),
                 (2.0 ** 53 + 1, 1.0, -(2.0 ** 53))):
        got, py = _zero_sign(*args), _zero_sign.py_func(*args)
        assert (math.isnan(got) and math.isnan(py)) or (got == py and math.copysign(1, got) == math.copysign(1, py)), args


# Splicing (delta_sim._jit._Splice): a same-module inline kernel called as a statement is
# compiled as part of its caller's source, not through numba's inliner

GAIN = 3.0


@kernel(inline=True)
def _piece_scale(x, k):
    t = x * k  # a local named like one of the caller's
    u = t + 1.0
    return t, u


@kernel(inline=True)
def _piece_store(out, i, v):
    t = v * 2.0
    out[i] = t


@kernel(inline=True)
def _piece_early(x):
    if x > 0.0:
        return x
    return -x


@kernel(inline=True)
def _piece_global(x):
    return x * GAIN


@kernel
def _spliced_caller(x, out):
    t = 10.0
    a, b = _piece_scale(x, t)
    _piece_store(out, 0, a)
    c = _piece_scale(b, 1.0)[0] + 0.0  # a call inside an expression: left to numba's inliner
    e = _piece_early(-c)  # a callee returning before its last statement: likewise
    GAIN = 5.0  # a local of the caller named like the global _piece_global reads: likewise
    d = _piece_global(e)
    return t, a, b, c, d, GAIN


def test_inline_kernels_of_the_same_module_are_spliced_into_their_caller():
    names = set(_spliced_caller.py_func.__code__.co_names)
    assert "_piece_store" not in names  # spliced
    # left as calls: inside an expression, returning early, reading a global the caller shadows
    assert {"_piece_scale", "_piece_early", "_piece_global"} <= names
    code = _spliced_caller.py_func.__code__
    assert any(v.startswith("_s") and v.endswith("_t") for v in code.co_varnames)  # the first call spliced
    out = np.zeros(1)
    want = (10.0, 20.0, 21.0, 21.0, 63.0, 5.0)  # the caller's t and GAIN untouched by the callees'
    assert _spliced_caller(2.0, out) == want and out[0] == 40.0
    out[0] = 0.0
    assert _spliced_caller.py_func(2.0, out) == want and out[0] == 40.0


_RHS_PARTS = ("rhs_environment", "rhs_mass", "rhs_forces", "rhs_tanks", "coupling_tanks", "coupling_solve",
              "rhs_tail")


def test_the_rhs_parts_are_kernels_llvm_inlines():
    # vehicle_rhs and the batch's vehicle_rhs_lanes call seven parts, each a kernel of its own
    # that LLVM inlines (numba compiles them separately: in two processes on a cold start,
    # docs/vehicle.md section 8, thirteenth pass); the same module's inline kernels the parts
    # call are spliced into them (other modules' ones, US76, slosh_accel_with, the shaped-tank
    # lookups, still go through numba's inliner)
    from delta_sim.dynamics import vehicle_rhs as R
    for name in _RHS_PARTS:
        opts = getattr(R, name).targetoptions
        assert opts.get("forceinline") is True and opts.get("_nrt") is False, name
    for root in (R.vehicle_rhs, R.vehicle_rhs_lanes):
        assert set(_RHS_PARTS) <= set(root.py_func.__code__.co_names), root
    src = Path(R.__file__).read_text()
    inline = {f.name for f in ast.parse(src).body if isinstance(f, ast.FunctionDef) and _jit._is_inline_kernel(f)}
    assert {"tank_forcing", "tank_coupling_add", "solve6_coupled", "load_system"} <= inline
    for name in _RHS_PARTS + ("vehicle_rhs", "vehicle_rhs_lanes"):
        assert not set(getattr(R, name).py_func.__code__.co_names) & inline, name


# a function LLVM would not inline by itself (~200 dependent operations: over its threshold)
_LLVM_PIECE = "def _llvm_piece(x, y):\n    a = x\n" + "".join(
    f"    a = (a * y + {k}.0) / (a + {k}.5)\n" for k in range(100)) + "    return a\n"
_NS: dict = {}
exec(_LLVM_PIECE, _NS)
_llvm_piece = _NS["_llvm_piece"]


def _llvm_caller(piece):
    def caller(x):
        return piece(x, 3.0) - piece(x, 5.0)
    return caller


def _calls_helper(helper):
    def piece(x):
        return helper(x, 3.0) + 1.0
    return piece


def test_the_callees_of_an_llvm_inline_kernel_are_not_forced_inline():
    """numba passes an unset ``forceinline`` down to the callees a kernel compiles first:
    :func:`kernel_options` sets it either way, so a helper compiled from inside an
    ``llvm_inline`` part is an ordinary function (fails when the option is left unset)."""
    from numba import njit
    from numba.core import types
    helper = njit(**dict(_jit.kernel_options(), cache=False))(_llvm_piece)
    piece = njit(**dict(_jit.kernel_options(llvm_inline=True), cache=False))(_calls_helper(helper))
    assert piece(2.0) == _llvm_piece(2.0, 3.0) + 1.0  # compiles the helper from inside the piece
    for disp, sig, forced in ((piece, (types.float64,), True), (helper, (types.float64, types.float64), False)):
        ir = disp.inspect_llvm(sig)
        attrs = {line.split("=")[0].strip(): line for line in ir.splitlines() if line.startswith("attributes #")}
        defs = [line for line in ir.splitlines() if line.startswith("define") and "cpython" not in line]
        groups = {tok for line in defs for tok in line.split() if tok.startswith("#")}
        assert any("alwaysinline" in attrs.get(f"attributes {g}", "") for g in groups) is forced, disp


def test_llvm_inline_kernels_are_compiled_alone_and_inlined_by_llvm():
    """``llvm_inline``: numba's ``forceinline``; the caller's optimised code calls nothing
    (compiled here without the cache: a cached library cannot be inspected)."""
    from numba import njit
    from numba.core import types
    with pytest.raises(ValueError, match="not both"):
        _jit.kernel_options(inline=True, llvm_inline=True)
    for forced in (True, False):
        opts = dict(_jit.kernel_options(llvm_inline=forced), cache=False)
        assert opts.get("forceinline", False) is forced
        piece = njit(**opts)(_llvm_piece)
        caller = njit(**dict(BASE_OPTIONS, cache=False))(_llvm_caller(piece))
        assert caller(2.0) == _llvm_caller(_llvm_piece)(2.0)
        ir = caller.inspect_llvm((types.float64,))
        body = ir[ir.index("define"):]
        calls_piece = any("call" in line and "_llvm_piece" in line for line in body.splitlines())
        assert calls_piece is not forced, forced


# what the splice must not do (found in review): a plain call is what it replaces

@kernel(inline=True)
def _piece_inc(x):
    return x + 1.0


@kernel
def _piece_dec(x):
    return x - 1.0


@kernel
def _shadowing_caller(_piece_inc, x):
    y = _piece_inc(x)  # the parameter, not the module's kernel
    return y


@kernel(inline=True)
def _piece_rebound(x):
    return x + 1.0


@kernel
def _rebound_caller(x):
    y = _piece_rebound(x)  # the module's last binding of the name: the one below
    return y


@kernel
def _piece_rebound(x):  # noqa: F811 (the rebinding is the point)
    return x * 100.0


@kernel(inline=True)
def _piece_double(x):
    x = x * 2.0
    return x


@kernel
def _prefixed_caller(x):
    _s1_x = 50.0  # named like a renamed local would be
    y = _piece_double(x)
    return y + _s1_x


@kernel
def _index_conditional(x, a, b, c):
    return x[0 if a * b + c >= 0.0 else 1]


@kernel
def _index_hoisted(x, a, b, c):
    t = a * b + c
    return x[0 if t >= 0.0 else 1]


def test_the_splice_replaces_only_what_a_call_would_reach():
    for run in (lambda f, *a: f(*a), lambda f, *a: f.py_func(*a)):
        assert run(_shadowing_caller, _piece_dec, 5.0) == 4.0
        assert run(_rebound_caller, 2.0) == 200.0
        assert run(_prefixed_caller, 3.0) == 56.0
    assert "_piece_rebound" in _rebound_caller.py_func.__code__.co_names
    assert "_piece_double" not in _prefixed_caller.py_func.__code__.co_names  # spliced, renamed apart
    # float arithmetic in an index's conditional is fused as anywhere else: 1 + 2^-30 times
    # 1 - 2^-30 is 1 - 2^-60 exactly, which rounds to 1.0 unfused
    x = np.array([10.0, 20.0])
    a, b, c = 1 + 2.0 ** -30, 1 - 2.0 ** -30, -1.0
    assert _index_conditional(x, a, b, c) == _index_hoisted(x, a, b, c) == 20.0
    assert _index_conditional.py_func(x, a, b, c) == 20.0
