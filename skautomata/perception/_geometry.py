"""Shared geometry: RANSAC plane and line fits, plane-aligned grids, Heron areas.

Every signal of Sec. 2.3 is built from these few pieces, so they live once.
The hot loops (RANSAC scoring) are compiled with numba; the rest is numpy.

Layering: this is the bottom layer with :mod:`._base` -- it imports no module of
the package, and the signal modules and the frame loop build on it.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

#: Up direction of the vehicle frame; the nominal ground is ``z = 0``.
UP = np.array([0.0, 0.0, 1.0])


class Plane(NamedTuple):
    """A plane in Hessian normal form ``normal @ x + offset = 0``.

    ``normal`` is a unit vector pointing up (positive z), so ``normal @ x +
    offset`` is the signed height of ``x`` above the plane.

    Attributes
    ----------
    normal : ndarray of shape (3,)
        Unit normal ``n``.
    offset : float
        Distance term ``p``.
    n_inliers : int
        Points within the inlier distance when the plane was fitted.

    Examples
    --------
    >>> import numpy as np
    >>> from skautomata.perception import Plane
    >>> plane = Plane(np.array([0.0, 0.0, 1.0]), -0.5, 0)   # the plane z = 0.5
    >>> plane.height(np.array([[1.0, 2.0, 1.5]]))
    array([1.])
    """

    normal: np.ndarray
    offset: float
    n_inliers: int

    def height(self, points: np.ndarray) -> np.ndarray:
        """Signed distance of each point above the plane."""
        return points @ self.normal + self.offset


NOMINAL_GROUND = Plane(UP, 0.0, 0)


@njit(cache=True, nogil=True)
def _ransac_plane_kernel(points, n_iter, threshold, min_up, n_score, seed):
    np.random.seed(seed)
    m = points.shape[0]
    # hypotheses are scored on a fixed random subset (preemptive RANSAC): the
    # ranking needs a few thousand points, not the whole cloud
    n_score = min(n_score, m)
    score = np.empty(n_score, dtype=np.int64)
    if n_score == m:
        for q in range(m):
            score[q] = q
    else:
        for q in range(n_score):
            score[q] = np.random.randint(m)
    best_count = -1
    best = np.zeros(4)
    for _ in range(n_iter):
        i = np.random.randint(m)
        j = np.random.randint(m)
        k = np.random.randint(m)
        if i == j or j == k or i == k:
            continue
        ax = points[j, 0] - points[i, 0]
        ay = points[j, 1] - points[i, 1]
        az = points[j, 2] - points[i, 2]
        bx = points[k, 0] - points[i, 0]
        by = points[k, 1] - points[i, 1]
        bz = points[k, 2] - points[i, 2]
        nx = ay * bz - az * by
        ny = az * bx - ax * bz
        nz = ax * by - ay * bx
        norm = np.sqrt(nx * nx + ny * ny + nz * nz)
        scale = np.sqrt((ax * ax + ay * ay + az * az) * (bx * bx + by * by + bz * bz))
        # (near-)collinear triple: the sine of the angle between the edges is ~0
        if scale == 0.0 or norm <= 1e-6 * scale:
            continue
        nx /= norm
        ny /= norm
        nz /= norm
        if nz < 0.0:
            nx, ny, nz = -nx, -ny, -nz
        if nz < min_up:
            continue
        p = -(nx * points[i, 0] + ny * points[i, 1] + nz * points[i, 2])
        count = 0
        for t in range(n_score):
            q = score[t]
            d = nx * points[q, 0] + ny * points[q, 1] + nz * points[q, 2] + p
            if -threshold <= d <= threshold:
                count += 1
        if count > best_count:
            best_count = count
            best[0] = nx
            best[1] = ny
            best[2] = nz
            best[3] = p
    return best, best_count


@njit(cache=True, nogil=True)
def _inlier_moments(points, plane, threshold):
    """Count, mean and scatter matrix of the points within ``threshold``."""
    count = 0
    mean = np.zeros(3)
    scatter = np.zeros((3, 3))
    for q in range(points.shape[0]):
        d = (plane[0] * points[q, 0] + plane[1] * points[q, 1]
             + plane[2] * points[q, 2] + plane[3])
        if -threshold <= d <= threshold:
            count += 1
            for a in range(3):
                mean[a] += points[q, a]
    if count == 0:
        return count, mean, scatter
    mean /= count
    for q in range(points.shape[0]):
        d = (plane[0] * points[q, 0] + plane[1] * points[q, 1]
             + plane[2] * points[q, 2] + plane[3])
        if -threshold <= d <= threshold:
            for a in range(3):
                for b in range(3):
                    scatter[a, b] += (points[q, a] - mean[a]) * (points[q, b] - mean[b])
    return count, mean, scatter


def fit_plane_ransac(points, *, n_iter=100, threshold=0.2, max_tilt=25.0,
                     min_inliers=30, seed=0, n_score=2000):
    """Fit the dominant near-horizontal plane by RANSAC (Fischler & Bolles).

    Hypotheses are planes through three non-collinear points drawn at random;
    they are ranked by the number of points within ``threshold`` (counted on
    a random subset of ``n_score`` points); the winner is refined by a
    least-squares (PCA) fit to all its inliers.

    Parameters
    ----------
    points : ndarray of shape (m, 3)
        Finite points.
    n_iter : int
        Number of hypotheses drawn.
    threshold : float
        Inlier distance in metres.
    max_tilt : float
        Hypotheses whose normal is more than this many degrees from vertical
        are rejected, so that a wall is never taken for the ground.
    min_inliers : int
        Fewer inliers than this (or fewer than 3 points) means no plane.
    seed : int
        Seed of the draws; equal seeds give equal planes.
    n_score : int
        Size of the subset on which hypotheses are ranked.

    Returns
    -------
    plane : Plane or None
        ``None`` when no acceptable plane exists.

    Examples
    --------
    >>> import numpy as np
    >>> from skautomata.perception import fit_plane_ransac
    >>> rng = np.random.default_rng(0)
    >>> ground = np.column_stack([rng.uniform(0, 10, (500, 2)), np.full(500, -0.3)])
    >>> clutter = rng.uniform(0, 3, (300, 3))
    >>> plane = fit_plane_ransac(np.vstack([ground, clutter]), seed=1)
    >>> bool(np.allclose(plane.normal, [0, 0, 1])), round(plane.offset, 3)
    (True, 0.3)
    """
    points = np.ascontiguousarray(points, dtype=np.float64)
    if points.shape[0] < max(3, min_inliers):
        return None
    min_up = float(np.cos(np.deg2rad(max_tilt)))
    best, count = _ransac_plane_kernel(points, int(n_iter), float(threshold), min_up,
                                       int(n_score), int(seed))
    if count < 0:
        return None
    count, centre, scatter = _inlier_moments(points, best, float(threshold))
    if count < max(3, min_inliers):
        return None
    _, vectors = np.linalg.eigh(scatter)
    normal = vectors[:, 0]
    if normal[2] < 0:
        normal = -normal
    if normal[2] < min_up:  # refinement drifted past the tilt limit: keep the hypothesis
        normal, offset = best[:3].copy(), float(best[3])
    else:
        offset = float(-normal @ centre)
    return Plane(normal, offset, int(count))


def plane_coordinates(points, plane):
    """In-plane coordinates ``(a, b)`` and height ``h`` of each point.

    ``a`` runs along the vehicle's forward axis projected onto the plane, ``b``
    to the left of it, ``h`` along the normal. For the nominal ground these
    are exactly the vehicle frame's ``x, y, z``.
    """
    n = plane.normal
    forward = np.array([1.0, 0.0, 0.0]) - n[0] * n
    forward /= np.linalg.norm(forward)
    left = np.cross(n, forward)
    return points @ forward, points @ left, plane.height(points)


def cell_index(values, low, size, n_cells):
    """Integer cell of each value on a regular grid; ``-1`` outside it."""
    idx = np.floor((values - low) / size).astype(np.int64)
    idx[(idx < 0) | (idx >= n_cells)] = -1
    return idx


def n_cells(value_range, size):
    """Number of cells of width ``size`` covering ``value_range``."""
    low, high = value_range
    return max(1, int(np.ceil((high - low) / size - 1e-9)))


@njit(cache=True, nogil=True)
def _line_score(cx, cy, w, i, j):
    dx = cx[j] - cx[i]
    dy = cy[j] - cy[i]
    length = np.sqrt(dx * dx + dy * dy)
    nx = -dy / length
    ny = dx / length
    d = -(nx * cx[i] + ny * cy[i])
    # a cell is on the line when its centre lies within half a cell of it: a
    # band of constant width, so the score does not favour diagonal lines
    reach = 0.5 + 1e-9
    s = 0.0
    for q in range(cx.shape[0]):
        if abs(nx * cx[q] + ny * cy[q] + d) <= reach:
            s += w[q]
    return s


@njit(cache=True, nogil=True)
def _ransac_line_kernel(cx, cy, w, n_iter, seed):
    m = cx.shape[0]
    best = 0.0
    if m * (m - 1) // 2 <= n_iter:
        for i in range(m):
            for j in range(i + 1, m):
                best = max(best, _line_score(cx, cy, w, i, j))
        return best
    np.random.seed(seed)
    for _ in range(n_iter):
        i = np.random.randint(m)
        j = np.random.randint(m)
        if i != j:
            best = max(best, _line_score(cx, cy, w, i, j))
    return best


def strongest_line(grid, *, n_iter=200, weighted=False, seed=0):
    """Score of the strongest straight line through the occupied cells of a grid.

    A hypothesis is the line through the centres of two occupied cells; its
    score is the number of occupied cells on it -- cells whose centre lies
    within half a cell of the line, the discrete ``j_y = a j_x + b`` --
    (``weighted=False``) or the sum of their values (``weighted=True``). When the number of cell
    pairs is at most ``n_iter`` all pairs are tried, so small grids get the
    exact maximum.

    Parameters
    ----------
    grid : ndarray of shape (nx, ny)
        Non-negative cell values; a cell is occupied when its value is > 0.
    n_iter : int
        Number of random hypotheses.
    weighted : bool
        Sum cell values instead of counting cells.
    seed : int
        Seed of the hypothesis draws.

    Returns
    -------
    score : float
        0 for an empty grid, the cell's value (or 1) for a single cell.
    """
    cx, cy = np.nonzero(grid > 0)
    if cx.size == 0:
        return 0.0
    w = grid[cx, cy].astype(np.float64) if weighted else np.ones(cx.size)
    if cx.size == 1:
        return float(w[0])
    return float(_ransac_line_kernel(cx.astype(np.float64), cy.astype(np.float64),
                                     w, int(n_iter), int(seed)))


def heron_areas(a, b, c):
    """Triangle areas from side lengths by Heron's formula, numerically stable.

    Uses Kahan's arrangement with sides sorted ``a >= b >= c``; the textbook
    form loses all precision for the needle-like triangles between adjacent
    laser beams (0.5 degree apart). Exact scaling by a power of two keeps
    the intermediate product finite for any sides whose area is (an area
    beyond the largest float is ``inf``).
    """
    sides = np.sort(np.stack([a, b, c], axis=-1), axis=-1)[..., ::-1]
    # sides scaled by a power of two near the largest (exact): the product of four sums
    # would overflow for sides above ~1e77 although the area itself is representable
    _, exponent = np.frexp(np.where(np.isfinite(sides[..., 0]), sides[..., 0], 1.0))
    scale = np.ldexp(1.0, exponent - 1)  # at most 2**1023: finite
    a, b, c = (sides[..., k] / scale for k in range(3))
    prod = (a + (b + c)) * (c - (a - b)) * (c + (a - b)) * (a + (b - c))
    return 0.25 * np.sqrt(np.maximum(prod, 0.0)) * scale * scale
