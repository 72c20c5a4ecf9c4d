"""The claims ledger: every checked equation and claim, its two verdicts and evidence.

The recorded (step, exact) pairs live in ``derivations/ledger.toml``; the checks that
produce the evidence live in ``derivations/section*.py``.  ``run`` executes the checks
and compares each computed pair with the recorded one, so a change in the engine that
moves a verdict fails ``sphsym check``.
"""

from __future__ import annotations

import hashlib
import importlib
import re
import tomllib
from collections.abc import Callable, Iterable
from pathlib import Path

import sphsym.derivations as derivations
from sphsym.api.checks import Check
from sphsym.executor import pool
from sphsym.progress import Progress
from sphsym.symbolic.cache import source_hash

SECTIONS = ("sphsym.derivations.section2", "sphsym.derivations.section3", "sphsym.derivations.section4",
            "sphsym.derivations.section5")


def ledger_path() -> Path:
    return Path(derivations.__file__).with_name("ledger.toml")


def recorded() -> dict[str, dict]:
    with open(ledger_path(), "rb") as fh:
        return tomllib.load(fh)


def recorded_pair(entry: dict | None) -> dict[str, str] | None:
    """The (step, exact) pair of one ledger entry; None unless both are recorded."""
    if not entry or "step" not in entry or "exact" not in entry:
        return None
    return {"step": entry["step"], "exact": entry["exact"]}


def _sections() -> list:
    return [importlib.import_module(name) for name in SECTIONS]


def check_factories() -> list[tuple[str, Callable[[], Iterable[Check]]]]:
    """(name, factory) for every group of checks, in the paper's order."""
    out = []
    for module in _sections():
        for name, fn in module.CHECKS:
            out.append((f"{module.__name__.split('.')[-1]}.{name}", fn))
    return out


def _inputs_hash() -> str:
    """What a group of checks depends on: derivations/, the whole package and the libraries
    (kept for callers that key their own results by it; the groups themselves are not cached)."""
    h = hashlib.sha256()
    for path in sorted(ledger_path().parent.glob("*.py")):
        h.update(path.name.encode() + path.read_bytes())
    h.update(source_hash(("",)).encode())  # a check may use any part of the package
    return h.hexdigest()


#: Groups computed in this process, by name: reused within the process when ``reuse`` (nothing
#: is read from disk; a process trusts only its own work).
_COMPUTED: dict[str, list[Check]] = {}


#: Seconds each group took in a cold run (measured, docs/benchmarks.md): a pool starts the
#: longest first so the two cores finish together; a group not listed counts as short.
_COST = {"section3.eq20": 45, "section3.omega1": 31, "section2.spherical": 27, "section3.eq21": 19,
         "section5.evenness": 18, "section3.limits": 16, "section2.eq11": 9, "section4.eq28-29": 7}


def _group(name: str) -> tuple[str, list[Check]]:
    """One group computed in a pool's worker: its checks, evidence and all, are computed in
    this run (by the worker that returns them), never read from disk."""
    factory = dict(check_factories())[name]
    return name, list(factory())


def _compute(names: list[str], workers: int, progress: bool | None) -> None:
    """Fill _COMPUTED for ``names`` on ``workers`` processes (the package's pool), the longest first."""
    order = sorted(names, key=lambda n: -_COST.get(n, 0))
    with Progress(len(order), "check", show=progress) as bar, pool(min(workers, len(order))) as executor:
        for i, (name, group) in enumerate(executor.map(_group, order), 1):
            bar.step(i, name)
            _COMPUTED[name] = group


