"""Output that cannot be written: a full disk, a read-only folder, a file where the folder should be.

One line, exit code 4, and nothing of the run left behind: no mission file,
no staging folder, the earlier run's files as they were.
"""

import errno
import os

import pytest

from aerocover import io
from aerocover.cli import main

from tests.helpers import EXAMPLE

PLAN = ["plan", str(EXAMPLE), "--pattern", "lawnmower", "--grid-angle", "0", "-q"]


def _leftovers(folder):
    return sorted(p.name for p in folder.iterdir() if p.name.startswith("."))


def test_full_disk_is_one_line_and_nothing_written(tmp_path, capsys, monkeypatch):
    out = tmp_path / "m"

    def full(fd):  # fsync is where a full disk reports itself when the writes were buffered
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(io.os, "fsync", full)
    assert main([*PLAN, "--out", str(out)]) == 4
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no space left on device" in err and "nothing was written" in err
    assert not out.exists() and _leftovers(tmp_path) == []


def test_full_disk_keeps_the_earlier_run(tmp_path, capsys, monkeypatch):
    out = tmp_path / "m"
    assert main([*PLAN, "--out", str(out)]) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    monkeypatch.setattr(io.os, "fsync", lambda fd: (_ for _ in ()).throw(OSError(errno.ENOSPC, "No space left on device")))
    assert main([*PLAN, "--altitude", "50", "--out", str(out)]) == 4
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert _leftovers(tmp_path) == []
    capsys.readouterr()


def test_out_below_a_file_is_one_line(tmp_path, capsys):
    (tmp_path / "notes.txt").write_text("not a folder")
    out = tmp_path / "notes.txt" / "m"
    code = main([*PLAN, "--out", str(out)])
    err = capsys.readouterr().err
    assert code in (2, 4) and err.count("\n") == 1 and "notes.txt" in err


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0, reason="permissions do not bind root")
def test_read_only_folder_is_one_line(tmp_path, capsys):
    parent = tmp_path / "ro"
    parent.mkdir()
    parent.chmod(0o555)
    try:
        assert main([*PLAN, "--out", str(parent / "m")]) == 4
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "permission denied" in err
        assert list(parent.iterdir()) == []
    finally:
        parent.chmod(0o755)


def test_read_only_file_system_is_one_line(tmp_path, capsys, monkeypatch):
    # as root, or on a file system mounted read-only, the folder refuses the staging folder itself
    def read_only(*args, **kwargs):
        raise OSError(errno.EROFS, os.strerror(errno.EROFS))

    monkeypatch.setattr(io.tempfile, "mkdtemp", read_only)
    out = tmp_path / "m"
    assert main([*PLAN, "--out", str(out)]) == 4
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "read-only file system" in err
    assert not out.exists()
