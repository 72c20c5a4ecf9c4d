"""The package's imports run one way: base -> model -> symbolic (the derivation stage) -> evaluation -> api
-> derivations/ -> ledger -> apps, with no cycle.

Every ``import`` statement is read from the source (function-level ones too, since a
lazy import is still a dependency), so a module that reaches back up the chain fails
here even if it imports lazily to dodge a cycle at run time.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: Stage of each top-level part; a module may import its own stage or a lower one.
STAGES = {
    "sphsym.errors": 0, "sphsym.version": 0, "sphsym.progress": 0, "sphsym.executor": 0, "sphsym.deadline": 0,
    "sphsym.caches": 0,  # finds the caches of loaded modules through sys.modules; imports none of them
    "sphsym.model": 1,
    "sphsym.symbolic": 2,
    "sphsym.evaluation": 3,
    "sphsym.api": 4,
    "sphsym.derivations": 5,
    "sphsym.ledger": 6,
    "sphsym.apps": 7, "sphsym.benchmarks": 7,
    "sphsym": 8,  # the package face (__init__, __main__): imported by nobody inside
}


def _module_name(path: Path) -> str:
    rel = path.relative_to(ROOT).with_suffix("")
    parts = list(rel.parts)
    if parts[0] in ("derivations", "benchmarks"):  # installed as sphsym.derivations, sphsym.benchmarks
        parts.insert(0, "sphsym")
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _stage(module: str) -> int | None:
    best = None
    for prefix, stage in STAGES.items():
        if (module == prefix or module.startswith(prefix + ".")) and (best is None or len(prefix) > len(best[0])):
            best = (prefix, stage)
    return None if best is None else best[1]


def _imports(path: Path, module: str) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                target = ".".join([*base, node.module] if node.module else base)
            else:
                target = node.module or ""
            out.add(target)
            out |= {f"{target}.{a.name}" for a in node.names}  # "from pkg import module"
    return {m for m in out if _stage(m) is not None}


def _graph() -> dict[str, set[str]]:
    files = [*ROOT.joinpath("sphsym").rglob("*.py"), *ROOT.joinpath("derivations").glob("*.py"),
             *ROOT.joinpath("benchmarks").glob("*.py")]
    modules = {_module_name(p): p for p in files}
    graph = {}
    for name, path in modules.items():
        deps = set()
        for target in _imports(path, name):
            # Resolve "pkg.attr" to the deepest module that exists.
            while target and target not in modules:
                target = target.rpartition(".")[0]
            if target and target != name:
                deps.add(target)
        graph[name] = deps
    return graph


GRAPH = _graph()


def test_the_walk_sees_the_package():
    assert "sphsym.api.quantities" in GRAPH and "sphsym.model.shape" in GRAPH["sphsym.symbolic.integrand"]


@pytest.mark.parametrize("module", sorted(GRAPH))
def test_no_upward_import(module):
    mine = _stage(module)
    upward = sorted(d for d in GRAPH[module] if _stage(d) > mine)
    assert not upward, f"{module} (stage {mine}) imports {upward} from a higher stage"


def test_no_import_of_the_package_face_from_inside():
    inside = [m for m, deps in GRAPH.items() if m not in ("sphsym", "sphsym.__main__") and "sphsym" in deps]
    assert not inside, f"these import the package face: {inside}"


def test_no_import_cycle():
    state: dict[str, int] = {}
    path: list[str] = []

    def visit(node: str) -> None:
        state[node] = 1
        path.append(node)
        for dep in sorted(GRAPH.get(node, ())):
            if state.get(dep) == 1:
                cycle = path[path.index(dep):] + [dep]
                raise AssertionError("import cycle: " + " -> ".join(cycle))
            if dep not in state:
                visit(dep)
        path.pop()
        state[node] = 2

    for node in sorted(GRAPH):
        if node not in state:
            visit(node)


#: An edit of sys.path: a method that changes it, an assignment to it or to a slice of it.
_SYS_PATH_EDIT = re.compile(r"sys\.path\s*(\.\s*(insert|append|extend|remove|pop|clear)\b|\[[^\]]*\]\s*=[^=]|"
                            r"[+\-]?=[^=])")


def test_no_sys_path_edits():
    """No module changes sys.path (reading it, as the cache key's version lookup does, is no edit)."""
    for edit in ("sys.path.insert(0, 'x')", "sys.path.append(p)", "sys.path = []", "sys.path += ['x']",
                 "sys.path[:0] = ['x']"):
        assert _SYS_PATH_EDIT.search(edit), edit
    assert not _SYS_PATH_EDIT.search("for entry in sys.path:") and not _SYS_PATH_EDIT.search("sys.path == x")
    offenders = [str(p.relative_to(ROOT)) for p in ROOT.joinpath("sphsym").rglob("*.py")
                 if _SYS_PATH_EDIT.search(p.read_text(encoding="utf-8"))]
    assert not offenders


def test_the_wheel_installs_nothing_outside_the_sphsym_namespace(tmp_path):
    """derivations/ and benchmarks/ ship as sphsym.derivations and sphsym.benchmarks (setuptools
    package-dir), so site-packages gets one top-level name: a generic 'derivations' package
    would shadow, or be shadowed by, another project's."""
    import subprocess
    import sys
    import zipfile

    done = subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "--disable-pip-version-check",
                           "-w", str(tmp_path), str(ROOT)], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    (wheel,) = tmp_path.glob("*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    top = {n.split("/")[0] for n in names if not n.split("/")[0].endswith(".dist-info")}
    assert top == {"sphsym"}, top
    assert "sphsym/derivations/ledger.toml" in names and "sphsym/benchmarks/speed.py" in names
