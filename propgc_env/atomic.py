"""Atomic writes: a file or a folder appears under its name complete, or not at all.

The recipe for every file the project writes (agents/, the CLI's reports): write a hidden
temporary sibling in the same folder, flush it to disk (``fsync``), then ``os.replace`` it onto
its name. POSIX ``rename`` is atomic within one file system, so a reader (or a run resumed after
a kill) sees the old file or the new one, never half of one. A kill leaves at most a hidden
``.<name>.tmp<pid>...`` sibling behind, which no loader reads.
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path


def _temp_sibling(path: Path, tag: str) -> Path:
    """A hidden name beside ``path`` that keeps its suffix (SB3 and imageio pick formats by suffix)."""
    return path.with_name(f".{path.stem}.{tag}{os.getpid()}{path.suffix}")


def _fsync(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


@contextmanager
def replacing(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path`` for the caller to write; when the block ends without an
    error, the file is synced and moved onto ``path`` in one step. On an error it is removed and
    ``path`` keeps its old content (if any)."""
    path = Path(path)
    tmp = _temp_sibling(path, "tmp")
    try:
        yield tmp
        _fsync(tmp)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` to ``path`` atomically; returns the path."""
    path = Path(path)
    with replacing(path) as tmp:
        tmp.write_text(text)
    return path


@contextmanager
def new_folder(path: str | Path) -> Iterator[Path]:
    """Yield an empty temporary folder beside ``path``; when the block ends without an error, its
    files are synced and the folder is renamed to ``path`` in one step, so ``path`` holds either
    every file written in the block or does not exist. ``path`` must not exist yet
    (``FileExistsError``): an existing folder is never mixed with new files."""
    path = Path(path)
    if path.exists():
        raise FileExistsError(f"{path}: already exists")
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = _temp_sibling(path, "tmp")
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir()
    try:
        yield tmp
        for f in tmp.rglob("*"):
            if f.is_file():
                _fsync(f)
        os.rename(tmp, path)  # fails, rather than merging, if `path` appeared meanwhile
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def remove_tree(path: str | Path) -> None:
    """Remove the folder ``path``: first renamed aside in one step, then deleted, so a kill during
    the deletion never leaves a half-emptied folder under the name."""
    path = Path(path)
    trash = _temp_sibling(path, "trash")
    shutil.rmtree(trash, ignore_errors=True)
    os.rename(path, trash)
    shutil.rmtree(trash)
