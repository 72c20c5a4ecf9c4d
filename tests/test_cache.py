"""The derivation cache: reused, corruption detected and rebuilt, cleared."""

import sympy as sp

from sphsym.symbolic import cache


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


def test_the_cache_key_reads_the_versions_importlib_metadata_reads():
    """The key's library versions come from the dist-info folder names (no importlib.metadata at
    start-up); they must be the versions importlib.metadata reports."""
    from importlib.metadata import PackageNotFoundError, version

    from sphsym.symbolic.cache import _library_versions

    names = ("sympy", "mpmath", "numpy", "scipy", "python-flint", "gmpy2", "surely-not-installed-sphsym")
    got = _library_versions(names)
    for name in names:
        try:
            expected = version(name)
        except PackageNotFoundError:
            expected = "absent"
        assert got[name] == expected, name


def test_the_first_distribution_on_the_path_gives_the_version(tmp_path, monkeypatch):
    """sys.path order decides (the first is the one imported); an unescaped name still parses."""
    from sphsym.symbolic import cache as c

    (tmp_path / "python-flint-9.9.1.dist-info").mkdir()  # unescaped, as an old installer writes it
    (tmp_path / "mpmath-7.0.dist-info").mkdir()
    monkeypatch.setattr("sys.path", [str(tmp_path), *__import__("sys").path])
    c._library_versions.cache_clear()
    try:
        got = c._library_versions(("python-flint", "mpmath", "sympy"))
    finally:
        c._library_versions.cache_clear()
    assert got["python-flint"] == "9.9.1" and got["mpmath"] == "7.0" and got["sympy"] not in ("absent", "9.9.1")
