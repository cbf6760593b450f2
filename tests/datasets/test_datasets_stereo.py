"""Stereo point clouds: geometry, labels and the stated noise."""

import numpy as np
import pytest

from skautomata.datasets import (HIT_FOLIAGE, HIT_GROUND, HIT_PERSON, HIT_STRUCTURE,
                                 HIT_TRUNK, OrchardWorld, Person, simulate_stereo_cloud)

WALL = [[6.0, -30.0, 6.0, 30.0, 10.0, 1.0, 1.0]]  # opaque, 10 m high, across the view


def test_flat_world_gives_ground_points_in_the_field_of_view():
    # level camera: a ray's bearing is then at most half the horizontal field of view
    pts, lab = simulate_stereo_cloud(OrchardWorld(), (0.0, 0.0, 0.0), n_points=3000,
                                     noise=0.0, dropout=0.0, pitch_deg=0.0, random_state=0)
    assert pts.dtype == np.float32 and pts.shape[1] == 3
    assert set(lab.tolist()) == {HIT_GROUND}
    assert np.allclose(pts[:, 2], 0.0, atol=1e-4)
    bearing = np.degrees(np.arctan2(pts[:, 1], pts[:, 0]))
    assert np.all(np.abs(bearing) <= 33.0 + 1e-6)
    assert pts[:, 0].max() <= 15.0 + 1e-4
    # rays above the horizon see the sky: no point
    assert 0.3 * 3000 < len(pts) < 0.7 * 3000


def test_cloud_is_in_the_vehicle_frame():
    # a wall straight north; the vehicle heads north, so it is in front (x > 0)
    world = OrchardWorld(walls=[[-30.0, 6.0, 30.0, 6.0, 10.0, 1.0, 1.0]])
    pts, lab = simulate_stereo_cloud(world, (0.0, 0.0, np.pi / 2), n_points=2000, noise=0.0,
                                     dropout=0.0, random_state=0)
    wall = pts[lab == HIT_STRUCTURE]
    assert len(wall) > 500
    assert np.allclose(wall[:, 0], 6.0, atol=1e-4)


def test_stated_depth_noise_is_recovered():
    noise, cam_h = 0.004, 1.5
    pts, lab = simulate_stereo_cloud(OrchardWorld(walls=WALL), (0.0, 0.0, 0.0),
                                     n_points=20000, noise=noise, dropout=0.0,
                                     camera_height=cam_h, random_state=1)
    wall = pts[lab == HIT_STRUCTURE].astype(float)
    ray = wall - np.array([0.0, 0.0, cam_h])
    rng_noisy = np.linalg.norm(ray, axis=1)
    unit = ray / rng_noisy[:, None]
    rng_true = 6.0 / unit[:, 0]
    z = (rng_noisy - rng_true) / (noise * rng_true ** 2)
    assert abs(z.mean()) < 0.05
    assert z.std() == pytest.approx(1.0, abs=0.05)


def test_dropout_fraction():
    world = OrchardWorld(walls=[[2.0, -30.0, 2.0, 30.0, 10.0, 1.0, 1.0]])
    full, _ = simulate_stereo_cloud(world, (0, 0, 0), n_points=10000, dropout=0.0,
                                    random_state=0)
    half, _ = simulate_stereo_cloud(world, (0, 0, 0), n_points=10000, dropout=0.5,
                                    random_state=0)
    assert len(half) / len(full) == pytest.approx(0.5, abs=0.03)


def test_degradation_adds_noise_and_removes_points():
    world = OrchardWorld(walls=WALL)
    good, lg = simulate_stereo_cloud(world, (0, 0, 0), n_points=5000, random_state=0)
    bad, lb = simulate_stereo_cloud(world, (0, 0, 0), n_points=5000, degradation=1.0,
                                    random_state=0)
    assert len(bad) < 0.7 * len(good)
    def spread(p, l):
        return np.std(p[l == HIT_STRUCTURE][:, 0])

    assert spread(bad, lb) > 2 * spread(good, lg)


