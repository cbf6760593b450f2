import numpy as np
import pytest

from skautomata.perception import FreeSpaceSignal, free_space

from perception_frames import ANGLES, MAX_RANGE, make_recording


@pytest.mark.parametrize("r", [0.5, 3.0, 7.9])
def test_constant_range_half_disc_equals_polygon_area(r):
    n = len(ANGLES) - 1
    polygon = 0.5 * r * r * n * np.sin(np.pi / n)
    area = free_space(np.full(ANGLES.shape, r), ANGLES, MAX_RANGE, no_return="max_range")
    assert np.isclose(area, polygon, rtol=1e-12)
    assert np.isclose(area, np.pi * r * r / 2, rtol=1e-4)


def test_no_return_policies():
    scan = np.full(ANGLES.shape, MAX_RANGE)
    n = len(ANGLES) - 1
    full = 0.5 * MAX_RANGE**2 * n * np.sin(np.pi / n)
    assert np.isclose(free_space(scan, ANGLES, MAX_RANGE, no_return="max_range"), full)
    assert free_space(scan, ANGLES, MAX_RANGE, no_return="zero") == 0.0
    beyond = np.full(ANGLES.shape, np.inf)
    assert np.isclose(free_space(beyond, ANGLES, MAX_RANGE, no_return="max_range"), full)


def test_nan_readings_drop_their_triangles_only():
    r = np.full(ANGLES.shape, 2.0)
    r[100] = np.nan
    one = 0.5 * 4.0 * np.sin(np.pi / 360)
    expected = (360 - 2) * one
    assert np.isclose(free_space(r, ANGLES, MAX_RANGE, no_return="max_range"), expected)
    assert np.isnan(free_space(np.full(ANGLES.shape, np.nan), ANGLES, MAX_RANGE,
                               no_return="max_range"))


def test_area_grows_with_range(rng):
    near = rng.uniform(0.5, 3, ANGLES.shape)
    assert free_space(near, ANGLES, MAX_RANGE, no_return="zero") < free_space(
        near + 1.0, ANGLES, MAX_RANGE, no_return="zero")


def test_transformer_one_row_per_frame():
    scans = np.stack([np.full(ANGLES.shape, 2.0), np.full(ANGLES.shape, MAX_RANGE),
                      np.full(ANGLES.shape, np.nan)])
    rec = make_recording(scans, [np.zeros((0, 3))] * 3)
    out = FreeSpaceSignal().fit_transform(rec)
    assert out.shape == (3, 1)
    assert out[0, 0] < out[1, 0] and np.isnan(out[2, 0])
    assert FreeSpaceSignal(no_return="zero").fit_transform(rec)[1, 0] == 0.0
