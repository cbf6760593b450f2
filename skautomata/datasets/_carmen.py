"""Reader of CARMEN log files (2-D laser logs, e.g. from the Radish repository).

Understood messages (other lines, ``#`` comments and blank lines are skipped):

* ``FLASER n r_1 .. r_n x y theta odom_x odom_y odom_theta ipc_time host log_time``
  (and ``RLASER``, the rear laser): old-style laser, 180 degrees starting at
  -90 degrees; ``x y theta`` is the (corrected) laser pose.
* ``ROBOTLASER1 type start_angle fov resolution max_range accuracy
  remission_mode n r_1 .. r_n n_rem rem_1 .. laser_x laser_y laser_theta
  robot_x robot_y robot_theta tv rv forward_safety side_safety turn_axis
  ipc_time host log_time`` (and ``ROBOTLASER2``).
* ``ODOM x y theta tv rv accel ipc_time host log_time``.
* ``PARAM name value ...``: kept in ``meta["params"]``.
"""

from __future__ import annotations

import gzip
import zlib
from pathlib import Path

import numpy as np

from ._fetch import fetch_file
from ._recording import SensorRecording

_LASERS = {"front": ("FLASER", "ROBOTLASER1"), "rear": ("RLASER", "ROBOTLASER2")}


def _open(path):
    with open(path, "rb") as fh:
        magic = fh.read(2)
    if magic == b"\x1f\x8b":
        return gzip.open(path, "rt", encoding="ascii", errors="replace")
    return open(path, "rt", encoding="ascii", errors="replace")


def _flaser_angles(n):
    # old CARMEN logs drop the last beam of a 181/361-beam SICK scan
    if n in (180, 360, 720):
        return -np.pi / 2 + np.arange(n) * (np.pi / n)
    return np.linspace(-np.pi / 2, np.pi / 2, n)


def _floats(tokens, lineno, what):
    try:
        return [float(t) for t in tokens]
    except ValueError as exc:
        raise ValueError(f"line {lineno}: malformed {what} message: {exc}") from None


def _parse_flaser(tok, lineno):
    try:
        n = int(tok[1])
    except (IndexError, ValueError):
        raise ValueError(f"line {lineno}: malformed {tok[0]} message: "
                         "no number of readings") from None
    if n <= 0 or len(tok) < 2 + n + 7:
        raise ValueError(f"line {lineno}: malformed {tok[0]} message: expected {n} readings, "
                         f"6 pose values and a timestamp, got {len(tok) - 2} fields")
    vals = _floats(tok[2:2 + n + 7], lineno, tok[0])
    ranges = np.array(vals[:n])
    pose = vals[n:n + 3]
    stamp = vals[n + 6]
    return ranges, _flaser_angles(n), pose, stamp, None


def _parse_robotlaser(tok, lineno):
    try:
        start, fov, res, max_range = (float(t) for t in tok[2:6])
        n = int(tok[8])
        ranges = np.array(_floats(tok[9:9 + n], lineno, tok[0]))
        k = 9 + n
        n_rem = int(tok[k])
        k += 1 + n_rem
        rest = _floats(tok[k:k + 12], lineno, tok[0])
    except (IndexError, ValueError) as exc:
        raise ValueError(f"line {lineno}: malformed {tok[0]} message: {exc}") from None
    if len(ranges) != n or len(rest) < 12:
        raise ValueError(f"line {lineno}: malformed {tok[0]} message: truncated")
    angles = start + res * np.arange(n)
    return ranges, angles, rest[0:3], rest[11], max_range


def _read_messages(fh, old_tag, new_tag):
    """Laser, odometry and parameter messages of an open log, in file order."""
    scans, poses, stamps, log_max = [], [], [], []
    angles = None
    odometry, params = [], {}
    for lineno, line in enumerate(fh, start=1):
        tok = line.split()
        if not tok or tok[0].startswith("#"):
            continue
        tag = tok[0]
        if tag == old_tag:
            parsed = _parse_flaser(tok, lineno)
        elif tag == new_tag:
            parsed = _parse_robotlaser(tok, lineno)
        elif tag == "ODOM":
            if len(tok) < 8:
                raise ValueError(f"line {lineno}: malformed ODOM message: "
                                 f"expected 7 values, got {len(tok) - 1} fields")
            odometry.append(_floats(tok[1:8], lineno, "ODOM"))
            continue
        elif tag == "PARAM" and len(tok) >= 3:
            params[tok[1]] = tok[2]
            continue
        else:
            continue
        ranges, a, pose, stamp, mr = parsed
        if angles is None:
            angles = a
        elif len(a) != len(angles):
            raise ValueError(f"line {lineno}: {tag} has {len(a)} readings, "
                             f"earlier scans have {len(angles)}")
        scans.append(ranges)
        poses.append(pose)
        stamps.append(stamp)
        if mr is not None:
            log_max.append(mr)
    return scans, poses, stamps, log_max, angles, odometry, params


