"""The public real data sets: packaged copies, an offline folder, bounded downloads.

A loader called without a path looks for a registered file in this order:

1. the packaged copy: the two CC BY 4.0 UCI data sets (occupancy and
   wall-following) ship inside the package, gzip-compressed, and are
   checked against their SHA-256 when read; nothing else is looked at;
2. the offline folder, ``<data home>/<relative path>`` (see
   :func:`get_data_home`: the folder named by ``SKAUTOMATA_DATA``, else the
   project's offline copy ``../shared/data``, else the user cache);
3. a download (:func:`fetch_file`), only for files that are not shipped:
   the CARMEN laser logs, which carry no licence to redistribute them.
   They have no public address here, so a mirror must be named with
   ``SKAUTOMATA_DATA_URL``.

A download is bounded: an overall deadline besides the per-read timeout, at
most the file's known size (a larger ``Content-Length`` is refused before
reading, a longer body as soon as it passes the size), its SHA-256 checked.
It is written to a temporary file beside the target and renamed only once
complete and checked; on any failure, an interruption included, the
temporary file and the folders the download created are removed.
"""

from __future__ import annotations

import gzip
import hashlib
import math
import os
import socket
import stat
import tempfile
import threading
import time
import urllib.parse
import urllib.request
import zlib
from numbers import Real
from pathlib import Path
from typing import NamedTuple

from ._paths import get_data_home, shared_data_dir, user_cache_dir

#: Environment variable naming a mirror laid out like the data home:
#: ``$SKAUTOMATA_DATA_URL/occupancy/datatest.txt`` and so on.
DATA_URL_ENV = "SKAUTOMATA_DATA_URL"

_OCCUPANCY_COPY = ("https://raw.githubusercontent.com/ahmetaydin-aa/room-occupancy-detection/"
                   "c2df5dffde00013955dc107758fdd572f4e96852/")
_WALL_COPY = ("https://raw.githubusercontent.com/Transcendence-ML-Python/"
              "robot-sensor-data-classification-ml/26b6938695cbc5bcd188c0d0cb781ef2ab9145e8/")

_PACKAGE_DATA = Path(__file__).resolve().parent / "data"


class DataFile(NamedTuple):
    """What is known of a registered file: its checksum, address and size."""

    sha256: str
    url: str | None
    size: int


#: File (relative to the data home) -> (SHA-256, default download address,
#: size in bytes). The UCI addresses are public copies pinned to one commit,
#: in the layout the loaders read (occupancy: no row-number column;
#: wall-following: a header row); the CARMEN logs have no public address
#: here (a mirror is needed). The checksums and sizes are those of the
#: project's offline copy, so a copy that differs by one byte is refused.
REGISTRY = {
    "occupancy/datatraining.txt": DataFile(
        "f761c315b11cfc7b04efb4401b5d4017830ce1efb73dbaf190e0a5d1c6aa2212",
        _OCCUPANCY_COPY + "datatraining.txt", 540780),
    "occupancy/datatest.txt": DataFile(
        "3c99c3a9ad6e5de8d734ba1c3f2e0a7300832826478225f5a6a8519d7e3b5f07",
        _OCCUPANCY_COPY + "datatest.txt", 182971),
    "occupancy/datatest2.txt": DataFile(
        "e70f733dc980b26950d071227a66f68dc6ef54ee48ec7eb9f5ee62230daeab5f",
        _OCCUPANCY_COPY + "datatest2.txt", 652011),
    "wall_following/sensor_readings_24.data": DataFile(
        "d16340156958f2317c63a93418ab9aa7d60ad0d07869c2e5854d6f14a0755317",
        _WALL_COPY + "sensor_readings_24.data", 870516),
    "carmen/freiburg-079-corrected.log.gz": DataFile(
        "0631d30baf4b9d1d209af47da9096e876e1b4cb3d5a2d68ef9c39c5a2360a466", None, 2043193),
    "carmen/freiburg-101-corrected.log.gz": DataFile(
        "7792de88bcb050f8edba92914aea75e8ec2fb73b483c01903bd2753aa655e982", None, 223460),
    "carmen/intel-corrected.log.gz": DataFile(
        "71bef16e9926506cf7417995ef35ace09dbd5de067fd042a3aab85188b5480dc", None, 448366),
}

