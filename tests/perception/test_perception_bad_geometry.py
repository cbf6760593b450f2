"""Bad scan angles and oversized grids are clear errors, never a segfault or a 400 TiB
allocation."""

import subprocess
import sys
import textwrap

import numpy as np
import pytest

from skautomata.datasets import SensorRecording, scan_angles, simulate_orchard_tour
from skautomata.perception import (GroundPlaneSignal, LinearStructureSignal, ObstacleSignal,
                                   PerceptionSignals)

ANGLES = np.linspace(-np.pi / 2, np.pi / 2, 181)


def _recording(angles=ANGLES, n=3):
    rng = np.random.default_rng(0)
    return SensorRecording(time=np.arange(float(n)), scans=rng.uniform(1, 7.9, (n, len(angles))),
                           scan_angles=angles, max_range=8.0, clouds=[np.zeros((0, 3))] * n)


@pytest.mark.parametrize("bad, message", [
    ({40: np.nan}, r"scan_angles\[40\] is nan"),
    ({0: -np.inf}, r"scan_angles\[0\] is -inf"),
    ({7: ANGLES[5]}, "strictly increasing: beam 7"),
    ({100: ANGLES[100 - 1]}, "strictly increasing: beam 100"),
])
def test_bad_scan_angles_are_refused(bad, message):
    angles = ANGLES.copy()
    for j, value in bad.items():
        angles[j] = value
    with pytest.raises(ValueError, match=message):
        _recording(angles)


def test_nan_angle_set_after_construction_gives_an_error_not_a_segfault():
    """Run in a child process: before the fix this died with signal 11 (exit 139)."""
    code = textwrap.dedent("""
        import numpy as np
        from skautomata.datasets import SensorRecording
        from skautomata.perception import PerceptionSignals
        rng = np.random.default_rng(0)
        angles = np.linspace(-np.pi / 2, np.pi / 2, 181)
        rec = SensorRecording(time=np.arange(3.0), scans=rng.uniform(1, 7.9, (3, 181)),
                              scan_angles=angles, max_range=8.0, clouds=[np.zeros((0, 3))] * 3)
        rec.scan_angles[40] = np.nan
        try:
            PerceptionSignals().fit_transform(rec)
        except ValueError as exc:
            print("ValueError:", exc)
    """)
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "ValueError: malformed recording: scan_angles[40] is nan" in proc.stdout


@pytest.mark.parametrize("estimator, message", [
    (GroundPlaneSignal(cell_size=1e-4), "cell_size=0.0001 is too small: the ground grid"),
    (GroundPlaneSignal(x_range=(0, 1e9)), r"x_range=\(0.0, 1000000000.0\) is too wide"),
    (ObstacleSignal(voxel_size=1e-4), "voxel_size=0.0001 is too small: the obstacle voxel grid"),
    (LinearStructureSignal(y_range=(-1e9, 1e9)), r"y_range=.* is too wide"),
    (PerceptionSignals(x_range=(0, 1e9)), "x_range=.* is too wide"),
    (PerceptionSignals(max_height=1e9), "max_height=1000000000.0 is too wide"),
    (PerceptionSignals(x_range=(0, np.inf)), "finite low < high"),
])
def test_oversized_grids_name_the_parameter(estimator, message):
    with pytest.raises(ValueError, match=message):
        estimator.fit(_recording())


def test_grid_parameters_that_fit_still_work():
    out = PerceptionSignals(cell_size=0.05, voxel_size=0.1).fit_transform(_recording())
    assert out.shape == (3, 5)
    # only the grids of the signals computed are checked: free space needs no grid
    assert PerceptionSignals(signals=["y_fs"], cell_size=1e-6).fit_transform(
        _recording()).shape == (3, 1)


def test_simulator_refuses_recordings_that_cannot_fit():
    with pytest.raises(ValueError, match="resolution_deg=1e-09 is too small"):
        scan_angles(1e-9)
    with pytest.raises(ValueError, match="reduce n_frames=2281 or n_cloud_points"):
        simulate_orchard_tour(n_cloud_points=10**9)
    with pytest.raises(ValueError, match="reduce n_frames=100000 or laser_resolution"):
        simulate_orchard_tour(n_frames=100_000, laser_resolution=0.005)
    with pytest.raises(ValueError, match="laser_resolution: resolution_deg=1e-09 is too small"):
        simulate_orchard_tour(laser_resolution=1e-9)
