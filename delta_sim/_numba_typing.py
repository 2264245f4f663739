"""Memoised numba type resolution of the plain arithmetic, comparison and indexing operators.

Why: numba types every ``a * b`` of a compiled function from scratch. It walks all templates
registered for ``operator.mul`` (some thirty) and applies each until one fits; numpy's
ufunc template, tried early, matches a whole ufunc loop before it notices that no operand
is an array. Our kernels are long scalar formulas, so this repeated search was about a
quarter of a cold start's compilation (measured: 3.4 s of the 12.8 s first ``simulate`` on
a slow box; 6,562 of the 6,740 operator resolutions of a cold ``delta-sim fly`` are repeats).

What: :func:`install` wraps numba's ``BaseFunction.get_call_type`` with a dictionary from
(function type, typing context, argument types) to the signature numba returned the first
time, for the operators and builtins in :data:`OPERATORS` when every argument is a number,
a boolean, an integer literal, an array or a tuple of numbers (a multi-dimensional index),
and there are no keyword arguments. The resolution is a
deterministic function of exactly that key: numba's types are interned and immutable, a
function type's templates are part of its identity (registering a new overload makes a new
function type, which misses the memo), and only successful resolutions are stored (a
failure raises as before). The first, real resolution also records numba's
implementation key on the function type, which lowering reads later; hits return the same
signature object, so they find it.

Safety: ``tests/test_numba_typing.py`` replays every stored entry through numba's own
resolution and compares, and checks that compiled code is identical with and without the
memo. Applied only to the numba versions listed in :data:`TESTED_NUMBA` (elsewhere numba
runs unmodified, only slower); ``DELTA_SIM_NUMBA_TYPING_MEMO=0`` switches it off.
"""

from __future__ import annotations

import operator
import os

import numba
from numba.core import types
from numba.core.types import functions as _functions

#: numba (major, minor) versions whose ``BaseFunction.get_call_type`` this was checked against
TESTED_NUMBA = ((0, 59), (0, 60), (0, 61), (0, 62), (0, 63), (0, 64), (0, 65), (0, 66), (0, 67),
                (0, 68))

OPERATORS = frozenset({
    operator.add, operator.sub, operator.mul, operator.truediv, operator.floordiv, operator.mod,
    operator.pow, operator.neg, operator.pos, operator.not_,
    operator.lt, operator.le, operator.gt, operator.ge, operator.eq, operator.ne,
    operator.iadd, operator.isub, operator.imul, operator.itruediv,
    operator.getitem, operator.setitem,
    bool, int, float, abs, min, max,
})

_SCALAR = (types.Float, types.Integer, types.Boolean, types.IntegerLiteral, types.BooleanLiteral)
_SIMPLE = _SCALAR + (types.Array,)


def _simple(t) -> bool:
    """A number, boolean, integer literal, array, or a tuple of numbers (a 2-D index)."""
    return isinstance(t, _SIMPLE) or (isinstance(t, types.BaseTuple) and all(isinstance(e, _SCALAR) for e in t))

_original = None
memo: dict = {}
stats = {"hits": 0, "misses": 0}


def _version_ok() -> bool:
    try:
        major, minor = (int(p) for p in numba.__version__.split(".")[:2])
    except ValueError:
        return False
    return (major, minor) in TESTED_NUMBA


def _memoisable(fnty, args, kws) -> bool:
    if kws or not all(_simple(a) for a in args):
        return False
    try:
        return fnty.typing_key in OPERATORS
    except TypeError:  # an unhashable typing key: not one of ours
        return False


def _get_call_type(self, context, args, kws):
    if not _memoisable(self, args, kws):
        return _original(self, context, args, kws)
    key = (self, context, tuple(args))
    sig = memo.get(key)
    if sig is not None:
        stats["hits"] += 1
        return sig
    sig = _original(self, context, args, kws)
    stats["misses"] += 1
    if sig is not None:
        memo[key] = sig
    return sig


def install() -> bool:
    """Install the memo (idempotent). False when switched off or numba's version is untested."""
    global _original
    if _original is not None:
        return True
    if os.environ.get("DELTA_SIM_NUMBA_TYPING_MEMO", "1") == "0" or not _version_ok():
        return False
    _original = _functions.BaseFunction.get_call_type
    _functions.BaseFunction.get_call_type = _get_call_type
    return True


def installed() -> bool:
    return _original is not None


def replay() -> int:
    """Re-resolve every stored entry with numba's own resolution; raise if any differs.

    Returns the number of entries checked (for the tests)."""
    if _original is None:
        return 0
    for (fnty, context, args), sig in list(memo.items()):
        fresh = _original(fnty, context, args, {})
        if fresh != sig:
            raise AssertionError(f"memoised {fnty.typing_key}{args} -> {sig}, numba gives {fresh}")
    return len(memo)
