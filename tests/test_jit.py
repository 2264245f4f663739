"""The package's one way of compiling (delta_sim._jit.kernel) and its safety rule.

A kernel compiled without a Python entry point (numba's ``no_cpython_wrapper``) crashes the
interpreter when plain Python calls it, so such kernels must be private and only compiled
code may call them: checked here over every source file of the project."""

import ast
import importlib
import pkgutil
from pathlib import Path

import pytest
from numba.core.registry import CPUDispatcher

import delta_sim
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