def load_carmen_log(path=None, *, laser="front", max_range=None, no_return=80.0,
                    moving_threshold=0.05):
    """Read a CARMEN laser log into a :class:`SensorRecording`.

    Parameters
    ----------
    path : str or Path, optional
        The log, plain or gzip-compressed. Defaults to
        ``<data home>/carmen/intel-corrected.log.gz`` (see :func:`get_data_home`);
        the Radish logs are not shipped with the package (no licence to
        redistribute them), so when the file is not there it is downloaded
        from the mirror named by ``SKAUTOMATA_DATA_URL`` (see
        :func:`fetch_file`), or the call fails with a
        :class:`DataDownloadError` saying where to put the file.
    laser : {"front", "rear"}, default="front"
        Which laser's messages to read.
    max_range : float, optional
        Readings at or beyond it become "no return" and read exactly
        ``max_range``. Default: the largest valid reading of the log
        (readings at or beyond ``no_return`` do not count).
    no_return : float, default=80.0
        Readings at or beyond this mean "no return" (Radish logs write
        about 81.9 m).
    moving_threshold : float, default=0.05
        Speed (m/s) above which a frame counts as moving.

    Returns
    -------
    recording : SensorRecording
        ``scans`` (one row per laser message, in file order; all must have
        the same number of beams), ``pose`` the corrected laser pose, ``time``
        seconds since the first scan (held constant where the log's clock
        steps back), ``speed`` from the pose track, ``moving``, empty
        ``clouds``, no ``zone``; ``meta`` holds ``params``, ``odometry``
        (``(k, 7)``: x, y, theta, tv, rv, accel, time), ``raw_time`` (the
        log's time stamps), ``n_time_reversals`` and ``source``.

    Raises
    ------
    ValueError
        If the file is missing (the default log: not in the data home and
        not downloadable, :class:`DataDownloadError`), has no laser
        message, is a truncated or corrupted gzip file, or a line is
        malformed (the message names the file and the line number).

    Examples
    --------
    >>> import gzip, os, tempfile
    >>> from skautomata.datasets import load_carmen_log
    >>> line = "FLASER 3 1.0 81.9 2.0 0 0 0 0 0 0 {t} host {t}\\n"
    >>> fname = os.path.join(tempfile.mkdtemp(), "tiny.log.gz")
    >>> with gzip.open(fname, "wt") as f:
    ...     _ = f.write(line.format(t=0.0) + line.format(t=0.5))
    >>> rec = load_carmen_log(fname)
    >>> rec.scans.tolist(), rec.max_range
    ([[1.0, 2.0, 2.0], [1.0, 2.0, 2.0]], 2.0)
    """
    if laser not in _LASERS:
        raise ValueError(f"laser must be 'front' or 'rear', got {laser!r}")
    if path is None:
        path = fetch_file("carmen/intel-corrected.log.gz")
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"CARMEN log not found: {path}")
    old_tag, new_tag = _LASERS[laser]
    try:
        with _open(path) as fh:
            scans, poses, stamps, log_max, angles, odometry, params = _read_messages(
                fh, old_tag, new_tag)
    except (EOFError, zlib.error, gzip.BadGzipFile) as exc:
        raise ValueError(f"{path}: truncated or corrupted gzip file ({exc})") from None
    except ValueError as exc:  # a malformed line: say which file
        raise ValueError(f"{path}: {exc}") from None
    if not scans:
        raise ValueError(f"{path}: no {old_tag} or {new_tag} messages found")
    scans = np.array(scans, dtype=float)
    no_ret = ~np.isfinite(scans) | (scans >= no_return) | (scans <= 0)
    if log_max:
        no_ret |= scans >= min(log_max)
    if max_range is None:
        valid = scans[~no_ret]
        max_range = float(valid.max()) if valid.size else float(no_return)
    if max_range <= 0:
        raise ValueError(f"max_range must be positive, got {max_range}")
    scans[no_ret] = max_range
    scans = np.minimum(scans, max_range)
    stamps = np.array(stamps)
    # some logs (e.g. intel) have a few time stamps that step back; keep the
    # file order and hold the clock instead
    time = np.maximum.accumulate(stamps - stamps[0])
    pose = np.array(poses)
    if len(pose) > 1:
        step = np.hypot(np.diff(pose[:, 0]), np.diff(pose[:, 1]))
        dt = np.diff(time)
        v = np.where(dt > 0, step / np.where(dt > 0, dt, 1.0), 0.0)
        speed = np.concatenate([[v[0]], 0.5 * (v[1:] + v[:-1]), [v[-1]]]) if len(v) > 1 \
            else np.repeat(v, 2)
    else:
        speed = np.zeros(1)
    n = len(scans)
    try:
        return SensorRecording(
            time=time, scans=scans, scan_angles=np.asarray(angles, dtype=float),
            max_range=float(max_range), clouds=[np.zeros((0, 3)) for _ in range(n)],
            pose=pose, speed=speed, moving=(speed > moving_threshold).astype(np.int64),
            sequence_id=np.full(n, path.name.split(".")[0]),
            meta={"source": str(path.name), "params": params, "start_time": float(stamps[0]),
                  "raw_time": stamps, "n_time_reversals": int(np.sum(np.diff(stamps) < 0)),
                  "odometry": np.array(odometry).reshape(-1, 7)})
    except ValueError as exc:  # e.g. beam angles from the log that are not increasing
        raise ValueError(f"{path}: {exc}") from None
