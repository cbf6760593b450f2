"""Where the real data sets live when they are not the packaged copies."""

from __future__ import annotations

import os
from pathlib import Path


def shared_data_dir() -> Path:
    """The project's offline copy of the real data: ``<project>/../shared/data``.

    Returns
    -------
    Path
        The folder; it exists in the project's checkout (and in CI), not in
        a clean clone or an installed package.

    Examples
    --------
    >>> from skautomata.datasets._paths import shared_data_dir
    >>> shared_data_dir().parts[-2:]
    ('shared', 'data')
    """
    # skautomata/datasets/_paths.py -> project root is parents[2]
    return Path(__file__).resolve().parents[2].parent / "shared" / "data"


def user_cache_dir() -> Path:
    """Folder that downloaded data sets go to when no other data home is set.

    Returns
    -------
    Path
        ``$XDG_CACHE_HOME/skautomata`` (``~/.cache/skautomata`` on Linux;
        the platform's cache folder elsewhere, as :func:`pooch.os_cache`).

    Examples
    --------
    >>> from skautomata.datasets._paths import user_cache_dir
    >>> user_cache_dir().name
    'skautomata'
    """
    try:
        import pooch
    except ImportError:  # pragma: no cover - a declared dependency
        base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
        return Path(base) / "skautomata"
    return Path(pooch.os_cache("skautomata"))


def get_data_home(data_home=None) -> Path:
    """Folder of the real data sets that are not shipped with the package.

    The UCI occupancy and wall-following tables ship inside the package and
    are read from there (see :func:`load_occupancy`); this folder matters
    for the CARMEN laser logs, which may not be redistributed, and for
    :func:`fetch_file`.

    Parameters
    ----------
    data_home : str or Path, optional
        Returned as is when given. Otherwise the environment variable
        ``SKAUTOMATA_DATA`` if set; else the project's offline copy
        ``<project>/../shared/data`` when it exists; else the user cache
        folder (``~/.cache/skautomata`` on Linux), into which
        :func:`fetch_file` downloads.

    Returns
    -------
    Path
        The folder; it may not exist.

    Examples
    --------
    >>> from skautomata.datasets import get_data_home
    >>> get_data_home("some/folder").as_posix()
    'some/folder'
    """
    if data_home is not None:
        return Path(data_home)
    env = os.environ.get("SKAUTOMATA_DATA")
    if env:
        return Path(env)
    shared = shared_data_dir()
    if shared.is_dir():
        return shared
    return user_cache_dir()

