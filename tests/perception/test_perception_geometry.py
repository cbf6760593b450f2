import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from skautomata.perception import fit_plane_ransac, heron_areas, strongest_line
from skautomata.perception._geometry import plane_coordinates


def _tilted_ground(rng, n, normal, offset, noise=0.02):
    normal = normal / np.linalg.norm(normal)
    xy = np.column_stack([rng.uniform(0, 10, n), rng.uniform(-5, 5, n)])
    z = -(offset + xy @ normal[:2]) / normal[2]
    return np.column_stack([xy, z + rng.normal(0, noise, n)])


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("tilt_deg", [0.0, 4.0, 12.0])
def test_plane_recovered_despite_40_percent_outliers(seed, tilt_deg):
    rng = np.random.default_rng(seed)
    t = np.deg2rad(tilt_deg)
    normal = np.array([np.sin(t) * 0.6, np.sin(t) * 0.8, np.cos(t)])
    inliers = _tilted_ground(rng, 3000, normal, offset=0.3)
    outliers = rng.uniform([0, -5, -1], [10, 5, 3], (2000, 3))
    cloud = rng.permutation(np.vstack([inliers, outliers]))
    plane = fit_plane_ransac(cloud, seed=seed)
    assert plane is not None
    assert np.isclose(np.linalg.norm(plane.normal), 1.0)
    angle = np.degrees(np.arccos(np.clip(plane.normal @ normal, -1, 1)))
    assert angle < 1.0
    assert abs(plane.offset - 0.3) < 0.03
    assert plane.n_inliers >= 3000 * 0.95


def test_plane_is_deterministic_for_a_seed(rng):
    cloud = np.vstack([_tilted_ground(rng, 500, np.array([0, 0, 1.0]), 0.0),
                       rng.uniform(-3, 3, (500, 3))])
    a, b = fit_plane_ransac(cloud, seed=7), fit_plane_ransac(cloud, seed=7)
    np.testing.assert_array_equal(a.normal, b.normal)
    assert a.offset == b.offset and a.n_inliers == b.n_inliers


def test_wall_is_not_taken_for_the_ground(rng):
    # the wall holds twice as many points as the ground
    ground = _tilted_ground(rng, 1500, np.array([0, 0, 1.0]), 0.0)
    wall = np.column_stack([np.full(3000, 5.0), rng.uniform(-5, 5, 3000),
                            rng.uniform(0, 3, 3000)])
    plane = fit_plane_ransac(np.vstack([ground, wall]), n_iter=300, seed=0)
    assert plane.normal[2] > np.cos(np.deg2rad(25))
    assert abs(plane.offset) < 0.05


def test_degenerate_clouds_have_no_plane(rng):
    assert fit_plane_ransac(np.zeros((0, 3))) is None
    assert fit_plane_ransac(rng.normal(size=(2, 3)), min_inliers=3) is None
    t = rng.uniform(0, 5, 200)
    line = np.column_stack([t, 2 * t, np.zeros_like(t)])   # all collinear
    assert fit_plane_ransac(line) is None
    same = np.ones((100, 3))                                 # all coincident
    assert fit_plane_ransac(same) is None


def test_plane_coordinates_of_nominal_ground_are_the_vehicle_frame(rng):
    from skautomata.perception._geometry import NOMINAL_GROUND
    pts = rng.normal(size=(50, 3))
    a, b, h = plane_coordinates(pts, NOMINAL_GROUND)
    np.testing.assert_allclose(np.column_stack([a, b, h]), pts)


def test_strongest_line_counts_a_wall_exactly():
    grid = np.zeros((40, 40), dtype=int)
    grid[24, :] = 3                       # a wall across the whole window
    assert strongest_line(grid) == 40
    assert strongest_line(grid, weighted=True) == 120
    diag = np.zeros((30, 30), dtype=int)
    diag[np.arange(30), np.arange(30)] = 1
    assert strongest_line(diag, n_iter=50) == 30


def test_strongest_line_small_cases():
    assert strongest_line(np.zeros((5, 5))) == 0
    one = np.zeros((5, 5))
    one[2, 3] = 4
    assert strongest_line(one) == 1 and strongest_line(one, weighted=True) == 4


def test_wall_beats_scatter_of_same_size(rng):
    scatter = np.zeros((40, 40), dtype=int)
    idx = rng.choice(1600, 40, replace=False)
    scatter.flat[idx] = 1
    wall = np.zeros((40, 40), dtype=int)
    wall[:, 10] = 1
    assert strongest_line(wall) > 3 * strongest_line(scatter)


@settings(max_examples=60, deadline=None)
@given(st.floats(0.1, 20), st.floats(0.1, 20), st.floats(1e-3, np.pi - 1e-3))
def test_heron_matches_two_sides_and_angle(a, b, angle):
    c = np.sqrt(a * a + b * b - 2 * a * b * np.cos(angle))
    expected = 0.5 * a * b * np.sin(angle)
    np.testing.assert_allclose(heron_areas(np.array([a]), np.array([b]), np.array([c])),
                               [expected], rtol=1e-6, atol=1e-12)



@pytest.mark.parametrize("scale", [2.0 ** -500, 1e-100, 1e100, 2.0 ** 500, 1e152])
def test_heron_of_tiny_and_huge_triangles_is_the_scaled_area(scale):
    # the needle between two beams 0.5 degree apart, and a right triangle
    a, b = np.array([7.9, 3.0]), np.array([7.8, 4.0])
    angle = np.array([np.radians(0.5), np.pi / 2])
    c = np.sqrt(a * a + b * b - 2 * a * b * np.cos(angle))
    small = heron_areas(a, b, c)
    np.testing.assert_allclose(heron_areas(a * scale, b * scale, c * scale), small * scale ** 2,
                               rtol=1e-12)
    np.testing.assert_allclose(small, 0.5 * a * b * np.sin(angle), rtol=1e-6)


def test_heron_of_sides_near_the_largest_float_is_inf_not_nan():
    with np.errstate(over="ignore"):
        area = heron_areas(np.array([1e308, 1e308]), np.array([1e308, 0.0]),
                           np.array([1e308, 1e308]))
    assert area.tolist() == [np.inf, 0.0]

@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(0.05, 7.9), min_size=361, max_size=361),
       st.floats(0.1, 3.0), st.floats(-np.pi, np.pi))
def test_free_space_scales_quadratically_and_ignores_rotation(ranges, k, turn):
    from skautomata.perception import free_space
    r = np.asarray(ranges)
    angles = np.linspace(-np.pi / 2, np.pi / 2, 361)
    base = free_space(r, angles, np.inf, no_return="zero")
    assert np.isclose(free_space(k * r, angles, np.inf, no_return="zero"), k * k * base)
    assert np.isclose(free_space(r, angles + turn, np.inf, no_return="zero"), base)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**31 - 1), st.integers(2, 12))
def test_strongest_line_is_exact_and_symmetric_on_small_grids(seed, n_cells):
    rng = np.random.default_rng(seed)
    grid = np.zeros((12, 12), dtype=int)
    grid.flat[rng.choice(144, n_cells, replace=False)] = 1
    # few cells: every pair is tried, so transposing or flipping the grid
    # (which maps lines to lines) cannot change the score
    score = strongest_line(grid, n_iter=100)
    assert 2 <= score <= n_cells
    assert strongest_line(grid.T, n_iter=100) == score
    assert strongest_line(grid[::-1], n_iter=100) == score