#: Files shipped inside the package (``datasets/data/<folder>_<name>.gz``).
PACKAGED = ("occupancy/datatraining.txt", "occupancy/datatest.txt", "occupancy/datatest2.txt",
            "wall_following/sensor_readings_24.data")

#: Where each data set comes from (its home page and licence).
SOURCES = {
    "occupancy": ("UCI Machine Learning Repository, Occupancy Detection (Candanedo & "
                  "Feldheim, 2016), https://archive.ics.uci.edu/dataset/357/occupancy+detection, "
                  "CC BY 4.0"),
    "wall_following": ("UCI Machine Learning Repository, Wall-Following Robot Navigation Data "
                       "(Freire et al., 2009), "
                       "https://archive.ics.uci.edu/dataset/194/wall+following+robot+navigation"
                       "+data, CC BY 4.0"),
    "carmen": ("The Robotics Data Set Repository (Radish), CARMEN logs with corrected poses; "
               "no licence to redistribute them, so they are never shipped"),
}

_CHUNK = 1 << 16


class DataDownloadError(ValueError):
    """A real data file could not be fetched, or did not match its checksum.

    Examples
    --------
    >>> from skautomata.datasets import DataDownloadError
    >>> issubclass(DataDownloadError, ValueError)
    True
    """


def packaged_copy(relpath):
    """The compressed copy of ``relpath`` shipped in the package, or ``None``.

    Examples
    --------
    >>> from skautomata.datasets._fetch import packaged_copy
    >>> packaged_copy("occupancy/datatest.txt").name
    'occupancy_datatest.txt.gz'
    >>> packaged_copy("carmen/intel-corrected.log.gz") is None
    True
    """
    if relpath not in PACKAGED:
        return None
    path = _PACKAGE_DATA / (relpath.replace("/", "_") + ".gz")
    return path if path.is_file() else None


def read_registered(relpath):
    """The bytes of a registered file, from the first place of the lookup order.

    Parameters
    ----------
    relpath : str
        A key of :data:`REGISTRY`.

    Returns
    -------
    where : Path
        The file read: the packaged copy (compressed), or the file in the
        data home (see :func:`fetch_file`).
    raw : bytes
        The file's content, uncompressed; a packaged copy is checked against
        the file's SHA-256.

    Raises
    ------
    ValueError
        If the packaged copy is damaged, or (:class:`DataDownloadError`) the
        file is not packaged, not in the data home and cannot be downloaded.

    Examples
    --------
    >>> from skautomata.datasets._fetch import read_registered
    >>> where, raw = read_registered("occupancy/datatest.txt")
    >>> where.name, raw[:7]
    ('occupancy_datatest.txt.gz', b'"Date",')
    """
    packaged = packaged_copy(relpath)
    if packaged is None:
        path = fetch_file(relpath)
        return path, path.read_bytes()
    try:
        raw = gzip.decompress(packaged.read_bytes())
    except (OSError, EOFError, zlib.error) as exc:
        raise ValueError(f"{packaged}: the packaged copy of {relpath} is damaged ({exc}); "
                         "reinstall skautomata, or pass the file's path") from None
    sha = hashlib.sha256(raw).hexdigest()
    if sha != REGISTRY[relpath].sha256:
        raise ValueError(f"{packaged}: the packaged copy of {relpath} is damaged (SHA-256 {sha}, "
                         f"expected {REGISTRY[relpath].sha256}); reinstall skautomata, or pass "
                         "the file's path")
    return packaged, raw


