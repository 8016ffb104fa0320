"""Output files: every target checked before any computing, every file written whole.

- :func:`check_output_file` and :func:`check_output_dir` say, before anything
  runs, whether a path can be written: not empty, not a directory (or, for a
  directory, not a file), not a device, its directory existing or possible to
  make, writable. The error names the option and the path.
- :func:`write_atomic` writes a file to a temporary name in the target's own
  directory and renames it over the target when it is complete, so that a
  reader (or a concurrent run writing the same path) never sees half a file:
  the last complete one wins. If the target cannot be written after all (the
  disk filled up meanwhile), the content is kept in the temporary directory
  and :class:`OutputNotWritten` says where.
- :func:`write_manifest` marks a set of files as complete; a directory
  without it (or whose files do not match it) holds no complete set.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from .errors import ProblemError

__all__ = [
    "MANIFEST",
    "OutputNotWritten",
    "check_output_dir",
    "check_output_file",
    "json_text",
    "manifest_complete",
    "remove_manifest",
    "write_atomic",
    "write_manifest",
    "write_text_atomic",
]

MANIFEST = "MANIFEST.json"
"""The file that marks a set of outputs as complete (written last)."""


class OutputNotWritten(OSError):
    """A result could not be written where asked; it was kept elsewhere (``kept_at``), or nowhere (None)."""

    def __init__(self, path: Path, reason: str, kept_at: Path | None) -> None:
        self.path = path
        self.reason = reason
        self.kept_at = kept_at
        where = f"; the result is kept in {kept_at}" if kept_at else "; it could not be kept anywhere"
        super().__init__(f"could not write {path}: {reason}{where}")


def _writable_directory(option: str, shown: str, directory: Path) -> None:
    """``directory`` exists and is writable, or can be made: its nearest existing ancestor is a writable directory."""
    probe = directory
    while not probe.exists():
        if probe.parent == probe:
            break
        probe = probe.parent
    if not probe.is_dir():
        raise ProblemError(option, shown, f"{probe} is a file, not a directory", "a path in a writable directory")
    # a trial directory made and removed: permissions alone do not tell (root, read-only mounts, /proc)
    try:
        os.rmdir(tempfile.mkdtemp(prefix=".isolator-opt-probe-", dir=probe))
    except OSError as err:
        made = "" if probe == directory else f" (to make {directory} in)"
        reason = err.strerror or str(err)
        raise ProblemError(
            option, shown, f"the directory {probe} is not writable{made}: {reason}", "a writable directory"
        ) from None


def check_output_file(option: str, path: str | os.PathLike[str] | None, suffix: str | None = None) -> Path | None:
    """The path of an output file option, checked (None if the option was not given).

    Parameters
    ----------
    option : str
        The option's name for messages, e.g. ``"--json"``.
    path : str, path-like or None
        As given.
    suffix : str, optional
        The file's required ending, e.g. ``".png"`` (its format).

    Raises
    ------
    ProblemError
        With the option as source: an empty path, a wrong ending, a directory,
        something that is not a regular file, or a directory that cannot be
        written or made.
    """
    if path is None:
        return None
    shown = os.fsdecode(os.fspath(path))
    if not shown.strip():
        raise ProblemError(option, "", "an empty path", "a file name")
    target = Path(shown)
    if suffix is not None and target.suffix.lower() != suffix:
        raise ProblemError(
            option, shown, f"must end in {suffix} (the file is written as {suffix[1:].upper()})", f"a {suffix} file"
        )
    if target.exists() or target.is_symlink():
        if target.is_dir():
            raise ProblemError(option, shown, "is a directory", "a file name")
        if not target.is_file():
            raise ProblemError(option, shown, "is not a regular file (a device or a pipe?)", "a regular file")
    _writable_directory(option, shown, target.parent if str(target.parent) else Path("."))
    return target


def check_output_dir(option: str, path: str | os.PathLike[str]) -> Path:
    """The path of an output directory option, checked: an existing writable directory, or one that can be made.

    Raises
    ------
    ProblemError
        With the option as source.
    """
    shown = os.fsdecode(os.fspath(path))
    if not shown.strip():
        raise ProblemError(option, "", "an empty path", "a directory name")
    target = Path(shown)
    if target.exists() and not target.is_dir():
        raise ProblemError(option, shown, "is a file, not a directory", "a directory (made if missing)")
    _writable_directory(option, shown, target)
    return target


def write_atomic(path: str | os.PathLike[str], write: Callable[[str], None]) -> Path:
    """``write(temporary name)`` in ``path``'s directory, then rename it to ``path``; returns ``path``.

    The directory is made if missing. A reader of ``path`` sees the old file
    or the complete new one, never a part.

    Raises
    ------
    OutputNotWritten
        If the file cannot be written there; what ``write`` wrote is then
        written again to the temporary directory if it can be (``kept_at``).
    """
    target = Path(path)
    directory = target.parent if str(target.parent) else Path(".")
    tmp: str | None = None
    try:
        directory.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".part", dir=directory)
        os.close(fd)
        write(tmp)
        os.replace(tmp, target)
        return target
    except OSError as err:
        if tmp is not None:
            Path(tmp).unlink(missing_ok=True)
        raise OutputNotWritten(target, err.strerror or str(err), _keep_elsewhere(target, write)) from err
    except BaseException:
        if tmp is not None:
            Path(tmp).unlink(missing_ok=True)
        raise


def _keep_elsewhere(target: Path, write: Callable[[str], None]) -> Path | None:
    try:
        fd, kept = tempfile.mkstemp(prefix=f"isolator-opt-{target.stem}-", suffix=target.suffix)
        os.close(fd)
        write(kept)
        return Path(kept)
    except OSError:
        return None


def _finite_or_none(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _finite_or_none(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite_or_none(v) for v in value]
    return value


def json_text(data: Any, indent: int = 2) -> str:
    """``data`` as JSON text: NaN and infinities as null (JSON has none), numpy numbers as numbers."""

    def default(obj: Any) -> Any:
        if hasattr(obj, "tolist"):  # numpy scalars and arrays
            return _finite_or_none(obj.tolist())
        raise TypeError(f"{type(obj).__name__} is not JSON data")

    return json.dumps(_finite_or_none(data), indent=indent, allow_nan=False, default=default) + "\n"


def write_text_atomic(path: str | os.PathLike[str], text: str) -> Path:
    """:func:`write_atomic` of a text (UTF-8)."""
    return write_atomic(path, lambda tmp: Path(tmp).write_text(text, encoding="utf-8"))


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def remove_manifest(directory: str | os.PathLike[str]) -> None:
    """Withdraw the claim that ``directory`` holds a complete set (before writing a new one into it)."""
    Path(directory, MANIFEST).unlink(missing_ok=True)


def write_manifest(directory: str | os.PathLike[str], names: Sequence[str], about: dict[str, Any]) -> Path:
    """Write :data:`MANIFEST` (last): every file of the set with its size and SHA-256, and ``about``."""
    root = Path(directory)
    files = {name: {"bytes": (root / name).stat().st_size, "sha256": _digest(root / name)} for name in names}
    text = json.dumps({"complete": True, "files": files, **about}, indent=1) + "\n"
    return write_text_atomic(root / MANIFEST, text)


def manifest_complete(directory: str | os.PathLike[str]) -> bool:
    """Whether ``directory`` holds a complete set: a manifest whose every file is there, unchanged."""
    root = Path(directory)
    try:
        manifest = json.loads((root / MANIFEST).read_text(encoding="utf-8"))
        return bool(manifest.get("complete")) and all(
            (root / name).is_file() and _digest(root / name) == entry["sha256"]
            for name, entry in manifest["files"].items()
        )
    except (OSError, ValueError, KeyError, TypeError):
        return False
