"""Rendering checks for people: a plain-text table for the terminal, Markdown for files."""

from __future__ import annotations

import textwrap

from sphsym.api.checks import Check


def _short(text: str, width: int) -> str:
    text = " ".join(text.split())
    return text if len(text) <= width else text[: width - 1] + "…"


def _recorded_note(c: Check) -> str:
    if c.recorded is None:
        return " (unrecorded)"
    if c.matches_record:
        return ""
    return f" (recorded: {c.recorded['step']}, {c.recorded['exact']})"


def counts(checks: list[Check]) -> dict[str, dict[str, int]]:
    """How many entries have each verdict, for ``step`` and for ``exact``."""
    out: dict[str, dict[str, int]] = {"step": {}, "exact": {}}
    for c in checks:
        for which, v in c.pair.items():
            out[which][v] = out[which].get(v, 0) + 1
    return out


def summary(checks: list[Check]) -> str:
    """One line: the verdict counts of both kinds."""
    parts = [f"{which} " + ", ".join(f"{n} {v}" for v, n in sorted(tally.items()))
             for which, tally in counts(checks).items()]
    return f"{len(checks)} checks: " + "; ".join(parts)


def text_table(checks: list[Check], *, width: int = 30) -> str:
    """id | paper states | derived under paper | derived under consistent | step | exact."""
    head = ("id", "paper states", "derived: paper", "derived: consistent", "step", "exact")
    rows = []
    for c in checks:
        rows.append((
            c.id,
            _short(c.paper, width),
            _short(c.derived.get("paper", c.derived.get("all", "-")), width),
            _short(c.derived.get("consistent", c.derived.get("all", "-")), width),
            c.step,
            c.exact + _recorded_note(c) + ("" if c.crosscheck else " CROSS-CHECK FAILED"),
        ))
    widths = [max(len(r[i]) for r in [head, *rows]) for i in range(len(head))]
    line = "  ".join(f"{{:<{w}}}" for w in widths)
    out = [line.format(*head), line.format(*("-" * w for w in widths))]
    out += [line.format(*r).rstrip() for r in rows]
    return "\n".join(out)


def markdown_table(checks: list[Check]) -> str:
    """id | equation | step (as printed) | exact (exact calculus) | evidence."""
    out = ["| id | equation | step | exact | evidence |",
           "|---|---|---|---|---|"]
    for c in checks:
        ev = _short(c.evidence, 160).replace("|", "/")
        out.append(f"| `{c.id}` | {c.equation} | {c.step} | {c.exact}{_recorded_note(c)} | {ev} |")
    return "\n".join(out)


def wrap(text: str, width: int = 100) -> str:
    return "\n".join(textwrap.wrap(text, width))
