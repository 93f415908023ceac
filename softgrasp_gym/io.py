"""Atomic, durable writes for every file and folder the package writes.

A reader (or a resumed run) never sees a half-written output: each output is written
under a hidden temporary name beside it (``.NAME.tmp-<pid>-<random>SUFFIX``, same folder,
so same filesystem), flushed to disk, then renamed over the final name (``os.replace``),
and the folder entry is flushed too. On an error the temporary is removed and the
previous output, if any, is left as it was.

- :func:`atomic_write_bytes` / :func:`atomic_write_text`: a whole file from memory.
- :func:`atomic_path`: a temporary path for writers that need a file name (h5py,
  ``savefig``, video writers); it keeps the suffix, so format detection still works.
- :func:`atomic_directory`: a temporary folder that becomes the output folder.
- :func:`check_writable`: verify an output location before the work that fills it.
"""

from __future__ import annotations

import contextlib
import os
import pathlib
import secrets
import shutil
import tempfile
from collections.abc import Collection, Iterator

__all__ = [
    "OutputError",
    "atomic_directory",
    "atomic_path",
    "atomic_write_bytes",
    "atomic_write_text",
    "check_writable",
    "figure_suffixes",
    "fsync_dir",
    "fsync_file",
]


class OutputError(ValueError):
    """An output location that cannot be written (raised before any work is done)."""


def fsync_file(path: str | os.PathLike) -> None:
    """Flush a file's data to disk."""
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def fsync_dir(path: str | os.PathLike) -> None:
    """Flush a folder's entries to disk (best effort: not every filesystem allows it)."""
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _temp_sibling(path: pathlib.Path, directory: bool) -> pathlib.Path:
    """Create (exclusively) and return a hidden temporary sibling of ``path``."""
    while True:
        suffix = "" if directory else path.suffix
        tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}-{secrets.token_hex(4)}{suffix}")
        try:
            if directory:
                tmp.mkdir()  # mode 0o777 less the umask, as a plain mkdir
            else:
                os.close(os.open(tmp, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o666))
            return tmp
        except FileExistsError:
            continue


def _remove(path: pathlib.Path) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path, ignore_errors=True)
    else:
        path.unlink(missing_ok=True)


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[pathlib.Path]:
    """Yield a temporary file path that replaces ``path`` when the block succeeds.

    The temporary exists (empty) on entry, in ``path``'s folder (created if missing), and
    ends with ``path``'s suffix. Writers may replace it with a file of their own.
    """
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = _temp_sibling(path, directory=False)
    try:
        yield tmp
        fsync_file(tmp)
        os.replace(tmp, path)
    except BaseException:
        _remove(tmp)
        raise
    fsync_dir(path.parent)


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (see the module docstring)."""
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)


def atomic_write_text(path: str | os.PathLike, text: str, encoding: str = "utf-8") -> None:
    """Write ``text`` to ``path`` atomically (see the module docstring)."""
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding=encoding)


@contextlib.contextmanager
def atomic_directory(path: str | os.PathLike) -> Iterator[pathlib.Path]:
    """Yield a temporary folder that becomes ``path`` when the block succeeds.

    Raises:
        OutputError: ``path`` exists and is not an empty folder (checked on entry and
            again before the rename).
    """
    path = pathlib.Path(path)
    _check_empty_dir(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = _temp_sibling(path, directory=True)
    try:
        yield tmp
        _check_empty_dir(path)
        if path.exists():
            path.rmdir()
        os.replace(tmp, path)
    except BaseException:
        _remove(tmp)
        raise
    fsync_dir(path.parent)


def _check_empty_dir(path: pathlib.Path) -> None:
    if path.exists() and (not path.is_dir() or any(path.iterdir())):
        raise OutputError(f"output {path} already exists and is not an empty directory")


def figure_suffixes() -> frozenset[str]:
    """File suffixes matplotlib can save a figure (or ``imsave`` an image) as: ``.png``, ``.pdf``, ..."""
    from matplotlib.backend_bases import FigureCanvasBase

    return frozenset(f".{ext}" for ext in FigureCanvasBase.get_supported_filetypes())


def check_writable(path: str | os.PathLike, *, directory: bool = False,
                   suffixes: Collection[str] | None = None) -> pathlib.Path:  # fmt: skip
    """Check, before any work, that the output ``path`` can be written; nothing is created.

    ``path`` is a file to write (``directory=False``: it must not be a folder and, with
    ``suffixes``, must end with one of them, case-insensitively) or a folder to fill
    (``directory=True``: it must not be a file). Missing parent folders are fine (the
    writers create them) as long as the nearest existing one is a folder in which a file
    can be created, which is tried with a temporary file.

    Returns:
        ``path`` as a :class:`pathlib.Path`.

    Raises:
        OutputError: naming the path and what is wrong with it.
    """
    path = pathlib.Path(path)
    expected = "a folder path" if directory else "a file path"
    if directory and path.exists() and not path.is_dir():
        raise OutputError(f"output {path} is a file; expected {expected}")
    if not directory and path.is_dir():
        raise OutputError(f"output {path} is a directory; expected {expected}")
    if suffixes is not None and path.suffix.lower() not in suffixes:
        raise OutputError(f"output {path}: unsupported file type {path.suffix or '(none)'!r}; "
                          f"expected one of {', '.join(sorted(suffixes))}")
    existing = path if directory else path.parent
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if not existing.is_dir():
        raise OutputError(f"cannot write output {path}: {existing} is not a directory")
    try:
        with tempfile.TemporaryFile(dir=existing):
            pass
    except OSError as error:
        raise OutputError(
            f"cannot write output {path}: no file can be created in {existing} ({error.strerror or error})"
        ) from None
    return path
