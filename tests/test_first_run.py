"""The first run says that it compiles (issue 15), and only then."""

from fastrail.cli import main
from fastrail.kernels import _jit


def test_cache_is_cold_until_a_kernel_is_on_disk(tmp_path, monkeypatch):
    monkeypatch.setattr(_jit, "CACHE_DIR", str(tmp_path / "none"))
    assert _jit.cache_is_cold()
    monkeypatch.setattr(_jit, "CACHE_DIR", str(tmp_path))
    assert _jit.cache_is_cold()
    (tmp_path / "section.run-1.py311.nbi").write_bytes(b"")
    assert not _jit.cache_is_cold()


def test_cli_says_it_compiles_on_a_cold_cache(monkeypatch, capsys):
    import fastrail.kernels as kernels

    for cold in (True, False):
        monkeypatch.setattr(kernels, "cache_is_cold", lambda cold=cold: cold)
        assert main(["optimise", "--track", "no-such-line", "--jobs", "1"]) == 2  # stops at the track, fast
        err = capsys.readouterr().err
        assert ("compiling kernels, first run only" in err) is cold
