"""Atomic file output: a file is either written whole or not at all.

Every output goes to a temporary file in the destination folder, is flushed
to disk and then renamed over the destination, so an interrupted run never
leaves a half-written file. :class:`AtomicDir` does the same for a set of
files: all of them appear, or none.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path
from typing import Callable

from .errors import OutputError


def cannot_write(where: str | os.PathLike, e: OSError) -> OutputError:
    """The one line that says a file or folder could not be written, and why (a full disk, a read-only folder)."""
    why = e.strerror or e.__class__.__name__
    return OutputError(f"{where}: cannot be written ({why[0].lower() + why[1:]}); nothing was written")


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def write_with_atomic(path: str | os.PathLike, writer: Callable[[Path], None]) -> None:
    """Let ``writer(tmp_path)`` produce a file (matplotlib, say), then move it into place.

    The temporary file lies in the destination folder, so the final rename is
    atomic; on any error it is removed and the destination is untouched.
    """
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=path.suffix, dir=path.parent)
    except OutputError:
        raise
    except OSError as e:
        raise cannot_write(path, e) from None
    os.close(fd)
    try:
        # mkstemp makes the file private (0600); give it the usual mode of a new file
        os.chmod(tmp, 0o666 & ~_umask())
        writer(Path(tmp))
        os.replace(tmp, path)
    except BaseException as e:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        if isinstance(e, OSError) and not isinstance(e, OutputError):
            raise cannot_write(path, e) from None
        raise


def write_bytes_atomic(path: str | os.PathLike, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file, flushed to disk, and a rename."""

    def writer(tmp: Path) -> None:
        with open(tmp, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())

    write_with_atomic(path, writer)


def write_text_atomic(path: str | os.PathLike, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    write_bytes_atomic(path, text.encode("utf-8"))


class AtomicDir:
    """Stage files in a hidden sibling folder; on success move them into ``target``.

    >>> with AtomicDir("out") as stage:          # doctest: +SKIP
    ...     (stage / "a.txt").write_text("...")
    """

    def __init__(self, target: str | os.PathLike):
        self.target = Path(target)
        self.stage: Path | None = None

    def __enter__(self) -> Path:
        try:
            parent = self.target.resolve().parent
            parent.mkdir(parents=True, exist_ok=True)
            self.stage = Path(tempfile.mkdtemp(prefix=f".{self.target.name}.", suffix=".part", dir=parent))
        except OSError as e:
            raise cannot_write(self.target, e) from None
        return self.stage

    def __exit__(self, exc_type, exc, tb) -> None:
        assert self.stage is not None
        try:
            if exc_type is None:
                try:
                    self.target.mkdir(parents=True, exist_ok=True)
                    if not os.access(self.target, os.W_OK):
                        raise PermissionError(13, "Permission denied")
                    for item in sorted(self.stage.rglob("*")):
                        rel = item.relative_to(self.stage)
                        dest = self.target / rel
                        if item.is_dir():
                            dest.mkdir(parents=True, exist_ok=True)
                        else:
                            dest.parent.mkdir(parents=True, exist_ok=True)
                            os.replace(item, dest)
                except OSError as e:
                    raise cannot_write(self.target, e) from None
        finally:
            shutil.rmtree(self.stage, ignore_errors=True)
        if exc_type is not None and issubclass(exc_type, OSError) and not issubclass(exc_type, OutputError):
            raise cannot_write(self.target, exc) from None


#: The file in an output folder that records what aerocover wrote there, and for which field.
MANIFEST = ".aerocover.json"


class OutputFolder:
    """An output folder that holds one field's mission files, and only the last run's.

    ``identity`` says which field (and boundary) the files are of. An
    existing folder is refused when it holds the files of another field, or
    mission files that no manifest accounts for, unless ``overwrite``; after
    a run, the files an earlier run wrote there and this one did not are
    removed, so that no stale map or waypoint file is left beside the new
    ones. Files aerocover did not write are never touched.
    """

    #: Names that mark a folder as holding mission files.
    MARKERS = ("mission.plan", "mission.waypoints", "summary.json", "map.png")

    def __init__(self, out: str | os.PathLike, identity: dict, *, overwrite: bool = False):
        self.out = Path(out)
        self.identity = dict(identity)
        self.overwrite = overwrite
        self.previous: list[str] = []

    def _manifest(self) -> dict | None:
        import json

        path = self.out / MANIFEST
        if not path.is_file():
            return None
        try:
            data = json.loads(path.read_text())
        except (OSError, ValueError):
            return None
        return data if isinstance(data, dict) else None

    def check(self) -> None:
        """Refuse (:class:`InputError`, one line) a folder that holds another field's missions."""
        from .errors import InputError

        if not self.out.exists():
            return
        if not self.out.is_dir():
            raise InputError(f"{self.out}: exists and is not a folder")
        manifest = self._manifest()
        if manifest is not None:
            self.previous = [str(p) for p in manifest.get("files", [])]
            if manifest.get("field") != self.identity and not self.overwrite:
                other = (manifest.get("field") or {}).get("name", "another field")
                raise InputError(f"{self.out}: holds the mission of {other}, not of this field; --overwrite replaces it")
            return
        found = [m for m in self.MARKERS if (self.out / m).exists()] + sorted(
            p.name for p in self.out.glob("sortie*") if p.is_dir())
        if found and not self.overwrite:
            raise InputError(f"{self.out}: holds mission files aerocover did not record ({', '.join(found[:3])}); --overwrite replaces them")
        if found:
            self.previous = [m for m in self.MARKERS if (self.out / m).exists()]
            self.previous += [str(p.relative_to(self.out)) for d in self.out.glob("sortie*") if d.is_dir()
                              for p in d.rglob("*") if p.is_file()]

    def finish(self, written: list[Path]) -> None:
        """Record ``written`` (paths in the folder) and remove what an earlier run left that this one did not write."""
        import json

        now = sorted({str(Path(p).relative_to(self.out)) for p in written})
        for rel in self.previous:
            if rel in now or rel == MANIFEST or Path(rel).is_absolute() or ".." in Path(rel).parts:
                continue
            stale = self.out / rel
            if stale.is_file():
                stale.unlink()
                parent = stale.parent
                while parent != self.out and parent.is_dir() and not any(parent.iterdir()):
                    parent.rmdir()
                    parent = parent.parent
        write_text_atomic(self.out / MANIFEST, json.dumps({"field": self.identity, "files": now}, indent=1) + "\n")
