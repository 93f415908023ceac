"""Atomic writes (softgrasp_gym.io): nothing half-written, nothing left behind, outputs
checked before the work."""

from __future__ import annotations

import os
import sys

import pytest

from softgrasp_gym import io


def _names(folder):
    return sorted(p.name for p in folder.iterdir())


def test_atomic_write_replaces_whole_files_and_keeps_the_old_one_on_failure(tmp_path, monkeypatch):
    path = tmp_path / "out" / "r.json"
    io.atomic_write_text(path, "first")
    io.atomic_write_bytes(path, b"second")
    assert path.read_bytes() == b"second" and _names(path.parent) == ["r.json"]
    assert path.stat().st_mode & 0o777 == 0o666 & ~_umask()  # as a plain open() would make it

    def boom(*args):
        raise OSError("disk full")

    monkeypatch.setattr(io.os, "replace", boom)
    with pytest.raises(OSError, match="disk full"):
        io.atomic_write_text(path, "third")
    assert path.read_bytes() == b"second" and _names(path.parent) == ["r.json"]


def test_atomic_path_keeps_the_suffix_and_cleans_up_after_an_error(tmp_path):
    target = tmp_path / "figure.png"
    with io.atomic_path(target) as tmp:
        assert tmp.parent == tmp_path and tmp.name.startswith(".figure.png.tmp-") and tmp.suffix == ".png"
        assert tmp.exists() and not target.exists()
        tmp.write_bytes(b"png")
    assert target.read_bytes() == b"png"
    with pytest.raises(RuntimeError):
        with io.atomic_path(target) as tmp:
            tmp.write_bytes(b"half")
            raise RuntimeError("writer crashed")
    assert target.read_bytes() == b"png" and _names(tmp_path) == ["figure.png"]


def test_atomic_directory_appears_whole_or_not_at_all(tmp_path):
    out = tmp_path / "run"
    with pytest.raises(KeyboardInterrupt):
        with io.atomic_directory(out) as tmp:
            (tmp / "a.txt").write_text("a")
            raise KeyboardInterrupt
    assert _names(tmp_path) == []
    out.mkdir()  # an empty folder may be filled
    with io.atomic_directory(out) as tmp:
        assert tmp.name.startswith(".run.tmp-") and not out.joinpath("a.txt").exists()
        (tmp / "a.txt").write_text("a")
    assert _names(out) == ["a.txt"] and _names(tmp_path) == ["run"]
    assert out.stat().st_mode & 0o777 == 0o777 & ~_umask()
    with pytest.raises(io.OutputError, match="already exists and is not an empty directory"):
        with io.atomic_directory(out):
            pass
    assert _names(tmp_path) == ["run"]


@pytest.mark.parametrize(
    "make, directory, message",
    [
        (lambda t: t / "dir", False, "is a directory; expected a file path"),
        (lambda t: t / "file", True, "is a file; expected a folder path"),
        (lambda t: t / "file" / "x.json", False, "file is not a directory"),
        (lambda t: t / "file" / "deeper" / "x.json", False, "file is not a directory"),
        (lambda t: t / "file" / "run", True, "file is not a directory"),
    ],
)
def test_check_writable_names_the_problem(tmp_path, make, directory, message):
    (tmp_path / "dir").mkdir()
    (tmp_path / "file").write_text("x")
    path = make(tmp_path)
    with pytest.raises(io.OutputError, match=message) as error:
        io.check_writable(path, directory=directory)
    assert str(path) in str(error.value)
    assert _names(tmp_path) == ["dir", "file"]


def test_check_writable_accepts_new_paths_and_creates_nothing(tmp_path):
    assert io.check_writable(tmp_path / "a" / "b" / "c.json") == tmp_path / "a" / "b" / "c.json"
    io.check_writable(tmp_path / "a" / "run", directory=True)
    io.check_writable(tmp_path, directory=True)
    assert _names(tmp_path) == []


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="sysfs")
def test_check_writable_refuses_a_folder_where_no_file_can_be_created(tmp_path):
    with pytest.raises(io.OutputError, match=r"cannot write output /sys/new/x.json: no file can be created in /sys \("):
        io.check_writable("/sys/new/x.json")  # refused even to root
    if os.geteuid() != 0:
        folder = tmp_path / "ro"
        folder.mkdir()
        folder.chmod(0o555)
        try:
            with pytest.raises(io.OutputError, match="no file can be created in"):
                io.check_writable(folder / "x.json")
        finally:
            folder.chmod(0o755)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask
