"""An installed copy's first start: it finds no numba cache where numba would look, says it compiles
the kernels once, and compiles; with a cache it says nothing."""

from __future__ import annotations

from pathlib import Path

import pytest
from numba.core import caching

from app import warm
from tests.builders import ROOT


def test_the_cache_folders_are_named_as_numba_names_them() -> None:
    source = ROOT / "lighting" / "shading" / "kernels.py"
    subpath = caching.UserWideCacheLocator.get_suitable_cache_subpath(str(source))
    folders = warm.cache_folders(source)
    assert folders[-2] == source.parent / "__pycache__"
    assert folders[-1].name == subpath and folders[-1].parent.name == "numba"


def test_a_source_is_cached_once_numba_has_an_index_for_it_in_the_user_cache(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    monkeypatch.setattr(warm, "CACHED_SOURCES", (("tests", "data/formats/make_corpus.py"),))
    assert not warm.is_cached()  # no __pycache__ index beside it, none in the user cache
    folder = warm.cache_folders(ROOT / "tests" / "data" / "formats" / "make_corpus.py")[-1]
    folder.mkdir(parents=True)
    (folder / "make_corpus.main-1.py311.nbi").write_bytes(b"")
    assert warm.is_cached()


def test_the_first_start_says_it_compiles_and_a_cached_one_says_nothing(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture
) -> None:
    compiled = []
    monkeypatch.setattr(warm, "main", lambda: compiled.append(True))
    monkeypatch.setattr(warm, "is_cached", lambda: True)
    warm.warm_if_first_run()
    assert compiled == [] and capsys.readouterr().err == ""
    monkeypatch.setattr(warm, "is_cached", lambda: False)
    warm.warm_if_first_run()
    assert compiled == [True]
    assert "vertexlight: compiling the lighting kernels once, about 20 s" in capsys.readouterr().err
