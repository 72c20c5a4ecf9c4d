"""The claims ledger: every checked equation and claim, its two verdicts and evidence.

The recorded (step, exact) pairs live in ``derivations/ledger.toml``; the checks that
produce the evidence live in ``derivations/section*.py``.  ``run`` executes the checks
and compares each computed pair with the recorded one, so a change in the engine that
moves a verdict fails ``sphsym check``.
"""

from __future__ import annotations

import importlib
import tomllib
from collections.abc import Callable, Iterable
from pathlib import Path

from sphsym.api.checks import Check
from sphsym.progress import Progress

SECTIONS = ("derivations.section2", "derivations.section3", "derivations.section4", "derivations.section5")


def ledger_path() -> Path:
    import derivations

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
    """What a group of checks depends on beyond the engine: derivations/ and the libraries."""
    import hashlib
    from importlib.metadata import version

    h = hashlib.sha256()
    for path in sorted(ledger_path().parent.glob("*.py")):
        h.update(path.name.encode() + path.read_bytes())
    for lib in ("sympy", "mpmath", "numpy", "scipy", "python-flint"):
        h.update(f"{lib}={version(lib)}".encode())
    return h.hexdigest()


def run(*, progress: bool | None = None, reuse: bool = True) -> list[Check]:
    """Run every check; attach the recorded (step, exact) pairs.

    With ``reuse`` a group of checks whose inputs are unchanged (engine source,
    ``derivations/`` source, library versions: all in the cache key) is read from the
    on-disk cache instead of recomputed; its result is a deterministic function of
    those inputs.  ``reuse=False`` recomputes every group (and stores the new results,
    so a report made next reads them).
    """
    from sphsym.derivation.cache import cached

    record = recorded()
    factories = check_factories()
    checks: list[Check] = []
    inputs = _inputs_hash()
    with Progress(len(factories), "check", show=progress) as bar:
        for i, (name, factory) in enumerate(factories, 1):
            bar.step(i, name)
            group = cached("check", (name, inputs), lambda f=factory: list(f()), types=(Check,), refresh=not reuse)
            for c in group:
                c.recorded = recorded_pair(record.get(c.id))
                c.section = name.split(".")[0]
                checks.append(c)
    return checks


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