#: The address schemes a mirror may use: the others (ftp, data, ...) are not read.
_SCHEMES = ("http", "https", "file")


def _check_base(base, name):
    """Refuse a mirror address of another scheme than http, https or file."""
    if not isinstance(base, str):
        raise DataDownloadError(f"{name} must be a str (an http://, https:// or file:// "
                                f"address), got {type(base).__name__}")
    scheme = urllib.parse.urlsplit(base).scheme.lower()
    if scheme not in _SCHEMES:
        raise DataDownloadError(f"{name} must be an http://, https:// or file:// address, "
                                f"got {base!r}")


def _url(relpath, base_url):
    base = base_url if base_url is not None else os.environ.get(DATA_URL_ENV)
    if base:
        _check_base(base, "base_url" if base_url is not None else DATA_URL_ENV)
        return base.rstrip("/") + "/" + relpath
    return REGISTRY[relpath].url


def _check_seconds(name, value):
    """``value`` as a float number of seconds: positive, ``inf`` for no limit."""
    if isinstance(value, bool) or not isinstance(value, Real) or math.isnan(value) \
            or value <= 0:
        raise ValueError(f"{name} must be a positive number of seconds (inf for no limit), "
                         f"got {value!r}")
    return float(value)


def fetch_file(relpath, data_home=None, *, base_url=None, timeout=30.0, deadline=300.0):
    """Path of a registered data file, downloading it into the data home if needed.

    Parameters
    ----------
    relpath : str
        File relative to the data home, a key of :data:`REGISTRY` (e.g.
        ``"carmen/intel-corrected.log.gz"``).
    data_home : str or Path, default=None
        See :func:`get_data_home`.
    base_url : str, default=None
        Mirror laid out like the data home; default: the environment
        variable ``SKAUTOMATA_DATA_URL``, else the file's public address in
        :data:`REGISTRY` (the CARMEN logs have none). Only ``http://``,
        ``https://`` and ``file://`` addresses are read (another scheme is a
        :class:`DataDownloadError` naming ``base_url`` or the variable);
        from a ``file://`` mirror only a regular file is read (a FIFO, a
        device or a folder is refused, never waited on).
    timeout : float, default=30.0
        Seconds to wait for the connection and for each read; ``math.inf``
        waits as long as the server takes (then only ``deadline`` bounds
        the download).
    deadline : float, default=300.0
        Seconds the whole download may take; past it the download is
        abandoned, whatever the server still sends (a ``file://`` mirror:
        checked between reads). ``math.inf``: no overall deadline. Both
        must be positive numbers (not NaN, not a bool), or a ``ValueError``
        names them.

    Returns
    -------
    path : Path
        The file on disk. An existing file in the data home is returned as
        is (nothing is downloaded). Otherwise the file is downloaded into
        the data home, or into the user cache when the data home is the
        read-only offline copy, and its size and SHA-256 are checked. The
        loaders read the packaged copies of the UCI tables first and call
        this only for the files that are not shipped.

    Raises
    ------
    DataDownloadError
        If the download fails, takes longer than ``deadline``, sends more
        than the file's known size or does not match its checksum; the
        message names the address and the reason. Nothing is kept: no
        partial or temporary file, no folder the download created. A
        ``ValueError`` like the loaders' own. An interruption
        (``KeyboardInterrupt``) cleans up the same way and is raised as is.
    ValueError
        An unknown ``relpath``, or a ``timeout`` or ``deadline`` that is not
        a positive number (NaN, zero, negative, a bool or a string).

    Examples
    --------
    >>> from skautomata.datasets import fetch_file
    >>> path = fetch_file("carmen/intel-corrected.log.gz")  # doctest: +SKIP
    """
    if relpath not in REGISTRY:
        raise ValueError(f"unknown data file {relpath!r}; known: {', '.join(REGISTRY)}")
    timeout = _check_seconds("timeout", timeout)
    deadline = _check_seconds("deadline", deadline)
    if base_url is not None:
        _check_base(base_url, "base_url")
    home = get_data_home(data_home)
    local = home / relpath
    if local.is_file():
        return local
    target = home
    if data_home is None and not os.environ.get("SKAUTOMATA_DATA") and home == shared_data_dir():
        target = user_cache_dir()  # the offline copy lacks this file: never write into it
        if (target / relpath).is_file():
            return target / relpath
    return _download(relpath, target, base_url, timeout, deadline)


