"""Files written whole or not at all: one helper for every file the package writes.

A file is written to a new temporary file in the target's folder and renamed
over the target only once everything was written and flushed to the disk, so
a failed write (a full disk, the file-size limit, an exception on the way)
leaves the previous file as it was and no temporary file behind, and a
reader never sees a half-written file.
"""

from __future__ import annotations

import os
import secrets
import stat
from contextlib import contextmanager
from pathlib import Path


def _create(folder: Path, name: str) -> tuple[int, Path]:
    """A new file beside the target, created with the user's default permissions."""
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_BINARY", 0)
    while True:
        tmp = folder / f".{name}.{secrets.token_hex(4)}.tmp"
        try:
            # 0o666 under the umask: the permissions open() would give a new file
            return os.open(tmp, flags, 0o666), tmp
        except FileExistsError:
            continue


@contextmanager
def atomic_write(path, mode: str = "wb", *, encoding: str | None = None,
                 newline: str | None = None):
    """Open ``path`` for writing so that it is replaced only once written whole.

    The file object is that of a temporary file in the same folder; on a
    normal exit of the ``with`` block it is flushed, synced and renamed over
    ``path`` (:func:`os.replace`); on any exception it is removed and the
    exception propagates, ``path`` untouched. A symbolic link stays a link:
    the file it names is the one replaced. An existing file keeps its
    permission bits.

    Parameters
    ----------
    path : str or Path
        The file to write; its folder must exist.
    mode : {"wb", "w"}, default="wb"
        Binary or text.
    encoding : str, optional
        Text mode only; default UTF-8.
    newline : str, optional
        Text mode only, as for :func:`open`.

    Yields
    ------
    handle : file object

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from skautomata._files import atomic_write
    >>> path = Path(tempfile.mkdtemp()) / "notes.txt"
    >>> with atomic_write(path, "w") as f:
    ...     _ = f.write("first")
    >>> try:
    ...     with atomic_write(path, "w") as f:
    ...         _ = f.write("second, cut short")
    ...         raise RuntimeError("disk full")
    ... except RuntimeError:
    ...     pass
    >>> path.read_text(), sorted(p.name for p in path.parent.iterdir())
    ('first', ['notes.txt'])
    """
    if mode not in ("wb", "w"):
        raise ValueError(f"mode must be 'wb' or 'w', got {mode!r}")
    target = Path(os.path.realpath(path))
    try:
        keep = stat.S_IMODE(target.stat().st_mode)
    except OSError:
        keep = None
    fd, tmp = _create(target.parent, target.name)
    try:
        if mode == "w":
            handle = os.fdopen(fd, "w", encoding=encoding or "utf-8", newline=newline)
        else:
            handle = os.fdopen(fd, "wb")
        with handle:
            yield handle
            handle.flush()
            os.fsync(handle.fileno())
        if keep is not None:
            os.chmod(tmp, keep)
        os.replace(tmp, target)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def write_text(path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` whole or not at all (:func:`atomic_write`).

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from skautomata._files import write_text
    >>> write_text(Path(tempfile.mkdtemp()) / "a.md", "# Title\\n").read_text()
    '# Title\\n'
    """
    path = Path(path)
    with atomic_write(path, "w") as handle:
        handle.write(text)
    return path


def save_figure(fig, path, **kwargs) -> Path:
    """``fig.savefig(path, **kwargs)`` whole or not at all (:func:`atomic_write`).

    The format is that of the file's suffix (``.png``, ``.pdf``, ``.svg``, ...).

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from matplotlib.figure import Figure
    >>> from skautomata._files import save_figure
    >>> path = save_figure(Figure(), Path(tempfile.mkdtemp()) / "empty.png")
    >>> path.read_bytes()[:4]
    b'\\x89PNG'
    """
    path = Path(path)
    kwargs.setdefault("format", path.suffix[1:].lower() or None)
    with atomic_write(path, "wb") as handle:
        fig.savefig(handle, **kwargs)
    return path
