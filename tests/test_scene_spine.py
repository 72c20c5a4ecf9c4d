"""Issue 26, the scene part: the api loads and runs a scene, the apps only write; the command line is
a table of commands; the walk of ``sphsym run`` in docs/architecture.md names real functions."""

from __future__ import annotations

import ast
import importlib
import re
import subprocess
import sys
from pathlib import Path

import pytest

from sphsym.api import scene as scenes
from sphsym.apps import cli
from sphsym.errors import InputError
from sphsym.evaluation import quadrature

ROOT = Path(__file__).resolve().parents[1]


def _imported(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module:
            names |= {node.module, *(f"{node.module}.{a.name}" for a in node.names)}
        elif isinstance(node, ast.Import):
            names |= {a.name for a in node.names}
    return names


@pytest.mark.parametrize("module", ["sphsym/apps/scenes.py", "sphsym/apps/cli.py",
                                    *sorted(str(p.relative_to(ROOT)) for p in (ROOT / "sphsym/apps/commands").glob("*.py"))])
def test_the_apps_scene_writers_and_commands_evaluate_nothing(module):
    """No engine Point, no quantity registry, no lower stage: what they print comes from the api."""
    imported = _imported(ROOT / module)
    forbidden = {"sphsym.api.engine", "sphsym.api.engine.Point", "sphsym.api.quantities.BY_FAMILY"}
    assert not imported & forbidden, (module, imported & forbidden)
    assert not [m for m in imported if m.startswith(("sphsym.symbolic", "sphsym.evaluation"))], module


@pytest.mark.parametrize("module", ["sphsym/apps/cli.py", "sphsym/apps/scenes.py", "sphsym/api/scene.py",
                                    "sphsym/api/scene_file.py",
                                    *sorted(str(p.relative_to(ROOT)) for p in (ROOT / "sphsym/apps/commands").glob("*.py"))])
def test_the_moved_modules_are_under_600_lines(module):
    assert len((ROOT / module).read_text(encoding="utf-8").splitlines()) <= 600, module


def test_every_command_of_the_parser_is_in_the_table_and_resolves():
    parser = cli._parser(full_help=False)
    sub = next(a for a in parser._actions if a.dest == "command")
    assert set(sub.choices) == set(cli.COMMANDS)
    for name, (module, function) in cli.COMMANDS.items():
        assert callable(getattr(importlib.import_module(f"sphsym.apps.commands.{module}"), function)), name


def test_the_run_walk_in_the_architecture_names_real_functions():
    """Each `module.function` named in the walk's steps exists; there are at most 15 steps."""
    text = (ROOT / "docs" / "architecture.md").read_text(encoding="utf-8")
    walk = text[text.index("## The walk of `sphsym run"):]
    walk = walk[:walk.index("\n\n", walk.index("\n1. "))]
    steps = re.findall(r"^\d+\. ", walk, flags=re.M)
    assert 8 <= len(steps) <= 15
    modules = {"cli": "sphsym.apps.cli", "apps.scenes": "sphsym.apps.scenes", "api.scene": "sphsym.api.scene",
               "scene_file": "sphsym.api.scene_file", "sphsym.api.scene": "sphsym.api.scene",
               "sphsym.apps.cli": "sphsym.apps.cli", "sphsym.apps.commands.run": "sphsym.apps.commands.run",
               "cost": "sphsym.api.cost", "deadline": "sphsym.deadline", "consistency": "sphsym.api.consistency",
               "engine": "sphsym.api.engine", "figures": "sphsym.apps.figures", "outputs": "sphsym.apps.outputs",
               "particles": "sphsym.api.particles", "Scene": "sphsym.api.scene.Scene"}
    named = re.findall(r"`((?:[a-z_]+\.)*[A-Za-z_]+)\.([a-z_]+)\(", walk)
    assert len(named) >= 10
    for owner, function in named:
        target = modules[owner]
        if target.endswith(".Scene"):
            assert hasattr(scenes.Scene, function), (owner, function)
        else:
            assert hasattr(importlib.import_module(target), function), (owner, function)
    for bare in ("_point_rows", "_pair_rows", "_particle_rows", "compute", "load_data", "plan", "run", "missing"):
        assert bare in walk


def test_run_refuses_beyond_the_budget_before_any_work(monkeypatch):
    scene = scenes.load(str(ROOT / "scenes" / "fig2.toml"))
    monkeypatch.setattr(scenes, "compute", lambda *a, **k: pytest.fail("computed past a refusal"))
    with pytest.raises(InputError, match="budget"):
        scenes.run(scene, 0.001)


def test_a_scene_solves_each_gauss_legendre_grid_once(monkeypatch):
    """The 2-D rule's nodes are an eigenvalue problem per size: a phi-dependent scene with many
    integrals solves each size once (it solved one per integral: 12 of the kernel scene's 32 s)."""
    import numpy as np

    calls = []
    real = np.polynomial.legendre.leggauss
    monkeypatch.setattr(np.polynomial.legendre, "leggauss", lambda n: calls.append(n) or real(n))
    quadrature.gauss_legendre.cache_clear()
    scene = scenes.load_data({"name": "egg", "conventions": ["consistent", "chain-volume-full"],
                              "components": ["x", "y", "z"], "quantities": ["zeroth", "first"], "digits": 6,
                              "shape": {"h": "h0*(1+0.15*sin(theta)**2*cos(2*phi))"}}, "<dict>", ROOT)
    rows = scenes.compute(scene, workers=1)
    assert sum(r.value != "" for r in rows) >= 12
    assert len(calls) == len(set(calls)), calls
    nodes, _ = quadrature.gauss_legendre(24)
    assert not nodes.flags.writeable


def test_the_top_help_imports_no_sympy_and_a_command_help_lists_the_registries():
    code = ("import sys\nfrom sphsym.apps.cli import main\ntry:\n    main(['--help'])\nexcept SystemExit:\n    pass\n"
            "print(sorted(m for m in ('sympy', 'numpy', 'matplotlib') if m in sys.modules))\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip().splitlines()[-1] == "[]", done.stdout
    done = subprocess.run([sys.executable, "-m", "sphsym", "value", "--help"], capture_output=True, text=True)
    assert done.returncode == 0 and "dvz" in done.stdout and "quad-arb" in done.stdout, done.stdout


def test_export_kernel_takes_a_scene_with_another_profile(tmp_path, capsys):
    """--scene with --profile exited 70 (a missing scenes.replace): the profile replaces the scene's."""
    out = tmp_path / "k.c"
    status = cli.main(["export-kernel", str(ROOT / "scenes" / "kernel-triaxial.toml"), "--profile",
                       "wendland-c2", "--lang", "c", "--out", str(out)])
    assert status == 0, capsys.readouterr().err
    assert "wendland-c2" in out.read_text()


def test_a_scenes_rows_are_frozen_and_hold_every_string_the_writers_print():
    """compute returns frozen Rows, each value rendered to the digits its bound certifies and its momentum
    judged once, in the api; the table writes exactly their columns (the writers only read them)."""
    import csv
    import dataclasses

    from sphsym.apps import scenes as writers
    from sphsym.evaluation import estimate

    scene = scenes.load_data({"name": "rows", "conventions": ["consistent", "paper"], "components": ["x", "z"],
                              "quantities": ["dv", "S"], "digits": 8,
                              "shape": {"preset": "paper-ellipsoid", "parameters": {"omega": "2"}}}, "<dict>", ROOT)
    rows = scenes.compute(scene, workers=1)
    assert len(rows) == 8 and all(isinstance(r, scenes.Row) for r in rows)
    with pytest.raises(dataclasses.FrozenInstanceError):
        rows[0].value = "1"  # type: ignore[misc]
    for r in rows:
        assert r.estimate is not None and not r.missing
        assert (r.value, r.error_bound) == estimate.render(r.estimate, scene.digits)[:2], r
    momentum = {(r.quantity, r.convention): r.momentum for r in rows}
    assert momentum == {("dv", "consistent"): "satisfied", ("dv", "paper"): "violated", ("S", "consistent"): "",
                        ("S", "paper"): ""}
    body = list(csv.reader(ln for ln in writers.csv_text(scene, rows, "sphsym run rows").splitlines()
                           if not ln.startswith("#")))
    assert [dict(zip(body[0], cells)) for cells in body[1:]] == [
        {k: str(r.columns[k]) for k in body[0]} for r in rows]
