"""lighting.io.files.write_atomic: a file replaced whole or not at all, whatever fails on the way."""

from __future__ import annotations

import errno
import os
import stat
from collections.abc import Callable
from pathlib import Path

import pytest

from lighting.io.files import write_atomic


def raising(code: int):
    def call(*args, **kwargs):
        raise OSError(code, os.strerror(code))

    return call


def assert_a_full_disk_keeps_the_old_file(monkeypatch, name: str, path: Path, write: Callable[[], object]) -> None:
    """With os.`name` failing for a full disk, write() raises OSError naming `path` (not its temporary)
    and leaves the file at `path` as it was, alone in its folder (also for the files built on write_atomic)."""
    old = path.read_bytes()
    monkeypatch.setattr(os, name, raising(errno.ENOSPC))
    with pytest.raises(OSError) as caught:
        write()
    monkeypatch.undo()
    assert caught.value.errno == errno.ENOSPC and caught.value.filename == str(path)
    assert ".tmp" not in str(caught.value)
    assert path.read_bytes() == old and [p.name for p in path.parent.iterdir()] == [path.name]


@pytest.mark.parametrize("name", ["fsync", "replace"])
def test_a_failure_at_fsync_or_replace_keeps_the_old_bytes_leaves_no_temporary_and_names_the_path(
    tmp_path, monkeypatch, name
):
    path = tmp_path / "data.bin"
    path.write_bytes(b"old bytes")
    assert_a_full_disk_keeps_the_old_file(monkeypatch, name, path, lambda: write_atomic(path, b"new bytes"))


def test_an_interrupt_while_writing_leaves_the_old_file_and_no_temporary(tmp_path, monkeypatch):
    path = tmp_path / "data.bin"
    path.write_bytes(b"old bytes")

    def interrupted(fd: int) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(os, "fsync", interrupted)
    with pytest.raises(KeyboardInterrupt):
        write_atomic(path, b"new bytes")
    monkeypatch.undo()
    assert path.read_bytes() == b"old bytes" and [p.name for p in tmp_path.iterdir()] == ["data.bin"]


def test_a_missing_directory_raises_the_oserror_subclass_naming_the_path(tmp_path):
    path = tmp_path / "missing" / "data.bin"
    with pytest.raises(FileNotFoundError) as caught:
        write_atomic(path, b"x")
    assert caught.value.filename == str(path) and not (tmp_path / "missing").exists()


def test_writing_through_a_symlink_replaces_its_target_and_keeps_the_link(tmp_path):
    real = tmp_path / "real.bin"
    real.write_bytes(b"old")
    link = tmp_path / "link.bin"
    link.symlink_to(real)
    write_atomic(link, b"new")
    assert link.is_symlink() and link.resolve() == real and real.read_bytes() == b"new"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link.bin", "real.bin"]


def test_an_existing_file_keeps_its_permission_bits_and_a_new_one_gets_the_umask(tmp_path):
    old = tmp_path / "old.bin"
    old.write_bytes(b"old")
    old.chmod(0o640)
    write_atomic(old, b"new")
    assert stat.S_IMODE(old.stat().st_mode) == 0o640 and old.read_bytes() == b"new"
    umask = os.umask(0o027)
    try:
        write_atomic(tmp_path / "new.bin", b"new")
    finally:
        os.umask(umask)
    assert stat.S_IMODE((tmp_path / "new.bin").stat().st_mode) == 0o666 & ~0o027
