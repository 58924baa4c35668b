"""nav.atomic_file.atomic_write: whole or nothing, and the old file's permission bits kept."""

from __future__ import annotations

import os
import stat

import pytest

from nav.atomic_file import atomic_write


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path):
    path = tmp_path / "f.txt"
    path.write_text("old")
    with pytest.raises(RuntimeError), atomic_write(path) as fh:
        fh.write("new, half")
        raise RuntimeError("crash mid-write")
    assert path.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f.txt"]


def test_mode_is_kept_and_a_folder_is_refused(tmp_path):
    path = tmp_path / "f.bin"
    path.write_bytes(b"old")
    path.chmod(0o751)
    with atomic_write(path, "wb") as fh:
        fh.write(b"new")
    assert path.read_bytes() == b"new" and stat.S_IMODE(path.stat().st_mode) == 0o751
    with pytest.raises(IsADirectoryError), atomic_write(tmp_path):
        pass
    old = os.umask(0o027)
    try:
        with atomic_write(tmp_path / "fresh.txt") as fh:
            fh.write("x")
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / "fresh.txt").stat().st_mode) == 0o640  # 0666 & ~0027
