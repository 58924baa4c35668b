"""Atomic file replacement: write a temporary file beside the target, then `os.replace` it.

Every save in FusionNav (scenarios, weights, training sets, batch tables, run logs) goes through
`atomic_write`, so a crash or Ctrl-C mid-write leaves the old file whole and never a half file.
The new file keeps the permission bits of the file it replaces; a new file gets the bits an
ordinary `open()` would give it (0666 minus the umask), not the 0600 of `tempfile.mkstemp`.
"""

from __future__ import annotations

import contextlib
import os
import stat
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any


def _current_umask() -> int:
    # os.umask can only be read by setting it; set it back at once (no other way in the stdlib).
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def target_mode(path: Path) -> int:
    """The permission bits the replaced file must get: the old file's, or 0666 & ~umask."""
    try:
        return stat.S_IMODE(os.stat(path).st_mode)
    except FileNotFoundError:
        return 0o666 & ~_current_umask()


@contextlib.contextmanager
def atomic_write(path: str | os.PathLike[str], mode: str = "w", **open_kwargs: Any
                 ) -> Iterator[IO[Any]]:
    """`with atomic_write(path) as fh: fh.write(...)`: the file appears whole or not at all.

    mode "w" (text; pass encoding/newline as for open) or "wb". Raises IsADirectoryError when
    path names a folder, before anything is written; the temporary file never survives.
    """
    if mode not in ("w", "wb"):
        raise ValueError(f"atomic_write: mode must be 'w' or 'wb', got {mode!r}")
    path = Path(path)
    if path.is_dir():
        raise IsADirectoryError(f"{path} is a folder, not a file")
    file_mode = target_mode(path)
    folder = path.parent if str(path.parent) else Path(".")
    fd, tmp_name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=folder)
    try:
        with os.fdopen(fd, mode, **open_kwargs) as handle:
            yield handle
            handle.flush()
            os.fsync(handle.fileno())
        os.chmod(tmp_name, file_mode)
        os.replace(tmp_name, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp_name)
        raise
