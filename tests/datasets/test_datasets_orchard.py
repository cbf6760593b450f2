"""The default orchard tour: zones, topology, motion, and what the sensors see."""

import numpy as np
import pytest

from skautomata.datasets import (HIT_FOLIAGE, HIT_GROUND, HIT_PERSON, HIT_STRUCTURE,
                                 HIT_TRUNK, ZONE_ADJACENCY, OrchardWorld, SensorRecording,
                                 make_orchard_world, simulate_orchard_tour)
from skautomata.datasets._tour import make_tour


@pytest.fixture(scope="module")
def tour():
    # the default tour with light clouds, to keep the test fast
    return simulate_orchard_tour(random_state=0, n_cloud_points=600)


def runs(z):
    edges = np.flatnonzero(np.diff(z)) + 1
    starts, ends = np.r_[0, edges], np.r_[edges, len(z)]
    return [(int(z[s]), int(e - s)) for s, e in zip(starts, ends)]


def free_space(rec):
    # Heron-free area of the triangle fan (the paper's y_fs): 1/2 l_i l_{i+1} sin(dphi)
    r = rec.scans
    return 0.5 * np.sum(r[:, :-1] * r[:, 1:] * np.sin(np.diff(rec.scan_angles)), axis=1)


def test_default_tour_is_a_valid_recording(tour):
    assert isinstance(tour, SensorRecording)
    assert len(tour) == 2281
    assert tour.n_beams == 181 and tour.max_range == 8.0
    assert np.all(np.diff(tour.time) > 0)
    assert np.all((tour.scans > 0) & (tour.scans <= 8.0))
    assert set(np.unique(tour.zone).tolist()) == {1, 2, 3, 4}
    assert set(np.unique(tour.moving).tolist()) == {0, 1}
    tour.validate()


def test_each_zone_appears_in_long_runs(tour):
    longest = {}
    for z, n in runs(tour.zone):
        longest[z] = max(longest.get(z, 0), n)
    assert all(longest[z] >= 150 for z in (1, 2, 3, 4)), longest


def test_zone_sequence_follows_the_topology(tour):
    seq = [z for z, _ in runs(tour.zone)]
    assert seq == [1, 2, 3, 2, 4, 2, 1]
    for a, b in zip(seq[:-1], seq[1:]):
        assert (min(a, b), max(a, b)) in ZONE_ADJACENCY


def test_motion_input_and_speed(tour):
    assert 0.0 <= tour.speed.min() and tour.speed.max() < 2.2
    moving_speed = tour.speed[tour.moving == 1]
    assert 0.8 < np.median(moving_speed) < 2.0
    assert np.all(tour.speed[tour.moving == 0] == 0)
    # the tractor stops on the way, not only at the ends
    inner = tour.moving[50:-50]
    assert np.any(inner == 0)
    # standing still means no change of true position (beyond the last
    # centimetre of braking or starting, below the 0.05 m/s threshold)
    true = tour.meta["true_pose"]
    still = np.flatnonzero(tour.moving[1:] == 0) + 1
    still = still[tour.moving[still - 1] == 0]
    assert np.allclose(true[still, :2], true[still - 1, :2], atol=0.02)


def test_pose_noise_is_as_stated(tour):
    err = tour.pose - tour.meta["true_pose"]
    assert np.std(err[:, :2]) == pytest.approx(0.02, rel=0.1)
    assert np.std(err[:, 2]) == pytest.approx(0.005, rel=0.1)


def test_heading_follows_the_path(tour):
    true = tour.meta["true_pose"]
    step = np.diff(true[:, :2], axis=0)
    moving = np.hypot(step[:, 0], step[:, 1]) > 0.1
    direction = np.arctan2(step[moving, 1], step[moving, 0])
    diff = np.angle(np.exp(1j * (direction - true[1:][moving, 2])))
    assert np.percentile(np.abs(diff), 95) < 0.15


def test_zones_are_told_apart_by_the_laser_as_in_the_paper(tour):
    fs = free_space(tour)
    z = tour.zone
    med = {k: np.median(fs[z == k]) for k in (1, 2, 3, 4)}
    # free space is high in the open field, low among dense trees
    assert med[1] > 90 and med[3] < 50
    assert med[3] < med[2] < med[1]
    # dense trees: returns mostly foliage; headland: the fence shows up
    lab = tour.scan_labels
    foliage = np.mean(lab == HIT_FOLIAGE, axis=1)
    structure = np.mean(lab == HIT_STRUCTURE, axis=1)
    assert np.median(foliage[z == 3]) > 0.6
    assert np.median(structure[z == 2]) > 5 * max(np.median(structure[z == 3]), 1e-3)
    # sparse trees: the laser sees trunks (solid) below high crowns
    assert np.mean(lab[z == 4] == HIT_TRUNK) > np.mean(lab[z == 4] == HIT_FOLIAGE)


