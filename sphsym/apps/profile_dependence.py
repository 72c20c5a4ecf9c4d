"""Which results depend on the kernel profile: computed, not asserted.

Every quantity of the paper's analysis (dv, S, E_z, E_z,corr on the paper's ellipsoid, and
the Eq. 32 coefficient under each reading) is evaluated for every profile of the registry
through the scene engine -- each profile's own normalisation and radial moments, derived
by SymPy -- and the certified values are compared.  A quantity is *independent* of the
profile when, at every point and convention, the intervals of all profiles share a point;
otherwise it *depends*, and the spread is given.  Eq. 11's radial moment (derivations
section 2) says why dv, S and E_z cannot depend on it; this table is the measurement.
"""

from __future__ import annotations

from fractions import Fraction

from sphsym.api.scene import Row, Scene, compute
from sphsym.apps.tables import commented_csv
from sphsym.executor import pool
from sphsym.model.conventions import parse
from sphsym.model.profile import PROFILES
from sphsym.model.setting import DEFAULT_GAMMA
from sphsym.version import __version__

OMEGAS = (Fraction(1, 2), Fraction(2))
#: The paper's quantities (the consistency moments of check-kernel are profile-free by construction).
PAPER_QUANTITIES = ("dv", "S", "Ez", "Ezcorr", "eq32")
COMPARED_CONVENTIONS = ("paper", "consistent")
DIGITS = 12
COLUMNS = ("quantity", "component", "convention", "omega", "verdict", "lowest", "highest", "profiles")


def _scene(profile_name: str) -> Scene:
    return Scene(f"profile-{profile_name}", PROFILES[profile_name](), tuple(parse(c) for c in COMPARED_CONVENTIONS),
                 DEFAULT_GAMMA, ("x", "z"), DIGITS, "paper-ellipsoid", None,
                 tuple({"omega": w} for w in OMEGAS), {}, PAPER_QUANTITIES)


def _rows(profile_name: str) -> list[Row]:
    return compute(_scene(profile_name), workers=1)


def table(*, workers: int = 2) -> list[dict]:
    """One row per (quantity, component, convention, omega): independent or depends, with the range."""
    names = list(PROFILES)
    if workers > 1:
        with pool(workers) as executor:
            per_profile = list(executor.map(_rows, names))
    else:
        per_profile = [_rows(n) for n in names]
    groups: dict[tuple, list[tuple[str, Fraction, Fraction]]] = {}
    for name, rows in zip(names, per_profile):
        for r in rows:
            est = r.estimate
            if est is None:
                continue
            key = (r.quantity, r.component, r.convention, r.point.get("omega", ""))
            groups.setdefault(key, []).append((name, Fraction(est.mid), Fraction(est.radius)))
    out = []
    for (quantity, comp, conv, w), vals in groups.items():
        lo = max(v - b for _, v, b in vals)  # the intervals share a point iff max(lower) <= min(upper)
        hi = min(v + b for _, v, b in vals)
        low, high = min(v for _, v, _ in vals), max(v for _, v, _ in vals)
        out.append({"quantity": quantity, "component": comp, "convention": conv, "omega": w,
                    "verdict": "independent" if lo <= hi else "depends",
                    "lowest": _text(low),
                    "highest": _text(high), "profiles": len(vals)})
    return out


def _text(x: Fraction) -> str:
    return format(float(x), ".12g")


def summary(rows: list[dict]) -> dict[str, str]:
    """quantity (eq32.READING for Eq. 32) -> 'independent' or 'depends' over every point and convention."""
    verdict: dict[str, str] = {}
    for r in rows:
        name = r["quantity"] if r["quantity"] != "eq32" else f"eq32.{r['convention']}"
        if verdict.get(name) != "depends":
            verdict[name] = r["verdict"]
    return verdict


def csv_text(rows: list[dict], command: str) -> str:
    meta = {"generator": f"sphsym {__version__}", "command": command,
            "profiles": ", ".join(PROFILES), "digits": str(DIGITS),
            "verdict": "independent when the certified intervals of every profile share a point",
            "summary": "; ".join(f"{k} {v}" for k, v in summary(rows).items())}
    return commented_csv(meta, COLUMNS, [[r[c] for c in COLUMNS] for r in rows])


__all__ = ["COLUMNS", "csv_text", "summary", "table"]
