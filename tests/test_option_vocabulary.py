"""One option vocabulary (issue 27), walked over every subcommand the parser has:

* ``--json`` is a flag, and stdout then holds one JSON document and nothing else;
* ``--out FILE --format F`` writes FILE in F, for every F the command offers (and the suffix
  alone picks the format);
* SCENE positional and ``--scene SCENE`` give the same bytes, and both at once is one line, exit 2;
* an option that did nothing (``--recompute``) is refused with one line saying it is gone.

The subcommands come from the parser itself: a new one fails :func:`test_every_subcommand_is_walked`
until it has a cheap invocation here.  The work behind the slow commands (the ledger, the bench, the
profile table) is replaced by a small stand-in, and the rest (lattice sums, conservation, kernel
verdicts, exported code) is computed once per argument list: what is tested is the options'
plumbing, which is the same whatever the work computes (an option that reached the work would
change its arguments, and be computed anew).
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import re
from pathlib import Path

import inprocess
import pytest

from sphsym.apps import options
from sphsym.apps.cli import _parser

KERNEL_SCENE = """name = "k"
conventions = ["consistent"]
components = ["x"]
quantities = ["normalisation"]
digits = 5
[shape]
preset = "triaxial"
parameters = { chi_x = "1", chi_y = "1", chi_z = "2" }
"""
POINT_SCENE = """name = "r"
conventions = ["consistent"]
components = ["x"]
digits = 5
[shape]
preset = "paper-ellipsoid"
parameters = { omega = "2" }
"""
PARTICLE_SCENE = """[particles]
lattice = ["sc"]
conventions = ["chain-volume-ratio"]
omega = "2"
h_ratios = [1, 2, 3]
sigmas = [0.02]
realisations = 2
noise_h = 1
noise_lattice = "sc"
"""

#: A cheap invocation of every subcommand: (argv with SCENE where the scene goes, the scene's text or None).
CHEAP = {
    "value": (["value", "dvx", "SCENE", "--digits", "5"], POINT_SCENE),
    "roots": (["roots", "SCENE", "--digits", "5"], POINT_SCENE),
    "table": (["table", "SCENE", "--quantity", "dvx", "--omega", "2", "--digits", "5"], POINT_SCENE),
    "run": (["run", "SCENE"], POINT_SCENE),
    "check-kernel": (["check-kernel", "SCENE", "--figure", "none"], KERNEL_SCENE),
    "export-kernel": (["export-kernel", "SCENE", "--lang", "c", "--out", "-"], POINT_SCENE),
    "lattice": (["lattice", "SCENE", "--out", "OUTDIR"], PARTICLE_SCENE),
    "conservation": (["conservation", "--lattice", "sc", "--figure", "none"], None),
    "profiles": (["profiles"], None),
    "check": (["check", "--quiet"], None),
    "show": (["show", "eq4"], None),
    "cache": (["cache", "path"], None),
    "bench": (["bench", "--quick", "--out", "OUTDIR"], None),
    "report": (["report", "--out", "OUTDIR", "--no-pdf"], None),
}


def _subcommands() -> dict[str, argparse.ArgumentParser]:
    sub = next(a for a in _parser()._actions if isinstance(a, argparse._SubParsersAction))
    return dict(sub.choices)


def _option(command: str, flag: str) -> argparse.Action | None:
    return next((a for a in _subcommands()[command]._actions if flag in a.option_strings), None)


def _memoised(module, name: str) -> object:
    """``module.name`` computed once per argument list in this session: the real function runs for
    each new list (so an option that reached the work, and changed its arguments, is computed anew),
    and a later call with the same arguments gets the same result."""
    real, memo = getattr(module, name), _MEMO.setdefault(f"{module.__name__}.{name}", {})

    def cached(*a, **k):
        key = repr((a, sorted(k.items())))
        if key not in memo:
            memo[key] = real(*a, **k)
        return memo[key]
    return cached


def _few_checks() -> list:
    """The first three checks of the ledger's first group, computed once per session (the stand-in
    for the ledger: check and report only render what the ledger returns)."""
    if "few" not in _MEMO:
        from sphsym.ledger import run as ledger

        first = ledger.check_factories()[0][1]
        _MEMO["few"] = list(first())[:3]
    return _MEMO["few"]


@pytest.fixture(autouse=True)
def small_work(monkeypatch):
    """The slow commands' work, small: a few checks of the first group (computed on first use), an
    empty bench and profile table; the lattice sums, the conservation measurement, the kernel
    verdicts and the exported code computed once per argument list (the figures are still drawn,
    every output still rendered and written by the command)."""
    from sphsym.api import scene as scenes_api
    from sphsym.apps import particles, profile_dependence
    from sphsym.apps.commands import kernels
    from sphsym.ledger import run as ledger

    monkeypatch.setattr(ledger, "run", lambda **_: _few_checks())
    monkeypatch.setattr(profile_dependence, "table", lambda: [])
    for module, name in ((particles, "convergence"), (particles, "noise"), (scenes_api, "kernel_check"),
                         (kernels, "export_kernel"), (kernels, "measure")):
        monkeypatch.setattr(module, name, _memoised(module, name))

    class Bench:
        run = staticmethod(lambda quick: {"rows": []})
        markdown = staticmethod(lambda report: "# bench\n")
        to_json = staticmethod(lambda report: json.dumps(report) + "\n")
        pareto_plot = staticmethod(lambda report, path: True)

    monkeypatch.setattr("sphsym.apps.bench.load", lambda: Bench)


_MEMO: dict = {}


def _argv(command: str, tmp_path: Path, *, scene_as: str = "positional") -> list[str]:
    argv, text = CHEAP[command]
    out = []
    for word in argv:
        if word == "SCENE":
            scene = tmp_path / f"{command}.toml"
            scene.write_text(text)
            out += [str(scene)] if scene_as == "positional" else ["--scene", str(scene)]
        elif word == "OUTDIR":
            (tmp_path / "out").mkdir(exist_ok=True)
            out.append(str(tmp_path / "out"))
        else:
            out.append(word)
    return out


def _run(capsys, argv: list[str]) -> tuple[int, str, str]:
    """(status, stdout, stderr) of the command run in this process, as the other output tests run it
    (tests/inprocess.py: file descriptors captured, a crash is status 1 with its traceback)."""
    done = inprocess.sphsym(*argv)
    return done.returncode, done.stdout, done.stderr


def test_every_subcommand_is_walked():
    assert set(_subcommands()) == set(CHEAP), "give every new subcommand a cheap invocation in CHEAP"


@pytest.mark.parametrize("command", sorted(CHEAP))
def test_the_vocabulary_is_the_same_in_every_parser(command):
    """--json a flag; --format from the registry with --out beside it; --scene beside a positional SCENE."""
    parser = _subcommands()[command]
    json_option, fmt, scene = _option(command, "--json"), _option(command, "--format"), _option(command, "--scene")
    if json_option is not None:
        assert json_option.nargs == 0, f"{command} --json takes a value; it is a flag (JSON on stdout)"
    if fmt is not None:
        assert set(fmt.choices) <= set(options.FORMATS) and _option(command, "--out") is not None
    positional = [a.dest for a in parser._actions if not a.option_strings]
    assert (scene is not None) == ("scene_file" in positional), command
    assert ("SCENE" in CHEAP[command][0]) == (scene is not None), command


@pytest.mark.parametrize("command", sorted(c for c in CHEAP if _option(c, "--json") is not None))
def test_json_is_one_document_on_stdout_and_nothing_else(command, tmp_path, capsys):
    status, out, err = _run(capsys, [*_argv(command, tmp_path), "--json"])
    assert status in (0, 1), err  # 1: a kernel verdict that fails, the JSON still written
    json.loads(out)  # the whole of stdout: one document


def _formats() -> list:
    return [pytest.param(c, f, id=f"{c}-{f}") for c in sorted(CHEAP) if (o := _option(c, "--format"))
            for f in o.choices]


def _parses(fmt: str, text: str) -> None:
    if fmt == "json":
        json.loads(text)
    elif fmt == "csv":
        rows = list(csv.reader(line for line in io.StringIO(text) if not line.startswith("#")))
        assert rows and len(rows[0]) > 1, text[:200]
    elif fmt == "markdown":
        assert text.startswith("#") and "|" in text, text[:200]
    else:
        assert text.strip(), fmt


@pytest.mark.parametrize("command, fmt", _formats())
def test_out_and_format_write_the_named_file_in_that_format(command, fmt, tmp_path, capsys):
    target = tmp_path / "written.data"  # a suffix that implies nothing: --format decides
    status, out, err = _run(capsys, [*_argv(command, tmp_path), "--out", str(target), "--format", fmt])
    assert status in (0, 1), err
    _parses(fmt, target.read_text())
    by_suffix = tmp_path / f"by-suffix{options.FORMATS[fmt][0]}"  # and the suffix alone picks the format
    status, _, err = _run(capsys, [*_argv(command, tmp_path), "--out", str(by_suffix)])
    assert status in (0, 1), err
    _parses(fmt, by_suffix.read_text())


@pytest.mark.parametrize("command", sorted(c for c in CHEAP if _option(c, "--scene") is not None))
def test_scene_positional_and_alias_are_the_same_and_both_are_refused(command, tmp_path, capsys):
    first = _run(capsys, _argv(command, tmp_path))
    alias = _run(capsys, _argv(command, tmp_path, scene_as="alias"))
    assert first[0] in (0, 1) and first[:2] == alias[:2], (first, alias)
    both = [*_argv(command, tmp_path), "--scene", str(tmp_path / f"{command}.toml")]
    status, out, err = _run(capsys, both)
    assert status == 2 and out == "" and err.count("\n") == 1 and "give the scene once" in err, err


@pytest.mark.parametrize("command", ["check", "report"])
def test_an_option_that_did_nothing_is_refused_as_gone(command, tmp_path, capsys):
    status, out, err = _run(capsys, [*_argv(command, tmp_path), "--recompute"])
    assert status == 2 and out == "" and err.count("\n") == 1 and "--recompute is gone" in err, err


def test_show_lists_the_accepted_ids(capsys):
    from sphsym.ledger.run import recorded

    status, _, err = _run(capsys, ["show", "eq99"])
    assert status == 2 and err.count("\n") == 1
    listed = err.split("accepted: ", 1)[1].strip()
    named = set()
    for item in re.split(r",\s*(?![^{]*\})", listed):  # commas outside braces
        if m := re.fullmatch(r"eq(\d+)\.\.eq(\d+)", item):
            named |= {f"eq{n}" for n in range(int(m[1]), int(m[2]) + 1)}
        elif m := re.fullmatch(r"([\w]+)\.\{(.*)\}", item):
            named |= {f"{m[1]}.{tail}" for tail in m[2].split(",")}
        else:
            named.add(item)
    assert named == set(recorded()), named ^ set(recorded())


def test_run_without_out_prints_its_table_and_names_what_it_skipped(tmp_path, capsys):
    scene = tmp_path / "s.toml"
    scene.write_text(POINT_SCENE.replace('omega = "2"', 'omega = ["1", "2"]') + '[outputs]\nfigure = "f.png"\n')
    status, out, err = _run(capsys, ["run", str(scene)])
    assert status == 0 and "omega,convention" in out and "skipped the scene's figure" in err, err


def test_check_kernel_keeps_one_format_on_stdout(tmp_path, capsys):
    argv = _argv("check-kernel", tmp_path)
    _, human, _ = _run(capsys, argv)
    assert "verdict" in human and not human.startswith("#")
    _, machine, _ = _run(capsys, [*argv, "--format", "csv"])
    assert machine.startswith("# generator") and "verdict" not in machine.split("\n", 1)[0]
    _, beside, _ = _run(capsys, [*argv, "--out", str(tmp_path / "k.csv")])
    assert beside == human and (tmp_path / "k.csv").read_text().startswith("# generator")


def test_lattice_brackets_an_order_the_fit_does_not_support(tmp_path, capsys):
    """Two points from h0/dx = 2 on (the scene's 2, 3): too few for an order, so it is printed in
    brackets, as the README's table prints it."""
    status, out, err = _run(capsys, _argv("lattice", tmp_path))
    assert status == 0, err
    assert re.search(r"order \((-?[0-9.]+|nan)\)", out) and not re.search(r"order [0-9]", out), out