class _Watchdog:
    """Shuts the sockets of the download's connections down when the deadline passes.

    A read that is blocked (a server sending one byte now and then, or
    nothing) then returns at once, whatever phase the download is in.
    """

    def __init__(self, seconds):
        self.expired = False
        self._connections = []
        self._lock = threading.Lock()
        self._timer = None
        if math.isfinite(seconds):  # no deadline: nothing to watch for
            self._timer = threading.Timer(seconds, self._expire)
            self._timer.daemon = True
            self._timer.start()

    def watch(self, connection):
        """Called once ``connection`` is connected: shut it at once if the deadline has passed."""
        with self._lock:
            self._connections.append(connection)
            if self.expired:
                self._shut(connection)

    def _expire(self):
        with self._lock:
            self.expired = True
            for connection in self._connections:
                self._shut(connection)

    @staticmethod
    def _shut(connection):
        sock = getattr(connection, "sock", None)
        if sock is not None:
            try:
                sock.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass

    def cancel(self):
        if self._timer is not None:
            self._timer.cancel()


class _LocalFile:
    """A regular file of a ``file://`` mirror, read like a response (never a FIFO or device)."""

    def __init__(self, url):
        parts = urllib.parse.urlsplit(url)
        if parts.netloc not in ("", "localhost"):
            raise _Abandon(f"a file:// address names the host {parts.netloc!r}; give "
                           "file:///path/of/the/mirror")
        path = urllib.request.url2pathname(parts.path)
        # non-blocking: opening a FIFO that no process writes to would wait forever
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
        mode = os.fstat(fd).st_mode
        if not stat.S_ISREG(mode):
            os.close(fd)
            kind = ("a folder" if stat.S_ISDIR(mode) else "a FIFO" if stat.S_ISFIFO(mode)
                    else "a device" if stat.S_ISCHR(mode) or stat.S_ISBLK(mode) else "a socket")
            raise _Abandon(f"{path} is {kind}, not a regular file; a file:// mirror must hold "
                           "the files themselves")
        self._file = os.fdopen(fd, "rb", buffering=0)
        self.headers = {"Content-Length": str(os.fstat(fd).st_size)}

    def read(self, n):
        return self._file.read(n)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self._file.close()


def _opener(watchdog):
    """A urllib opener (proxies and redirects as usual) whose connections the watchdog sees."""

    class Watched:
        def do_open(self, http_class, req, **kwargs):
            def connection(host, **kw):
                conn = http_class(host, **kw)
                connect = conn.connect

                def watched_connect():
                    connect()  # bounded by the socket timeout, itself at most the deadline
                    watchdog.watch(conn)
                conn.connect = watched_connect
                return conn
            return super().do_open(connection, req, **kwargs)

    class HTTP(Watched, urllib.request.HTTPHandler):
        pass

    class HTTPS(Watched, urllib.request.HTTPSHandler):
        pass

    return urllib.request.build_opener(HTTP, HTTPS)


def _missing_folders(folder):
    """``folder`` and its ancestors that do not exist yet, deepest first."""
    missing = []
    while not folder.exists() and folder.parent != folder:
        missing.append(folder)
        folder = folder.parent
    return missing


