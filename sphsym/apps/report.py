"""Rendering checks for people: a plain-text table for the terminal, Markdown for files."""

from __future__ import annotations

import textwrap

from sphsym.api.checks import Check


def _short(text: str, width: int) -> str:
    text = " ".join(text.split())
    return text if len(text) <= width else text[: width - 1] + "…"


def text_table(checks: list[Check], *, width: int = 30) -> str:
    """id | paper states | derived under paper | derived under consistent | verdict."""
    head = ("id", "paper states", "derived: paper", "derived: consistent", "verdict")
    rows = []
    for c in checks:
        rows.append((
            c.id,
            _short(c.paper, width),
            _short(c.derived.get("paper", c.derived.get("all", "-")), width),
            _short(c.derived.get("consistent", c.derived.get("all", "-")), width),
            c.verdict + ("" if c.matches_record else f" (recorded: {c.recorded})")
            + ("" if c.crosscheck else " CROSS-CHECK FAILED"),
        ))
    widths = [max(len(r[i]) for r in [head, *rows]) for i in range(len(head))]
    line = "  ".join(f"{{:<{w}}}" for w in widths)
    out = [line.format(*head), line.format(*("-" * w for w in widths))]
    out += [line.format(*r).rstrip() for r in rows]
    return "\n".join(out)


def markdown_table(checks: list[Check]) -> str:
    out = ["| id | equation | verdict | under `paper` | under `consistent` | evidence |",
           "|---|---|---|---|---|---|"]
    for c in checks:
        ev = _short(c.evidence, 160).replace("|", "/")
        out.append(f"| `{c.id}` | {c.equation} | {c.verdict} | {c.verdicts.get('paper', '-')} | "
                   f"{c.verdicts.get('consistent', '-')} | {ev} |")
    return "\n".join(out)


def wrap(text: str, width: int = 100) -> str:
    return "\n".join(textwrap.wrap(text, width))