def test_perceptual_aliasing_between_open_field_and_sparse_trees(tour):
    fs = free_space(tour)
    z = tour.zone
    lo, hi = np.percentile(fs[z == 1], [10, 90])
    inside = np.mean((fs[z == 4] >= lo) & (fs[z == 4] <= hi))
    # many sparse-tree frames look like open field to the laser
    assert inside > 0.3
    # ...but on average the stereo camera sees more obstacles there
    obstacles = np.array([np.mean(l != HIT_GROUND) for l in tour.cloud_labels])
    assert np.median(obstacles[z == 4]) > np.median(obstacles[z == 1])
    assert np.median(obstacles[z == 3]) > np.median(obstacles[z == 4])


def test_people_are_seen(tour):
    seen_laser = np.any(tour.scan_labels == HIT_PERSON, axis=1)
    seen_camera = np.array([np.any(l == HIT_PERSON) for l in tour.cloud_labels])
    assert seen_laser.sum() > 20 and seen_camera.sum() > 20


def test_clouds_have_thousands_of_points_by_default():
    rec = simulate_orchard_tour(random_state=1, n_frames=20)
    n = np.array([len(c) for c in rec.clouds])
    assert 2000 < np.median(n) < 5000
    for c, l in zip(rec.clouds, rec.cloud_labels):
        assert c.shape == (len(l), 3)


def test_reproducible_and_seed_dependent():
    kw = dict(n_frames=30, n_cloud_points=200)
    a = simulate_orchard_tour(random_state=5, **kw)
    b = simulate_orchard_tour(random_state=5, **kw)
    c = simulate_orchard_tour(random_state=6, **kw)
    assert np.array_equal(a.scans, b.scans) and np.array_equal(a.pose, b.pose)
    assert all(np.array_equal(p, q) for p, q in zip(a.clouds, b.clouds))
    assert not np.array_equal(a.scans, c.scans)


def test_winter_foliage_lets_more_beams_through():
    kw = dict(n_frames=300, n_cloud_points=50, n_people=0, random_state=2)
    summer = simulate_orchard_tour(season="summer", **kw)
    winter = simulate_orchard_tour(season="winter", **kw)
    fs_s = free_space(summer)[summer.zone == 3]
    fs_w = free_space(winter)[winter.zone == 3]
    assert np.median(fs_w) > np.median(fs_s) + 10


def test_missing_trees_rate():
    full = make_orchard_world(missing_tree_rate=0.0, random_state=0)
    gappy = make_orchard_world(missing_tree_rate=0.3, random_state=0)
    def in_sparse(w):
        return np.sum(w.zone_at(w.trunks[:, :2]) == 4)

    assert in_sparse(gappy) / in_sparse(full) == pytest.approx(0.7, abs=0.08)


def test_custom_world_and_sequence_id():
    world = OrchardWorld(trunks=[[20.0, 3.0, 0.2, 2.0]], route=[[0.0, 0.0], [40.0, 0.0]],
                         route_speed=[1.5])
    rec = simulate_orchard_tour(world=world, n_frames=40, n_cloud_points=100,
                                sequence_id="field-a")
    assert set(rec.zone.tolist()) == {1}
    assert set(rec.sequence_id.tolist()) == {"field-a"}
    assert np.any(rec.scan_labels == HIT_TRUNK)


def test_make_tour_equally_spaced_frames():
    t = make_tour(np.array([[0.0, 0.0], [30.0, 0.0], [30.0, 30.0]]), np.array([1.0, 2.0]),
                  n_frames=200, n_stops=0, random_state=0)
    assert np.allclose(np.diff(t.time), t.time[1])
    assert t.true_pose[-1, :2] == pytest.approx([30.0, 30.0], abs=0.5)


@pytest.mark.parametrize("kwargs, match", [
    ({"season": "monsoon"}, "season"),
    ({"n_people": -1}, "n_people"),
    ({"n_cloud_points": -10}, "n_cloud_points"),
    ({"n_stops": 1.5}, "n_stops"),
    ({"n_frames": 1}, "n_frames"),
    ({"laser_noise": -0.1}, "noise"),
    ({"max_range": 0.0}, "max_range"),
    ({"missing_tree_rate": 1.0}, "missing_tree_rate"),
    ({"stereo_degradation": 2.0}, "degradation"),
])
def test_bad_arguments_raise_clear_errors(kwargs, match):
    with pytest.raises(ValueError, match=match):
        simulate_orchard_tour(**{"n_frames": 5, "n_cloud_points": 10, **kwargs})


def test_bad_route():
    with pytest.raises(ValueError, match="route_speed"):
        make_tour(np.array([[0.0, 0.0], [1.0, 0.0]]), np.array([0.0]))
    with pytest.raises(ValueError, match="repeated"):
        make_tour(np.array([[0.0, 0.0], [0.0, 0.0]]), np.array([1.0]))
