"""Laser ray casting against analytic geometry."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats

from skautomata.datasets import (HIT_FOLIAGE, HIT_NOTHING, HIT_PERSON, HIT_STRUCTURE,
                                 HIT_TRUNK, OrchardWorld, Person, scan_angles,
                                 simulate_laser_scan)
from skautomata.datasets._raycast import hash_uniform, ray_circle, ray_segment


def test_empty_world_reads_max_range_everywhere():
    for res in (0.5, 1.0):
        angles = scan_angles(res)
        r, lab = simulate_laser_scan(OrchardWorld(), (3.0, -2.0, 0.7), angles=angles,
                                     max_range=8.0, noise=0.05, random_state=0)
        assert r.shape == angles.shape
        assert np.all(r == 8.0)
        assert np.all(lab == HIT_NOTHING)


def test_scan_angles_cover_180_degrees():
    a = scan_angles(0.5)
    assert len(a) == 361
    assert a[0] == pytest.approx(-np.pi / 2) and a[-1] == pytest.approx(np.pi / 2)
    assert np.allclose(np.diff(a), np.deg2rad(0.5))


@settings(max_examples=60, deadline=None)
@given(dist=st.floats(1.0, 7.0), radius=st.floats(0.05, 0.8),
       offset=st.floats(-0.95, 0.95), bearing=st.floats(-1.5, 1.5),
       heading=st.floats(-3.1, 3.1))
def test_beam_hits_circle_at_analytic_distance(dist, radius, offset, bearing, heading):
    # circle centred at distance `dist` along direction `heading + bearing`,
    # the beam passes it at perpendicular distance offset * radius
    ox, oy = 1.5, -0.5
    a = heading + bearing
    perp = offset * radius
    cx = ox + dist * np.cos(a) - perp * np.sin(a)
    cy = oy + dist * np.sin(a) + perp * np.cos(a)
    world = OrchardWorld(trunks=[[cx, cy, radius, 2.0]])
    r, lab = simulate_laser_scan(world, (ox, oy, heading), angles=np.array([bearing]),
                                 max_range=8.0)
    expected = dist - np.sqrt(radius ** 2 - perp ** 2)
    assert r[0] == pytest.approx(expected, abs=1e-9)
    assert lab[0] == HIT_TRUNK


@settings(max_examples=60, deadline=None)
@given(d=st.floats(0.5, 7.5), angle=st.floats(-1.2, 1.2))
def test_beam_hits_segment_at_analytic_distance(d, angle):
    # an opaque wall along x = d, long enough to catch every beam
    world = OrchardWorld(walls=[[d, -50.0, d, 50.0, 2.0, 1.0, 1.0]])
    r, lab = simulate_laser_scan(world, (0.0, 0.0, 0.0), angles=np.array([angle]),
                                 max_range=100.0)
    assert r[0] == pytest.approx(d / np.cos(angle), rel=1e-9)
    assert lab[0] == HIT_STRUCTURE


def test_beam_beyond_range_and_behind_reads_max_range():
    world = OrchardWorld(trunks=[[10.0, 0.0, 0.3, 2.0], [-3.0, 0.0, 0.3, 2.0]])
    r, _ = simulate_laser_scan(world, (0.0, 0.0, 0.0), angles=np.array([0.0]), max_range=8.0)
    assert r[0] == 8.0


def test_low_objects_are_under_the_scan_plane():
    world = OrchardWorld(trunks=[[3.0, 0.0, 0.3, 0.4]])
    r, _ = simulate_laser_scan(world, (0.0, 0.0, 0.0), angles=np.array([0.0]),
                               laser_height=0.7)
    assert r[0] == 8.0


def test_nearest_object_wins():
    world = OrchardWorld(trunks=[[5.0, 0.0, 0.2, 2.0]],
                         walls=[[3.0, -1.0, 3.0, 1.0, 2.0, 1.0, 1.0]])
    r, lab = simulate_laser_scan(world, (0.0, 0.0, 0.0), angles=np.array([0.0]))
    assert r[0] == pytest.approx(3.0) and lab[0] == HIT_STRUCTURE


def test_stated_laser_noise_is_recovered():
    world = OrchardWorld(walls=[[4.0, -20.0, 4.0, 20.0, 2.0, 1.0, 1.0]])
    angles = np.linspace(-1.0, 1.0, 181)
    res = []
    for k in range(20):
        r, _ = simulate_laser_scan(world, (0.0, 0.0, 0.0), angles=angles, noise=0.03,
                                   random_state=k)
        res.append(r - 4.0 / np.cos(angles))
    res = np.concatenate(res)
    assert abs(res.mean()) < 0.003
    assert np.std(res) == pytest.approx(0.03, rel=0.05)


def test_crown_is_permeable_with_beer_lambert_transmission():
    # one crown straddling the beam: chord 2 r at the scan plane
    radius, density = 1.0, 0.8
    world = OrchardWorld(crowns=[[4.0, 0.0, 0.7, radius, 1.0, density]])
    angles = np.zeros(400)
    ranges = np.concatenate([
        simulate_laser_scan(world, (0.0, 0.0, 0.0), angles=angles, seed=3, frame=f)[0]
        for f in range(10)])
    passed = np.mean(ranges == 8.0)
    assert passed == pytest.approx(np.exp(-density * 2 * radius), abs=0.03)
    returns = ranges[ranges < 8.0]
    assert returns.min() >= 3.0 - 1e-9 and returns.max() <= 5.0 + 1e-9
    # depths inside the crown follow an exponential law truncated at the chord
    depth = returns - 3.0
    def cdf(x):
        return (1 - np.exp(-density * x)) / (1 - np.exp(-density * 2 * radius))

    assert stats.kstest(depth, cdf).pvalue > 1e-3
    assert np.std(depth) > 0.3


def test_foliage_returns_scatter_but_trunk_returns_do_not():
    foliage = OrchardWorld(crowns=[[4.0, 0.0, 0.7, 1.0, 1.0, 2.5]])
    trunk = OrchardWorld(trunks=[[4.0, 0.0, 1.0, 2.0]])
    angles = np.linspace(-0.05, 0.05, 41)
    rf, lf = simulate_laser_scan(foliage, (0, 0, 0), angles=angles, noise=0.01, random_state=0)
    rt, lt = simulate_laser_scan(trunk, (0, 0, 0), angles=angles, noise=0.01, random_state=0)
    assert set(lf[rf < 8]) == {HIT_FOLIAGE} and set(lt) == {HIT_TRUNK}
    assert np.std(rf[rf < 8]) > 5 * np.std(rt)


def test_fence_opacity_is_the_blocked_fraction():
    world = OrchardWorld(walls=[[3.0, -50.0, 3.0, 50.0, 1.2, 0.6, 0.5]])
    r, lab = simulate_laser_scan(world, (0, 0, 0), angles=np.linspace(-1.2, 1.2, 4001))
    assert np.mean(lab == HIT_STRUCTURE) == pytest.approx(0.6, abs=0.03)


def test_people_move_with_time():
    person = Person(anchor=np.array([4.0, 0.0]), direction=np.array([1.0, 0.0]),
                    amplitude=2.0, period=8.0)
    world = OrchardWorld(people=[person])
    r0, l0 = simulate_laser_scan(world, (0, 0, 0), angles=np.array([0.0]), time=0.0)
    r2, _ = simulate_laser_scan(world, (0, 0, 0), angles=np.array([0.0]), time=2.0)
    assert l0[0] == HIT_PERSON
    assert r0[0] == pytest.approx(4.0 - person.radius)
    assert r2[0] == pytest.approx(6.0 - person.radius)


def test_kernels_directly():
    t0, t1 = ray_circle(0.0, 0.0, 1.0, 0.0, 5.0, 0.0, 1.0)
    assert (t0, t1) == pytest.approx((4.0, 6.0))
    assert ray_circle(0.0, 0.0, -1.0, 0.0, 5.0, 0.0, 1.0)[0] == np.inf
    assert ray_segment(0.0, 0.0, 0.0, 1.0, -1.0, 2.0, 1.0, 2.0) == pytest.approx(2.0)
    assert ray_segment(0.0, 0.0, 0.0, 1.0, 1.0, 2.0, 3.0, 2.0) == np.inf


def test_hash_uniform_is_uniform():
    u = np.array([hash_uniform(7, 1, j, 0) for j in range(5000)])
    assert np.all((u > 0) & (u < 1))
    assert stats.kstest(u, "uniform").pvalue > 1e-3


def test_bad_laser_arguments():
    with pytest.raises(ValueError, match="max_range"):
        simulate_laser_scan(OrchardWorld(), (0, 0, 0), max_range=0)
    with pytest.raises(ValueError, match="noise"):
        simulate_laser_scan(OrchardWorld(), (0, 0, 0), noise=-1)
    with pytest.raises(ValueError, match="resolution"):
        scan_angles(0)
