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


def verdict_block(rows: list[dict], reasons: dict[str, str]) -> str:
    """The README's "Verdicts at a glance": counts and every entry whose ``step`` or
    ``exact`` is not "follows", from check rows (``as_dict`` or reports/check.json) and
    the reasons of derivations/ledger.toml."""
    tally: dict[str, dict[str, int]] = {"step": {}, "exact": {}}
    for r in rows:
        for which in tally:
            tally[which][r[which]] = tally[which].get(r[which], 0) + 1

    def said(which: str) -> str:
        return ", ".join(f"{n} {v}" for v, n in sorted(tally[which].items(), key=lambda kv: -kv[1]))

    out = [f"Of the {len(rows)} entries, `step` gives {said('step')}; `exact` gives {said('exact')}.",
           "", "| entry | step | exact | why |", "|---|---|---|---|"]
    for r in rows:
        if r["step"] != "follows" or r["exact"] != "follows":
            out.append(f"| `{r['id']}` | {r['step']} | {r['exact']} | {reasons.get(r['id'], '').replace('|', '/')} |")
    return "\n".join(out)