def _download(relpath, target, base_url, timeout, deadline):
    info = REGISTRY[relpath]
    url = _url(relpath, base_url)
    dest = target / relpath
    hint = (f"put the file at {dest} yourself (origin: {SOURCES[relpath.split('/')[0]]}), "
            f"set {DATA_URL_ENV} to a mirror, or set SKAUTOMATA_DATA to a folder that holds it")
    if url is None:
        raise DataDownloadError(f"{relpath} is not in {target} and has no public download "
                                f"address; {hint}")
    start = time.monotonic()
    watchdog = _Watchdog(deadline)
    created, tmp, received = [], None, 0
    try:
        try:
            if urllib.parse.urlsplit(url).scheme.lower() == "file":
                response = _LocalFile(url)
            else:
                wait = min(timeout, deadline)
                response = _opener(watchdog).open(url, timeout=wait if math.isfinite(wait)
                                                  else None)
        except _Abandon:
            raise
        except Exception as exc:  # URLError, HTTPError, a socket timeout, bad headers, ...
            if watchdog.expired or time.monotonic() - start >= deadline:
                raise _Abandon(f"no answer within the deadline of {deadline:g} s") from None
            raise _Abandon(_reason(exc)) from None
        with response:
            if watchdog.expired:  # the headers were cut short by the watchdog
                raise _Abandon(f"no answer within the deadline of {deadline:g} s")
            announced = response.headers.get("Content-Length")
            if announced is not None and announced.strip().isdigit() \
                    and int(announced) > info.size:
                raise _Abandon(f"the server announces {int(announced)} bytes, more than the "
                               f"file's {info.size}")
            created = _missing_folders(dest.parent)
            dest.parent.mkdir(parents=True, exist_ok=True)
            fd, tmp = tempfile.mkstemp(prefix=f".{dest.name}.", suffix=".part", dir=dest.parent)
            digest = hashlib.sha256()
            read = getattr(response, "read1", response.read)
            with os.fdopen(fd, "wb") as out:
                while True:
                    try:
                        chunk = read(min(_CHUNK, info.size + 1 - received))
                    except Exception as exc:  # a reset, http.client.IncompleteRead, ...
                        chunk, error = b"", exc
                    else:
                        error = None
                    if watchdog.expired or time.monotonic() - start >= deadline:
                        raise _Abandon(f"not complete within the deadline of {deadline:g} s "
                                       f"({received} of {info.size} bytes received)")
                    if error is not None:
                        raise _Abandon(f"the transfer broke off after {received} of "
                                       f"{info.size} bytes ({_reason(error)})")
                    if not chunk:
                        break
                    received += len(chunk)
                    if received > info.size:
                        raise _Abandon(f"the server sends more than the file's {info.size} "
                                       "bytes")
                    digest.update(chunk)
                    out.write(chunk)
        if received != info.size:
            raise _Abandon(f"the body ended after {received} of {info.size} bytes")
        if digest.hexdigest() != info.sha256:
            raise DataDownloadError(
                f"the file downloaded from {url} does not match the checksum of {relpath} "
                f"(expected SHA-256 {info.sha256}); it was not kept. The server holds another "
                f"version of the file: {hint}")
        os.replace(tmp, dest)
        tmp, created = None, []
    except _Abandon as exc:
        raise DataDownloadError(f"cannot download {relpath} from {url}: {exc}; "
                                f"{hint}") from None
    except DataDownloadError:
        raise
    except Exception as exc:  # e.g. a data home that cannot be written to
        raise DataDownloadError(f"cannot download {relpath} from {url}: {_reason(exc)}; "
                                f"{hint}") from None
    finally:  # also on KeyboardInterrupt: nothing partial stays behind
        watchdog.cancel()
        if tmp is not None:
            try:
                os.unlink(tmp)
            except OSError:
                pass
        for folder in created:
            try:
                folder.rmdir()
            except OSError:  # not empty: another process has put something there
                break
    return dest


class _Abandon(Exception):
    """Why a download was given up (turned into a :class:`DataDownloadError`)."""


def _reason(exc):
    text = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
    return f"{type(exc).__name__}: {text[:200]}" if text else type(exc).__name__
