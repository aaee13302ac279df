"""Atomic output folders and files: a failed run never leaves a half-written artefact and
never clobbers a good one."""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import shutil
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from aerobat.errors import ArtefactError


def replaceable_folder(target: str | Path) -> Path:
    """``target`` as an absolute path if :func:`atomic_folder` can replace it; the current
    folder or one of its parents cannot be (:class:`~aerobat.errors.ArtefactError`, naming
    the value). The commands that replace their ``--out`` call it before their work."""
    path = Path(target).absolute()
    here = Path.cwd().resolve()
    if path.resolve() == here or path.resolve() in here.parents:
        raise ArtefactError(
            f"output folder {str(target)!r}: it is the current folder or contains it, which cannot be replaced; "
            "name a folder of its own (for example build/firmware)"
        )
    return path


@contextlib.contextmanager
def atomic_folder(target: str | Path) -> Iterator[Path]:
    """Yield a temporary folder beside ``target``; on success it replaces ``target``.

    On an exception the temporary folder is removed and ``target`` (if it existed) is
    left untouched. A ``target`` that is the current folder or one of its parents is
    refused before anything is written (:class:`~aerobat.errors.ArtefactError`): it
    cannot be replaced while in use.
    """
    target = replaceable_folder(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.tmp-", dir=target.parent))
    try:
        yield tmp
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    old = None
    if target.exists():
        old = target.parent / f".{target.name}.old-{os.getpid()}"
        if old.exists():
            shutil.rmtree(old)
        target.rename(old)
    try:
        tmp.rename(target)
    except BaseException:
        if old is not None:
            old.rename(target)
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def write_into(out: Path, write: Callable[[Path], object]) -> list[str]:
    """``write`` into a temporary folder, then each file moved into ``out`` (created if
    needed; its other files kept): a failure writes nothing."""
    out.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=".aerobat-", dir=out))
    try:
        write(tmp)
        names = sorted(p.name for p in tmp.iterdir())
        for name in names:
            if (out / name).is_dir() and (tmp / name).is_dir():
                shutil.rmtree(out / name)  # a folder the writer made replaces the old one
            os.replace(tmp / name, out / name)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return names


def write_text(path: str | Path, text: str) -> None:
    """Write a text file atomically (temporary file, then rename)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def write_json(path: str | Path, data: Any) -> None:
    """Write JSON atomically (temporary file, then rename)."""
    write_text(path, json.dumps(data, indent=2, sort_keys=False) + "\n")


def json_digest(data: Any) -> str:
    """A short SHA-256 of ``data``'s canonical JSON (sorted keys): equal data, equal digest."""
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()[:16]


def read_json_artefact(path: str | Path, schema_version: int, missing: str, wrong_schema: str) -> dict[str, Any]:
    """Read a JSON artefact, with clear errors (:class:`ArtefactError`).

    ``missing``: the message when the file does not exist; ``wrong_schema``: the message
    when it is not a dict of this ``schema_version``, formatted with ``found`` (the
    version it has).
    """
    path = Path(path)
    if not path.is_file():
        raise ArtefactError(missing)
    try:
        data = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise ArtefactError(f"{path}: corrupt JSON ({exc})") from exc
    found = data.get("schema_version") if isinstance(data, dict) else None
    if found != schema_version:
        raise ArtefactError(wrong_schema.format(found=found))
    return data