def test_tilted_ground_is_seen_tilted():
    world = OrchardWorld(ground=[0.0, 0.05, -0.02])
    pts, _ = simulate_stereo_cloud(world, (10.0, 5.0, 0.0), n_points=3000, noise=0.0,
                                   random_state=0)
    A = np.column_stack([np.ones(len(pts)), pts[:, 0], pts[:, 1]])
    coef = np.linalg.lstsq(A, pts[:, 2].astype(float), rcond=None)[0]
    assert coef == pytest.approx([0.0, 0.05, -0.02], abs=1e-3)


def test_objects_carry_their_labels():
    world = OrchardWorld(trunks=[[5.0, -1.0, 0.15, 1.5]],
                         crowns=[[5.0, -1.0, 2.5, 1.0, 1.0, 3.0]],
                         people=[Person(anchor=np.array([4.0, 1.5]), direction=np.array([1, 0.0]))])
    pts, lab = simulate_stereo_cloud(world, (0, 0, 0), n_points=20000, noise=0.0, dropout=0.0,
                                     random_state=0)
    for code in (HIT_GROUND, HIT_TRUNK, HIT_FOLIAGE, HIT_PERSON):
        assert np.sum(lab == code) > 20
    person = pts[lab == HIT_PERSON]
    assert np.all(np.hypot(person[:, 0] - 4.0, person[:, 1] - 1.5) < 0.25 + 1e-3)
    assert person[:, 2].max() <= 1.75 + 1e-3
    crown = pts[lab == HIT_FOLIAGE]
    assert crown[:, 2].min() > 1.5 - 1e-3


def test_bad_stereo_arguments():
    with pytest.raises(ValueError, match="n_points"):
        simulate_stereo_cloud(OrchardWorld(), (0, 0, 0), n_points=-5)
    with pytest.raises(ValueError, match="dropout"):
        simulate_stereo_cloud(OrchardWorld(), (0, 0, 0), dropout=1.5)
    with pytest.raises(ValueError, match="degradation"):
        simulate_stereo_cloud(OrchardWorld(), (0, 0, 0), degradation=-0.1)


def test_ground_points_lie_on_an_uneven_height_field():
    world = OrchardWorld(ground=[0.3, 0.01, 0.02, 0.15, 0.3, 0.1, 0.5, 0.1, -0.2, 0.25, 1.0])
    x0, y0, hd = 12.0, -4.0, 0.6
    pts, lab = simulate_stereo_cloud(world, (x0, y0, hd), n_points=3000, noise=0.0,
                                     random_state=0)
    p = pts[lab == HIT_GROUND].astype(float)
    c, s = np.cos(hd), np.sin(hd)
    wx = x0 + c * p[:, 0] - s * p[:, 1]
    wy = y0 + s * p[:, 0] + c * p[:, 1]
    wz = p[:, 2] + world.ground_height(x0, y0)
    assert np.allclose(wz, world.ground_height(wx, wy), atol=1e-4)


@pytest.mark.parametrize("world, expected, code", [
    # trunk of radius 0.3 at 5 m: the level ray meets its side at 4.7 m
    (OrchardWorld(trunks=[[5.0, 0.0, 0.3, 3.0]]), 4.7, HIT_TRUNK),
    # crown centred at the camera's height, radius 1: its surface at 4 m
    (OrchardWorld(crowns=[[5.0, 0.0, 1.5, 1.0, 0.8, 50.0]]), 4.0, HIT_FOLIAGE),
    # wall across the view at 6 m
    (OrchardWorld(walls=WALL), 6.0, HIT_STRUCTURE),
])
def test_camera_ray_meets_shapes_at_analytic_distance(world, expected, code):
    from skautomata.datasets._raycast import cast_camera
    dirs = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    t, lab = cast_camera(0.0, 0.0, 1.5, dirs, 15.0, world.ground, *world.camera_geometry(),
                         0, 0, HIT_GROUND, HIT_FOLIAGE)
    assert t[0] == pytest.approx(expected, abs=1e-9) and lab[0] == code
    assert t[1] == np.inf and lab[1] == 0
