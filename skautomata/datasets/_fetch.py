"""Fetching the public real data sets into the data home, with checksums.

The loaders read ``<data home>/<relative path>``. When a file is not there
it is downloaded once with :mod:`pooch` (which checks its SHA-256 and keeps
nothing that does not match) and read from the data home afterwards. A copy
already on disk (the project's offline copy in ``../shared/data``, or a
folder named by ``SKAUTOMATA_DATA``) is always used first: nothing is then
downloaded.
"""

from __future__ import annotations

import os
from pathlib import Path

from ._paths import get_data_home, shared_data_dir, user_cache_dir

#: Environment variable naming a mirror laid out like the data home:
#: ``$SKAUTOMATA_DATA_URL/occupancy/datatest.txt`` and so on.
DATA_URL_ENV = "SKAUTOMATA_DATA_URL"

_OCCUPANCY_COPY = ("https://raw.githubusercontent.com/ahmetaydin-aa/room-occupancy-detection/"
                   "c2df5dffde00013955dc107758fdd572f4e96852/")
_WALL_COPY = ("https://raw.githubusercontent.com/Transcendence-ML-Python/"
              "robot-sensor-data-classification-ml/26b6938695cbc5bcd188c0d0cb781ef2ab9145e8/")

#: File (relative to the data home) -> (SHA-256, default download address).
#: The addresses are public copies of the UCI files pinned to one commit,
#: in the layout the loaders read (occupancy: no row-number column;
#: wall-following: a header row); the checksums are those of the project's
#: offline copy, so a copy that differs by one byte is refused.
REGISTRY = {
    "occupancy/datatraining.txt": (
        "f761c315b11cfc7b04efb4401b5d4017830ce1efb73dbaf190e0a5d1c6aa2212",
        _OCCUPANCY_COPY + "datatraining.txt"),
    "occupancy/datatest.txt": (
        "3c99c3a9ad6e5de8d734ba1c3f2e0a7300832826478225f5a6a8519d7e3b5f07",
        _OCCUPANCY_COPY + "datatest.txt"),
    "occupancy/datatest2.txt": (
        "e70f733dc980b26950d071227a66f68dc6ef54ee48ec7eb9f5ee62230daeab5f",
        _OCCUPANCY_COPY + "datatest2.txt"),
    "wall_following/sensor_readings_24.data": (
        "d16340156958f2317c63a93418ab9aa7d60ad0d07869c2e5854d6f14a0755317",
        _WALL_COPY + "sensor_readings_24.data"),
}

#: Where each data set comes from (its home page and licence).
SOURCES = {
    "occupancy": ("UCI Machine Learning Repository, Occupancy Detection (Candanedo & "
                  "Feldheim, 2016), https://archive.ics.uci.edu/dataset/357/occupancy+detection, "
                  "CC BY 4.0"),
    "wall_following": ("UCI Machine Learning Repository, Wall-Following Robot Navigation Data "
                       "(Freire et al., 2009), "
                       "https://archive.ics.uci.edu/dataset/194/wall+following+robot+navigation"
                       "+data, CC BY 4.0"),
}


class DataDownloadError(ValueError):
    """A real data file could not be fetched, or did not match its checksum.

    Examples
    --------
    >>> from skautomata.datasets import DataDownloadError
    >>> issubclass(DataDownloadError, ValueError)
    True
    """


def _url(relpath, base_url):
    base = base_url if base_url is not None else os.environ.get(DATA_URL_ENV)
    if base:
        return base.rstrip("/") + "/" + relpath
    return REGISTRY[relpath][1]


def fetch_file(relpath, data_home=None, *, base_url=None):
    """Path of a registered data file, downloading it into the data home if needed.

    Parameters
    ----------
    relpath : str
        File relative to the data home, a key of :data:`REGISTRY` (e.g.
        ``"occupancy/datatest.txt"``).
    data_home : str or Path, default=None
        See :func:`get_data_home`.
    base_url : str, default=None
        Mirror laid out like the data home; default: the environment
        variable ``SKAUTOMATA_DATA_URL``, else the file's public address in
        :data:`REGISTRY`.

    Returns
    -------
    path : Path
        The file on disk. An existing file in the data home is returned as
        is (nothing is downloaded). Otherwise the file is downloaded into
        the data home, or into the user cache when the data home is the
        read-only offline copy, and its SHA-256 is checked.

    Raises
    ------
    DataDownloadError
        If the download fails or the file does not match its checksum (the
        file is then not kept). A ``ValueError`` like the loaders' own.

    Examples
    --------
    >>> from skautomata.datasets import fetch_file
    >>> path = fetch_file("occupancy/datatest.txt")  # doctest: +SKIP
    """
    if relpath not in REGISTRY:
        raise ValueError(f"unknown data file {relpath!r}; known: {', '.join(REGISTRY)}")
    home = get_data_home(data_home)
    local = home / relpath
    if local.is_file():
        return local
    target = home
    if data_home is None and not os.environ.get("SKAUTOMATA_DATA") and home == shared_data_dir():
        target = user_cache_dir()  # the offline copy lacks this file: never write into it
        if (target / relpath).is_file():
            return target / relpath
    return _download(relpath, target, base_url)


def _download(relpath, target, base_url):
    try:
        import pooch
    except ImportError as exc:  # pragma: no cover - a declared dependency
        raise DataDownloadError(f"{relpath} is not in {target} and pooch is not installed "
                                "to download it (pip install pooch)") from exc
    sha, _ = REGISTRY[relpath]
    url = _url(relpath, base_url)
    dest = target / relpath
    hint = (f"put the file at {dest} yourself (origin: {SOURCES[relpath.split('/')[0]]}), "
            f"set {DATA_URL_ENV} to a mirror, or set SKAUTOMATA_DATA to a folder that holds it")
    try:
        dest.parent.mkdir(parents=True, exist_ok=True)
        path = pooch.retrieve(url, known_hash=f"sha256:{sha}", fname=dest.name,
                              path=dest.parent, progressbar=False)
    except ValueError as exc:
        if "hash" in str(exc).lower():
            raise DataDownloadError(
                f"the file downloaded from {url} does not match the checksum of {relpath} "
                f"(expected SHA-256 {sha}); it was not kept. The server holds another "
                f"version of the file: {hint}") from None
        raise DataDownloadError(f"cannot download {relpath} from {url}: {exc}; {hint}") from None
    except Exception as exc:  # network errors (requests), HTTP errors, a read-only folder
        msg = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise DataDownloadError(f"cannot download {relpath} from {url} "
                                f"({type(exc).__name__}: {msg[:200]}); {hint}") from None
    return Path(path)
