"""Where the real data sets live by default."""

from __future__ import annotations

import os
from pathlib import Path


def get_data_home(data_home=None) -> Path:
    """Folder of the real data sets.

    Parameters
    ----------
    data_home : str or Path, optional
        Returned as is when given. Otherwise the environment variable
        ``SKAUTOMATA_DATA`` if set, else ``shared/data`` beside the project
        folder (``<project>/../shared/data``).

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
    # skautomata/datasets/_paths.py -> project root is parents[2]
    return Path(__file__).resolve().parents[2].parent / "shared" / "data"


def resolve_file(path, default_name, subfolder):
    """``path`` if given, else ``<data home>/<subfolder>/<default_name>``; must exist."""
    p = Path(path) if path is not None else get_data_home() / subfolder / default_name
    if p.is_dir():
        p = p / default_name
    if not p.is_file():
        raise ValueError(f"data file not found: {p}")
    return p
