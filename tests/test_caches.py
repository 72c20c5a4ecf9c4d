"""One sphsym.clear_caches() empties every in-memory cache (issue 26), counted, and the answers after
it are the answers before."""

from __future__ import annotations

import ast
import importlib
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

import sphsym
from sphsym.caches import MEMOS, _cached_functions

PACKAGE = Path(sphsym.__file__).parent
#: Module-level empty containers that are not memos, and why (everything else must be in MEMOS).
NOT_MEMOS = {
    ("sphsym.symbolic.cache", "_warned"): "which folders and entries were named on stderr (warn once)",
    ("sphsym.symbolic.store", "_VERIFIERS"): "the registry of independent re-checks, filled at import",
    ("sphsym.api.scene_file", "SCENE_QUANTITIES"): "the scene quantity registry, filled at import",
}
CACHE_DECORATORS = {"lru_cache", "cache"}


def _modules() -> dict[str, ast.Module]:
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        out[name] = ast.parse(path.read_text())
    return out


def _is_cache(decorator: ast.expr) -> bool:
    target = decorator.func if isinstance(decorator, ast.Call) else decorator
    return (target.attr if isinstance(target, ast.Attribute) else getattr(target, "id", None)) in CACHE_DECORATORS


def _empty_container(node: ast.expr | None) -> bool:
    if isinstance(node, (ast.Dict, ast.List, ast.Set)):
        return not getattr(node, "keys", None) and not getattr(node, "elts", None)
    return isinstance(node, ast.Call) and getattr(node.func, "id", None) in ("dict", "set", "list") and not node.args


def _declared_caches() -> tuple[set[tuple[str, str]], list[str]]:
    """(module, qualname) of every lru_cache at module or class level; nested ones (unreachable)."""
    found, nested = set(), []
    for module, tree in _modules().items():
        for node in tree.body:
            bodies = [(node.name + ".", node.body)] if isinstance(node, ast.ClassDef) else [("", [node])]
            for prefix, body in bodies:
                for fn in body:
                    if isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
                        if any(_is_cache(d) for d in fn.decorator_list):
                            found.add((module, prefix + fn.name))
                        nested += [f"{module}.{prefix}{fn.name}.{inner.name}" for inner in ast.walk(fn)
                                   if inner is not fn and isinstance(inner, (ast.FunctionDef, ast.AsyncFunctionDef))
                                   and any(_is_cache(d) for d in inner.decorator_list)]
    return found, nested


def test_every_lru_cache_of_the_source_is_found_by_clear_caches():
    declared, nested = _declared_caches()
    assert len(declared) > 20, declared  # the walk sees the package's caches (no empty comparison)
    assert not nested, f"an lru_cache inside a function is out of clear_caches' reach: {nested}"
    for module in {m for m, _ in declared}:
        importlib.import_module(module)
    found = {(fn.__module__, fn.__qualname__) for fn in _cached_functions()}
    assert declared <= found, declared - found


def test_every_module_level_memo_is_listed():
    containers = {(module, target.id) for module, tree in _modules().items() for node in tree.body
                  if isinstance(node, (ast.Assign, ast.AnnAssign)) and _empty_container(node.value)
                  for target in (node.targets if isinstance(node, ast.Assign) else [node.target])
                  if isinstance(target, ast.Name)}
    listed = {(module, name) for module, names in MEMOS.items() for name in names}
    assert len(containers) >= len(listed) > 5
    assert containers - set(NOT_MEMOS) == listed, (containers - set(NOT_MEMOS) ^ listed)


def _plant(memo: dict | set | list) -> None:
    """One entry in a memo of any of the three kinds, for clear_caches to remove."""
    if isinstance(memo, dict):
        memo[("planted",)] = None
    elif isinstance(memo, set):
        memo.add(("planted",))
    else:
        memo.append(None)


@pytest.mark.parametrize("module, names", sorted(MEMOS.items()))
def test_every_listed_memo_exists_and_is_emptied(module, names):
    mod = importlib.import_module(module)
    for name in names:
        _plant(getattr(mod, name))
    assert sphsym.cache_entries() >= len(names)
    sphsym.clear_caches()
    assert [len(getattr(mod, name)) for name in names] == [0] * len(names)


def test_clear_caches_empties_every_cache_and_changes_no_answer():
    before = sphsym.value("dvz", "2", digits=20, profile="wendland-c2", convention="consistent")
    grad = sphsym.kernel_gradient(shape="sphere")(np.array([[0.4, 0.1, -0.2]]))
    verdict = sphsym.check_kernel(sphsym.make_setting(convention="chain-det-full"), {"omega": Fraction(2)},
                                  lattices=())
    assert sphsym.cache_entries() > 0
    freed = sphsym.clear_caches()
    assert freed > 0 and sphsym.cache_entries() == 0
    assert all(fn.cache_info().currsize == 0 for fn in _cached_functions())
    assert sphsym.value("dvz", "2", digits=20, profile="wendland-c2", convention="consistent") == before
    assert np.array_equal(sphsym.kernel_gradient(shape="sphere")(np.array([[0.4, 0.1, -0.2]])), grad)
    assert sphsym.check_kernel(sphsym.make_setting(convention="chain-det-full"), {"omega": Fraction(2)},
                               lattices=()).summary == verdict.summary
