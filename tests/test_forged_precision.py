"""Issue 29, item 1: a re-signed forged cache entry is certified at no digit count.

Whoever can write the cache folder can read its ``.secret`` and re-sign an entry (the
threat docs/trust.md names).  Each entry kind is forged here by a term eps (omega - 1)^2
with eps = 10^-(digits - 3): far below the old 20-digit check for 30 digits and more, and
three digits above what the answer certifies.  The integrand kept beside a form is forged
consistently (by eps/2 (omega - 1)^2, even in u) where the variant says so, so the
integral of the entry's own integrand agrees with the forged form.  Every printed value
must then enclose the truth (computed once without any cache), and a forged entry that
was read must be named on stderr.

Each run is the command (or the API call) in the test's process with nothing remembered in
memory (tests/inprocess.py, ``fresh=True``: sphsym.clear_caches() and the once-per-process
warnings, before and after), so the forged folder is read as a fresh process reads it; a fresh
interpreter per run cost about 1.3 s of start-up (26 s for the module).  One case of each kind of
forgery (program, derivation, planted noise contribution) runs in a real process, the forged
folder read by an interpreter that never held a genuine value, and the same case in this
process on a twin of the forged folder must print the same.
"""

from __future__ import annotations

import hashlib
import hmac
import json
import os
import shutil
import subprocess
import sys
from fractions import Fraction
from pathlib import Path

import inprocess
import pytest

from sphsym.symbolic import cache

DIGITS = (20, 30, 50, 1000)
WARNING = "disagrees with an independent check"


#: The cases run by a real process, one per kind of forgery: (test, digits, variant).
REAL = {("program", 30, True), ("derivation", 30, False), ("noise", 30, None)}


def _run(args, folder, real=False, timeout=300):
    """``python ARGS`` with the cache at ``folder``: a real process, or the same in this process
    with nothing in memory (what a real process would start from)."""
    env = dict(os.environ, SPHSYM_CACHE_DIR=str(folder))
    if real:  # and the same in this process on a twin of the forged folder: the emulation must agree
        twin = Path(folder).with_name(Path(folder).name + "-twin")
        shutil.copytree(folder, twin)
        done = subprocess.run([sys.executable, *args], capture_output=True, text=True, env=env, timeout=timeout)
        here = _run(args, twin)
        assert (here.returncode, here.stdout, here.stderr) == (done.returncode, done.stdout, done.stderr), (here, done)
        return done
    if args[:2] == ["-m", "sphsym"]:
        return inprocess.sphsym(*args[2:], env=env, fresh=True)
    assert args[0] == "-c", args
    return inprocess.python(args[1], *args[2:], env=env, fresh=True)


def _cli(quantity, digits, extra=()):
    return ["-m", "sphsym", "value", quantity, "--omega", "2", "--digits", str(digits), "--json", *extra]


def _api(quantity, digits):
    return ["-c", f"import json, sphsym; r = sphsym.value({quantity!r}, '2', digits={digits}); "
                  "print(json.dumps({'value': r.value, 'error_bound': r.error_bound}))"]


@pytest.fixture(scope="module")
def truth(tmp_path_factory):
    """dvx and Ez at omega = 2 to more digits than any test asks, computed without a cache."""
    out = {}
    for quantity, digits in (("dvx", 1010), ("Ez", 60)):
        done = _run(_cli(quantity, digits), "off")
        assert done.returncode == 0, done.stderr
        out[quantity] = Fraction(json.loads(done.stdout)["value"])
    return out


@pytest.fixture(scope="module")
def warm(tmp_path_factory):
    """A folder holding the genuine derive-* and program-* entries of dvx (paper)."""
    folder = tmp_path_factory.mktemp("warm") / "cache"
    done = _run(_cli("dvx", 30), folder)
    assert done.returncode == 0, done.stderr
    assert list(folder.glob("program-*")) and list(folder.glob("derive-*"))
    return folder


@pytest.fixture()
def copy(warm, tmp_path):
    folder = tmp_path / "cache"
    shutil.copytree(warm, folder)
    folder.chmod(0o700)
    cache._warned.clear()
    return folder


def _sign(folder, path, record):
    payload = json.dumps(record, separators=(",", ":"), sort_keys=True).encode()
    mac = hmac.new((folder / ".secret").read_bytes(), payload, hashlib.sha256).hexdigest().encode()
    path.write_bytes(cache.FORMAT + mac + b"\n" + payload)


def _forge(folder, namespace, mutate):
    """Rewrite every ``namespace`` entry by ``mutate(value)`` and sign it with the folder's secret."""
    n = 0
    for path in folder.glob(f"{namespace}-*{cache.SUFFIX}"):
        record = json.loads(path.read_bytes().split(b"\n", 2)[2])
        record["value"] = mutate(record["value"])
        _sign(folder, path, record)
        n += 1
    return n