def run(*, progress: bool | None = None, reuse: bool = True, workers: int = 1) -> list[Check]:
    """Run every check; attach the recorded (step, exact) pairs.

    Check evidence is always recomputed, never read back from the on-disk cache: the cache
    is a hint, not an authority (:mod:`sphsym.symbolic.cache`), and a stored group has no
    independent route to check it by other than running it again.  What makes a rerun
    quick is the cache of the derivations the checks use, each checked against
    acb.integral before use.  With ``reuse`` a group already computed in this process is
    taken again (the report after the checks, the tests); ``reuse=False`` redoes it.
    With ``workers`` > 1 the groups still to compute run on that many processes, each
    group's evidence computed by the worker that returns it (the rows are the same).
    """
    record = recorded()
    factories = check_factories()
    missing = [name for name, _ in factories if not reuse or name not in _COMPUTED]
    if workers > 1 and len(missing) > 1:
        _compute(missing, workers, progress)
        reuse, progress = True, False
    checks: list[Check] = []
    with Progress(len(factories), "check", show=progress) as bar:
        for i, (name, factory) in enumerate(factories, 1):
            bar.step(i, name)
            if not reuse or name not in _COMPUTED:
                _COMPUTED[name] = list(factory())
            for c in _COMPUTED[name]:
                c.recorded = recorded_pair(record.get(c.id))
                c.section = name.split(".")[0]
                checks.append(c)
    return checks


def _tokens(text: str) -> set[str]:
    """The words of a check id or a group name, each cut to its first four letters ("roots" and
    "root_x" share "root", "limits" and "limit_x_0" share "limi")."""
    return {w[:4] for w in re.split(r"[._-]", text.lower()) if w and not w.isdigit()}


def _equations(text: str) -> set[int]:
    """The equation numbers a name covers: "eq20.line1" -> {20}, "eq28-29" -> {28, 29}."""
    m = re.match(r"eq(\d+)(?:-(\d+))?(?:$|[.])", text)
    if not m:
        return set()
    first = int(m.group(1))
    return set(range(first, int(m.group(2) or first) + 1))


def likely_groups(check_id: str, names: list[str]) -> list[str]:
    """The groups whose names say they produce ``check_id`` (an equation number in the group's
    range, or a word shared with a claim's name), best first.  A hint read from names only:
    ``find`` runs these first and falls back to the others, so a wrong hint costs time, never
    a wrong row."""
    equations = _equations(check_id)
    words = _tokens(check_id.removeprefix("claim.")) - {"line"}
    by_equation = [n for n in names if equations and equations & _equations(n.split(".", 1)[1])]
    by_word = [n for n in names if n not in by_equation and words & _tokens(n.split(".", 1)[1])]
    return by_equation + by_word


def find(check_id: str) -> tuple[Check | None, list[str]]:
    """(the check with ``check_id``, the ids seen): the groups whose names say they produce it
    run first (:func:`likely_groups`), then the others in order until it appears, so
    ``sphsym show eq20`` computes the group of Eq. 20 (its evidence in this process, as the
    trust rule asks), not the ledger before it."""
    record = recorded()
    seen: list[str] = []
    factories = dict(check_factories())
    hinted = likely_groups(check_id, list(factories))
    for name in hinted + [n for n in factories if n not in hinted]:
        if name not in _COMPUTED:
            _COMPUTED[name] = list(factories[name]())
        for c in _COMPUTED[name]:
            c.recorded = recorded_pair(record.get(c.id))
            c.section = name.split(".")[0]
            seen.append(c.id)
            if c.id == check_id:
                return c, seen
    return None, seen


def failures(checks: list[Check]) -> list[str]:
    """Reasons for a non-zero exit: failed cross-checks, moved or unrecorded verdict pairs."""
    out = []
    for c in checks:
        if not c.crosscheck:
            out.append(f"{c.id}: independent methods disagree ({c.evidence})")
        if c.recorded is None:
            out.append(f"{c.id}: no step and exact verdicts recorded in {ledger_path().name}")
        elif not c.matches_record:
            out.append(f"{c.id}: step {c.step}, exact {c.exact} differ from the recorded "
                       f"step {c.recorded['step']}, exact {c.recorded['exact']}")
    return out
