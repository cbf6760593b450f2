"""Make sure numba can cache the compiled kernels, before any kernel is defined.

The kernels are decorated with ``cache=True``: numba then needs a writable
folder at *definition* time (import time), and raises ``RuntimeError: cannot
cache function ...: no locator available`` when it finds none. It looks, in
order, in ``NUMBA_CACHE_DIR``, in ``__pycache__`` next to each source file and
in the user-wide cache (``~/.cache/numba``). A system install or a container
may offer none of them (read-only package folder, no writable home).

:func:`ensure_numba_cache` runs first thing on ``import skautomata``. If some
package folder has no writable location, it points ``NUMBA_CACHE_DIR`` at a
private folder in the temporary directory (kept across processes, so later
imports load instead of compiling), or, if not even that can be written, turns
caching off for skautomata's kernels (compiled afresh in every process). Either
way one :class:`NumbaCacheWarning` says so. Set ``NUMBA_CACHE_DIR`` to a
writable folder to choose the location yourself.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from ._warnings import warn

_PACKAGE = Path(__file__).resolve().parent


class NumbaCacheWarning(UserWarning):
    """numba cannot cache skautomata's kernels where it would by default."""


def _writable(folder) -> bool:
    """Whether ``folder`` exists or can be created, and a file can be written in it."""
    try:
        os.makedirs(folder, exist_ok=True)
        tempfile.TemporaryFile(dir=folder).close()
    except OSError:
        return False
    return True


def _user_wide_cache_dir():
    try:
        from numba.misc.appdirs import AppDirs
    except ImportError:  # pragma: no cover - numba moved it
        return None
    return AppDirs(appname="numba", appauthor=False).user_cache_dir


def _source_folders():
    """Every folder of the package holding modules (each gets its own ``__pycache__``)."""
    return [d for d in [_PACKAGE, *sorted(p for p in _PACKAGE.rglob("*") if p.is_dir())]
            if d.name != "__pycache__" and any(d.glob("*.py"))]


def _default_locations_work(cache_dir: str) -> bool:
    """Whether numba finds a writable cache location for the modules of every folder."""
    if cache_dir and _writable(cache_dir):
        return True
    user_wide = _user_wide_cache_dir()
    if user_wide is not None and _writable(user_wide):
        return True
    return all(_writable(folder / "__pycache__") for folder in _source_folders())


def _private_temp_cache():
    """A folder of the temporary directory that only this user can write, or ``None``."""
    uid = os.getuid() if hasattr(os, "getuid") else None
    suffix = "user" if uid is None else str(uid)
    folder = Path(tempfile.gettempdir()) / f"skautomata-numba-cache-{suffix}"
    try:
        folder.mkdir(mode=0o700, exist_ok=True)
        info = folder.stat()
        # another user's folder could hold cache files we would load: never use it
        if uid is not None and (info.st_uid != uid or info.st_mode & 0o022):
            folder = Path(tempfile.mkdtemp(prefix="skautomata-numba-cache-"))
    except OSError:
        try:
            folder = Path(tempfile.mkdtemp(prefix="skautomata-numba-cache-"))
        except OSError:
            return None
    return str(folder) if _writable(folder) else None


def _disable_caching():
    """Compile skautomata's kernels without a cache instead of failing."""
    from numba.core import dispatcher

    original = dispatcher.Dispatcher.enable_caching
    if getattr(original, "_skautomata_fallback", False):
        return

    def enable_caching(self):
        module = getattr(self.py_func, "__module__", "") or ""
        if module == "skautomata" or module.startswith("skautomata."):
            return  # keep numba's NullCache: compile in every process
        original(self)

    enable_caching._skautomata_fallback = True
    dispatcher.Dispatcher.enable_caching = enable_caching


def ensure_numba_cache() -> str:
    """Give numba a writable cache location for the kernels, or turn their caching off.

    Returns
    -------
    status : {"default", "temporary", "disabled"}
        ``"default"``: numba's own locations work (nothing changed);
        ``"temporary"``: ``NUMBA_CACHE_DIR`` now points at a private folder of
        the temporary directory; ``"disabled"``: the kernels compile without a
        cache. The last two issue one :class:`NumbaCacheWarning`.
    """
    from numba.core import config

    cache_dir = config.CACHE_DIR or os.environ.get("NUMBA_CACHE_DIR", "")
    if _default_locations_work(cache_dir):
        return "default"
    where = f"NUMBA_CACHE_DIR={cache_dir!r}, " if cache_dir else ""
    tried = f"{where}the package's __pycache__ folders and the user cache"
    folder = _private_temp_cache()
    if folder is not None:
        os.environ["NUMBA_CACHE_DIR"] = folder   # also for worker processes
        config.CACHE_DIR = folder
        warn(f"skautomata: numba cannot write its cache ({tried}); compiled kernels "
             f"are cached in {folder} instead. Set NUMBA_CACHE_DIR to a writable "
             "folder to choose.", NumbaCacheWarning)
        return "temporary"
    _disable_caching()
    warn(f"skautomata: numba cannot write its cache ({tried}, nor the temporary "
         "directory); the kernels are compiled in every process, without a cache. "
         "Set NUMBA_CACHE_DIR to a writable folder to cache them.",
         NumbaCacheWarning)
    return "disabled"
