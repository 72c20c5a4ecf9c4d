"""The derivation cache: reused, corruption detected and rebuilt, cleared."""

import sympy as sp

from sphsym.derivation import cache


def test_cache_reuses_detects_corruption_and_clears(tmp_path, monkeypatch):
    monkeypatch.setenv("SPHSYM_CACHE_DIR", str(tmp_path))
    calls = []

    def build():
        calls.append(1)
        return sp.Rational(56, 15) * sp.Symbol("x")

    a = cache.cached("demo", ("k", sp.Symbol("x")), build)
    b = cache.cached("demo", ("k", sp.Symbol("x")), build)
    assert a == b and len(calls) == 1
    (entry,) = tmp_path.glob("*.json")
    entry.write_bytes(entry.read_bytes()[:-3] + b"xyz")  # corrupt the payload
    c = cache.cached("demo", ("k", sp.Symbol("x")), build)
    assert c == a and len(calls) == 2  # rebuilt, not trusted
    cache.cached("demo", ("other",), build)
    assert len(calls) == 3  # different inputs, different key
    assert cache.clear() == 2
    assert not list(tmp_path.glob("*.json"))


def test_cache_can_be_disabled(monkeypatch):
    monkeypatch.setenv("SPHSYM_CACHE_DIR", "off")
    calls = []
    cache.cached("demo", (), lambda: calls.append(1))
    cache.cached("demo", (), lambda: calls.append(1))
    assert len(calls) == 2
