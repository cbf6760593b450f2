import numpy as np
import pytest

from skautomata.perception import (GroundPlaneSignal, LinearStructureSignal,
                                   ObstacleSignal)

from perception_frames import ANGLES, MAX_RANGE, flat_ground, grid_ground, make_recording, wall_scan

EMPTY_SCAN = np.full(ANGLES.shape, MAX_RANGE)


def _one(est, cloud, scan=EMPTY_SCAN):
    return est.fit_transform(make_recording(scan[None], [cloud]))[0, 0]


def test_ground_counts_every_covered_cell():
    assert _one(GroundPlaneSignal(), grid_ground()) == 1600
    half = grid_ground(extent=((0.0, 5.0), (-5.0, 5.0)))
    # half the window covered; a few far points keep the plane well defined
    assert _one(GroundPlaneSignal(), half) == 800
    assert _one(GroundPlaneSignal(cell_size=0.5), grid_ground()) == 400


def test_ground_ignores_points_above_dmax_and_nan(rng):
    g = grid_ground()
    lifted = g.copy()
    lifted[:, 2] += 1.0
    cloud = np.vstack([g[:1200], lifted[1200:]])   # rows of constant y
    assert _one(GroundPlaneSignal(), cloud) == 1200
    with_nan = np.vstack([g, np.full((50, 3), np.nan)])
    assert _one(GroundPlaneSignal(), with_nan) == 1600


def test_ground_on_a_tilted_plane_uses_plane_coordinates(rng):
    # a 10 degree slope along y: the window is measured on the plane itself
    t = np.deg2rad(10)
    g = grid_ground(step=0.25, extent=((0.0, 10.0), (-5.0 * np.cos(t), 5.0 * np.cos(t))))
    g[:, 2] = g[:, 1] * np.tan(t)
    value = _one(GroundPlaneSignal(), g)
    assert 1500 <= value <= 1600


@pytest.mark.parametrize("cloud", [np.zeros((0, 3)), np.ones((10, 3)),
                                   np.full((500, 3), np.nan)])
def test_ground_without_a_plane_is_nan(cloud):
    assert np.isnan(_one(GroundPlaneSignal(), cloud))


def test_obstacles_count_occupied_voxels_above_the_plane(rng):
    ground = flat_ground(3000, rng, noise=0.01)
    # two full voxels of points plus one point too low to be an obstacle
    box = np.vstack([rng.uniform([5.0, 0.0, 1.0], [5.25, 0.25, 1.25], (30, 3)),
                     rng.uniform([6.0, 1.0, 2.0], [6.25, 1.25, 2.25], (30, 3)),
                     [[3.1, 0.1, 0.1]]])
    assert _one(ObstacleSignal(use_laser=False), np.vstack([ground, box])) == 2


def test_laser_returns_are_obstacles(rng):
    ground = flat_ground(3000, rng, noise=0.01)
    scan = wall_scan(4.1)
    assert _one(ObstacleSignal(use_laser=False), ground, scan) == 0
    # laser at 0.6 m, inside one voxel layer
    rec = make_recording(scan[None], [ground], laser_height=0.6)
    with_laser = ObstacleSignal(y_range=(-5.0, 5.0)).fit_transform(rec)[0, 0]
    # the wall x=4.1 at laser height crosses the 10 m wide window: 40 voxels
    assert with_laser == 40


def test_obstacles_without_points_is_zero():
    assert _one(ObstacleSignal(), np.zeros((0, 3))) == 0


def test_wall_gives_a_strong_line_and_crowns_do_not(rng):
    ground = flat_ground(3000, rng)
    y = rng.uniform(-4.9, 4.9, 3000)       # 40 cells, clear of cell borders
    wall = np.column_stack([np.full(y.shape, 6.1), y, rng.uniform(0.3, 2.0, y.shape)])
    crowns = np.vstack([rng.normal([c, d, 1.8], 0.25, (300, 3))
                        for c, d in [(3, 2), (5, -2), (8, 1)]])
    est = LinearStructureSignal(use_laser=False)
    wall_score = _one(est, np.vstack([ground, wall]))
    crown_score = _one(est, np.vstack([ground, crowns]))
    assert wall_score == 40
    assert crown_score < wall_score / 2
    weighted = _one(LinearStructureSignal(use_laser=False, line_score="column_sum"),
                    np.vstack([ground, wall]))
    assert weighted > wall_score
