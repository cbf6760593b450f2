"""The raw sensor recording: what a tour of the tractor produces, frame by frame.

One container is shared by the orchard simulator, the CARMEN log reader and the
perception transformers, so that every source of raw data feeds the same chain
raw sensors -> perception signals -> quantiser -> automaton.

Frames and units
----------------
* Vehicle frame: x forward, y left, z up, metres; origin on the ground below
  the sensor mount.
* Laser beam ``j`` of frame ``i`` leaves the laser origin ``(0, 0, laser_height)``
  in the horizontal direction ``scan_angles[j]`` (radians, 0 straight ahead,
  positive to the left) and reads ``scans[i, j]`` metres. A beam that hits
  nothing reads exactly ``max_range``.
* Stereo point clouds are ``(m_i, 3)`` arrays of ``(x, y, z)`` in the vehicle
  frame; a frame may have no points (``m_i == 0``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

import numpy as np

#: Codes of ``cloud_labels`` / ``scan_labels``: what a point or beam hit.
HIT_NOTHING, HIT_GROUND, HIT_TRUNK, HIT_FOLIAGE, HIT_PERSON, HIT_STRUCTURE = range(6)
HIT_NAMES = ("nothing", "ground", "trunk", "foliage", "person", "structure")


def _check_scan_angles(angles) -> None:
    """Beam directions must be finite numbers, strictly increasing.

    The perception kernels walk the beams in order and index by angle: a NaN
    or an unordered angle would make them read outside their arrays.
    """
    try:
        a = np.asarray(angles, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"scan_angles must be numbers, got {np.asarray(angles).dtype}") from None
    bad = np.flatnonzero(~np.isfinite(a))
    if bad.size:
        raise ValueError(f"scan_angles[{bad[0]}] is {a[bad[0]]} (beam {bad[0]} of every "
                         "frame); beam directions must be finite")
    back = np.flatnonzero(np.diff(a) <= 0)
    if back.size:
        j = back[0] + 1
        raise ValueError(f"scan_angles must be strictly increasing: beam {j} at {a[j]:.6g} rad "
                         f"does not follow beam {j - 1} at {a[j - 1]:.6g} rad")


@dataclass
class SensorRecording:
    """Synchronised laser scans and stereo point clouds along a tour.

    Parameters
    ----------
    time : ndarray of shape (n_frames,)
        Time stamp of each frame in seconds, non-decreasing.
    scans : ndarray of shape (n_frames, n_beams)
        Laser ranges in metres; ``max_range`` where a beam hit nothing.
    scan_angles : ndarray of shape (n_beams,)
        Beam directions in radians in the vehicle frame, finite and strictly
        increasing (checked: a ``ValueError`` names the first bad beam).
    max_range : float
        The laser's maximum range; readings at or above it mean "no return".
    clouds : list of ndarray of shape (m_i, 3)
        Stereo point cloud of each frame, vehicle frame.
    pose : ndarray of shape (n_frames, 3), optional
        ``(x, y, heading)`` of the vehicle in the world frame.
    speed : ndarray of shape (n_frames,), optional
        Forward speed in m/s.
    laser_height : float, default=0.5
        Height of the laser origin above the ground, metres.
    zone : ndarray of shape (n_frames,), optional
        True semantic state of each frame (ground truth, for simulated data).
    moving : ndarray of shape (n_frames,), optional
        Discrete motion input: 1 moving, 0 standing still.
    cloud_labels : list of ndarray of shape (m_i,), optional
        For simulated data, what each cloud point hit (``HIT_*`` codes).
    scan_labels : ndarray of shape (n_frames, n_beams), optional
        For simulated data, what each laser beam hit (``HIT_*`` codes).
    sequence_id : ndarray of shape (n_frames,), optional
        Which tour (sequence) each frame belongs to.
    meta : dict
        Free-form description of how the recording was made.

    Examples
    --------
    >>> import numpy as np
    >>> from skautomata.datasets import SensorRecording
    >>> rec = SensorRecording(time=np.arange(2.0),
    ...                       scans=np.full((2, 181), 8.0),
    ...                       scan_angles=np.linspace(-np.pi / 2, np.pi / 2, 181),
    ...                       max_range=8.0,
    ...                       clouds=[np.zeros((0, 3)), np.zeros((5, 3))])
    >>> len(rec), rec.n_beams
    (2, 181)
    >>> len(rec[1:])
    1
    """

    time: np.ndarray
    scans: np.ndarray
    scan_angles: np.ndarray
    max_range: float
    clouds: list
    pose: Optional[np.ndarray] = None
    speed: Optional[np.ndarray] = None
    laser_height: float = 0.5
    zone: Optional[np.ndarray] = None
    moving: Optional[np.ndarray] = None
    cloud_labels: Optional[list] = None
    scan_labels: Optional[np.ndarray] = None
    sequence_id: Optional[np.ndarray] = None
    meta: dict = field(default_factory=dict)

    _PER_FRAME_ARRAYS = ("time", "scans", "pose", "speed", "zone", "moving",
                         "scan_labels", "sequence_id")
    _PER_FRAME_LISTS = ("clouds", "cloud_labels")

    def __post_init__(self):
        self.validate()

    def __len__(self) -> int:
        return int(np.shape(self.time)[0])

    @property
    def n_beams(self) -> int:
        """Number of laser beams per scan."""
        return int(np.shape(self.scans)[1])

    def validate(self) -> "SensorRecording":
        """Check shapes and types; raise ``ValueError`` naming the first bad frame.

        Returns
        -------
        self : SensorRecording
        """
        n = len(self)
        scans = np.asarray(self.scans)
        if scans.ndim != 2 or scans.shape[0] != n:
            raise ValueError(
                f"scans must have shape (n_frames={n}, n_beams), got {scans.shape}")
        if np.shape(self.scan_angles) != (scans.shape[1],):
            raise ValueError(
                f"scan_angles must have shape ({scans.shape[1]},), "
                f"got {np.shape(self.scan_angles)}")
        _check_scan_angles(self.scan_angles)
        if not np.isfinite(self.max_range) or self.max_range <= 0:
            raise ValueError(f"max_range must be positive and finite, got {self.max_range}")
        for name in self._PER_FRAME_ARRAYS:
            value = getattr(self, name)
            if value is not None and np.shape(value)[0] != n:
                raise ValueError(
                    f"{name} has {np.shape(value)[0]} frames, expected {n}")
        if self.pose is not None and np.shape(self.pose) != (n, 3):
            raise ValueError(f"pose must have shape ({n}, 3), got {np.shape(self.pose)}")
        for name in self._PER_FRAME_LISTS:
            value = getattr(self, name)
            if value is None:
                continue
            if len(value) != n:
                raise ValueError(f"{name} has {len(value)} frames, expected {n}")
        for i, cloud in enumerate(self.clouds):
            shape = np.shape(cloud)
            if len(shape) != 2 or shape[1] != 3:
                raise ValueError(
                    f"frame {i}: point cloud must have shape (m, 3), got {shape}")
            if self.cloud_labels is not None and np.shape(self.cloud_labels[i]) != (shape[0],):
                raise ValueError(
                    f"frame {i}: cloud_labels has shape {np.shape(self.cloud_labels[i])}, "
                    f"expected ({shape[0]},)")
        return self

    def __getitem__(self, index) -> "SensorRecording":
        """Select frames with a slice, an integer array or a boolean mask."""
        if isinstance(index, (int, np.integer)):
            index = [int(index)]
        selected = np.arange(len(self))[index]
        kwargs = {}
        for name in self._PER_FRAME_ARRAYS:
            value = getattr(self, name)
            kwargs[name] = None if value is None else np.asarray(value)[selected]
        for name in self._PER_FRAME_LISTS:
            value = getattr(self, name)
            kwargs[name] = None if value is None else [value[i] for i in selected]
        return SensorRecording(scan_angles=self.scan_angles, max_range=self.max_range,
                               laser_height=self.laser_height, meta=dict(self.meta),
                               **kwargs)