def _without_programs(folder):
    """Remove the stored programs, so that the value is taken from the (forged) derivation: a
    process's first value of the paper's kernel asks the program first, and would never read it."""
    for path in folder.glob(f"program-*{cache.SUFFIX}"):
        path.unlink()


def _eps_term(digits, half=False):
    """eps (omega - 1)^2 (or eps/2 of it) as serial's plain-data tree."""
    omega = ["Symbol", "omega", {"positive": True}]
    eps = ["Rational", "1", str((2 if half else 1) * 10 ** (digits - 3))]
    return ["Mul", [eps, ["Pow", [["Add", [["Integer", "-1"], omega]], ["Integer", "2"]]]]]


def _plus(tree, term):
    return ["Add", [term, tree]]


def _encloses(done, truth):
    assert done.returncode == 0, done.stderr
    out = json.loads(done.stdout)
    value, bound = Fraction(out["value"]), Fraction(out["error_bound"])
    return abs(value - truth) <= bound, (out["value"], out["error_bound"])


@pytest.mark.parametrize("digits", DIGITS)
@pytest.mark.parametrize("consistent", [False, True], ids=["form", "form-and-integrand"])
def test_a_forged_program_certifies_no_wrong_digit(copy, truth, digits, consistent):
    def mutate(v):
        v["tree"] = _plus(v["tree"], _eps_term(digits))
        if consistent:
            v["integrand"] = _plus(v["integrand"], _eps_term(digits, half=True))
        return v

    if digits == 1000 and not consistent:
        pytest.skip("one 1000-digit program case is enough (the consistent one)")
    assert _forge(copy, "program", mutate) == 1
    done = _run(_cli("dvx", digits), copy, real=("program", digits, consistent) in REAL)
    ok, shown = _encloses(done, truth["dvx"])
    assert ok, f"forged program certified {shown} at {digits} digits"
    if digits <= 300:  # read and confirmed at this precision: refused and named
        assert done.stderr.count(WARNING) == 1 and "program-" in done.stderr, done.stderr
        assert done.stderr.count("\n") == 1


@pytest.mark.parametrize("digits", DIGITS)
@pytest.mark.parametrize("consistent", [False, True], ids=["form", "form-and-integrand"])
def test_a_forged_derivation_certifies_no_wrong_digit(copy, truth, digits, consistent):
    """The derivation behind the API (and behind the command line's SymPy path): A of its
    A + B L(s) forged, the 2F1 closed form left genuine (the old check compared both)."""
    def mutate(v):
        integrand, cf, ef = v["tuple"]
        ef["fields"]["a"]["sympy"] = _plus(ef["fields"]["a"]["sympy"], _eps_term(digits))
        if consistent:
            integrand["sympy"] = _plus(integrand["sympy"], _eps_term(digits, half=True))
        return v

    if digits == 1000 and consistent:
        pytest.skip("one 1000-digit derivation case is enough (the form-only one)")
    assert _forge(copy, "derive", mutate) >= 1
    _without_programs(copy)
    done = _run(_api("dvx", digits), copy, real=("derivation", digits, consistent) in REAL)
    ok, shown = _encloses(done, truth["dvx"])
    assert ok, f"forged derivation certified {shown} at {digits} digits"
    assert done.stderr.count(WARNING) == 1 and "derive-" in done.stderr, done.stderr


@pytest.mark.parametrize("digits", (20, 30, 50))
def test_a_planted_noise_contribution_moves_no_digit_of_ez(tmp_path, truth, digits, monkeypatch):
    """The issue's attack: I_z stored as 1 + (omega - 1)^2/10 under the key the package reads."""
    from sphsym.model.conventions import parse
    from sphsym.model.profile import monaghan_lattanzio
    from sphsym.model.shape import omega, paper_ellipsoid, sphere
    from sphsym.symbolic import serial

    folder = tmp_path / "cache"
    monkeypatch.setenv("SPHSYM_CACHE_DIR", str(folder))
    assert cache.stored("probe", ()) is None  # creates the folder and its secret
    from sphsym.version import __version__

    forged = serial.encode(1 + (omega - 1) ** 2 / 10)
    for shape in (paper_ellipsoid(), sphere()):
        parts = (parse("paper").code, shape.h, monaghan_lattanzio().pieces)
        full = cache.full_key("noise-contribution", *parts)
        _sign(folder, folder / f"noise-contribution-{full[:32]}{cache.SUFFIX}",
              {"key": full, "version": __version__, "value": forged})
    done = _run(_cli("Ez", digits), folder, real=("noise", digits, None) in REAL)
    ok, shown = _encloses(done, truth["Ez"])
    assert ok, f"planted I_z certified E_z = {shown} at {digits} digits"
