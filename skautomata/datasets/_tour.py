"""The tractor's motion along a route: smoothed path, speed profile with stops."""

from __future__ import annotations

import numpy as np
from sklearn.utils import Bunch, check_random_state

_DS = 0.1  # arc-length step of the internal path grid, metres


def _resample(route, ds):
    legs = np.diff(route, axis=0)
    lengths = np.hypot(legs[:, 0], legs[:, 1])
    if np.any(lengths <= 0):
        raise ValueError("route has repeated consecutive waypoints")
    cum = np.concatenate([[0.0], np.cumsum(lengths)])
    s = np.arange(0.0, cum[-1] + 1e-9, ds)
    xy = np.column_stack([np.interp(s, cum, route[:, 0]), np.interp(s, cum, route[:, 1])])
    leg = np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(legs) - 1)
    return s, xy, leg


def _smooth(xy, window):
    if window < 2 or len(xy) < 3:
        return xy
    kernel = np.ones(window) / window
    pad = window // 2
    padded = np.pad(xy, ((pad, window - 1 - pad), (0, 0)), mode="edge")
    smooth = np.column_stack([np.convolve(padded[:, k], kernel, mode="valid") for k in range(2)])
    # fade the smoothing out towards both ends so that the tour starts and
    # ends exactly at the first and last waypoints
    i = np.arange(len(xy))
    w = np.clip(np.minimum(i, len(xy) - 1 - i) / window, 0.0, 1.0)[:, None]
    return w * smooth + (1 - w) * xy


def make_tour(route, route_speed, *, n_frames=2281, n_stops=5, stop_duration=(4.0, 15.0),
              accel=0.5, corner_radius=3.0, pose_noise=(0.02, 0.005), speed_noise=0.02,
              random_state=None):
    """Drive a route and sample the motion at equally spaced frame times.

    The route's corners are rounded, the cruise speed of each leg is reached
    and left with bounded acceleration, and the tractor stands still at the
    start, at the end and at ``n_stops`` random places on the way.

    Parameters
    ----------
    route : ndarray of shape (n_waypoints, 2)
    route_speed : ndarray of shape (n_waypoints - 1,)
        Cruise speed per leg, m/s.
    n_frames : int, default=2281
        Number of frames, equally spaced in time over the whole tour.
    n_stops : int, default=5
        Stops on the way (besides the start and the end).
    stop_duration : (float, float), default=(4.0, 15.0)
        Range of a stop's duration, seconds (uniform).
    accel : float, default=0.5
        Largest acceleration and deceleration, m/s^2.
    corner_radius : float, default=3.0
        Rough radius of the rounded corners, metres.
    pose_noise : (float, float), default=(0.02, 0.005)
        Standard deviation of the measured position (m) and heading (rad).
    speed_noise : float, default=0.02
        Standard deviation of the measured speed while moving, m/s.
    random_state : int, RandomState instance or None

    Returns
    -------
    tour : Bunch
        ``time``, ``true_pose`` and ``pose`` (``(n_frames, 3)``: x, y,
        heading), ``speed`` (measured), ``true_speed`` and ``moving`` (0/1).

    Examples
    --------
    >>> import numpy as np
    >>> from skautomata.datasets._tour import make_tour
    >>> t = make_tour(np.array([[0, 0], [50, 0]]), np.array([2.0]), n_frames=100,
    ...               n_stops=0, random_state=0)
    >>> t.pose.shape, int(t.moving[0]), int(t.moving[50])
    ((100, 3), 0, 1)
    """
    route = np.asarray(route, dtype=float)
    route_speed = np.asarray(route_speed, dtype=float)
    if route.ndim != 2 or route.shape[1] != 2 or len(route) < 2:
        raise ValueError(f"route must have shape (n >= 2, 2), got {route.shape}")
    if route_speed.shape != (len(route) - 1,) or np.any(route_speed <= 0):
        raise ValueError("route_speed needs one positive speed per leg")
    if int(n_frames) != n_frames or n_frames < 2:
        raise ValueError(f"n_frames must be an integer >= 2, got {n_frames}")
    if int(n_stops) != n_stops or n_stops < 0:
        raise ValueError(f"n_stops must be a non-negative integer, got {n_stops}")
    if accel <= 0:
        raise ValueError(f"accel must be positive, got {accel}")
    rng = check_random_state(random_state)

    s, xy, leg = _resample(route, _DS)
    xy = _smooth(xy, int(round(2 * corner_radius / _DS)))
    d = np.gradient(xy, axis=0)
    heading = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))

    # speed limit: cruise speed, slower in tight turns, zero at stops
    curvature = np.abs(np.gradient(heading)) / _DS
    v = np.minimum(route_speed[leg], np.sqrt(0.4 / np.maximum(curvature, 1e-6)))
    stop_at = np.sort(rng.randint(int(0.03 * len(s)), int(0.97 * len(s)), size=int(n_stops)))
    dwell = np.zeros(len(s))
    dwell[stop_at] = rng.uniform(*stop_duration, size=int(n_stops))
    dwell[0] = dwell[-1] = rng.uniform(3.0, 6.0)
    v[dwell > 0] = 0.0
    v[0] = v[-1] = 0.0
    # bounded acceleration: v^2 <= v_prev^2 + 2 a ds, forward then backward
    for rng_idx in (range(1, len(v)), range(len(v) - 2, -1, -1)):
        step = -1 if rng_idx.step == 1 else 1
        for i in rng_idx:
            v[i] = min(v[i], np.sqrt(v[i + step] ** 2 + 2 * accel * _DS))

    v_mid = 0.5 * (v[1:] + v[:-1])
    dt = _DS / np.maximum(v_mid, 1e-3)
    # timeline: each node is reached, then held for its dwell time
    t_arrive = np.concatenate([[0.0], np.cumsum(dt + dwell[:-1])])
    t_leave = t_arrive + dwell
    t_nodes = np.column_stack([t_arrive, t_leave]).ravel()
    s_nodes = np.repeat(s, 2)
    v_nodes = np.column_stack([np.where(dwell > 0, 0.0, v), np.where(dwell > 0, 0.0, v)]).ravel()
    time = np.linspace(0.0, t_nodes[-1], int(n_frames))
    s_frame = np.interp(time, t_nodes, s_nodes)
    true_speed = np.interp(time, t_nodes, v_nodes)
    true_pose = np.column_stack([np.interp(s_frame, s, xy[:, 0]), np.interp(s_frame, s, xy[:, 1]),
                                 np.interp(s_frame, s, heading)])
    moving = (true_speed > 0.05).astype(np.int64)
    pose = true_pose.copy()
    pose[:, :2] += pose_noise[0] * rng.standard_normal((len(time), 2))
    pose[:, 2] += pose_noise[1] * rng.standard_normal(len(time))
    speed = np.where(moving == 1, true_speed + speed_noise * rng.standard_normal(len(time)), 0.0)
    return Bunch(time=time, true_pose=true_pose, pose=pose, speed=np.maximum(speed, 0.0),
                 true_speed=true_speed, moving=moving, arc_length=s_frame)
