"""The record of one check: what the paper states, what was derived, and the verdicts.

Defined below ``derivations/`` (which builds these records) and below the ledger
(which runs them), so neither needs to import the other's caller.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

VERDICTS = ("follows", "does-not-follow", "typo", "not-checkable")


@dataclass
class Check:
    """One row of ``sphsym check``.

    ``derived`` maps a convention name to the value or expression derived under it;
    ``verdicts`` maps a convention to the verdict under it; ``verdict`` is the
    verdict against exact calculus from the paper's premises (the ``consistent``
    reading) unless the entry says otherwise in ``evidence``.
    ``crosscheck`` is False when two independent methods disagreed.
    """

    id: str
    equation: str
    paper: str
    derived: dict[str, str]
    verdict: str
    evidence: str
    verdicts: dict[str, str] = field(default_factory=dict)
    crosscheck: bool = True
    recorded: str | None = None

    def __post_init__(self) -> None:
        for v in (self.verdict, *self.verdicts.values()):
            if v not in VERDICTS:
                raise ValueError(f"verdict {v!r} of {self.id} is not one of {', '.join(VERDICTS)}")

    @property
    def matches_record(self) -> bool:
        return self.recorded is None or self.recorded == self.verdict

    def as_dict(self) -> dict:
        d = asdict(self)
        d["matches_record"] = self.matches_record
        return d
