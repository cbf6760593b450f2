"""The orchard world: ground, objects, semantic zones and the tractor's route.

The default map follows the paper's Fig. 2: a garage and a road (zone 1, open
field) lead to a headland (zone 2) that surrounds two orchard blocks, an apple
block (zone 3, dense trees: trees 1.2 m apart, crowns touching and hanging into
the lanes) and a pear block (zone 4, sparse trees: 3.5 m apart, high crowns,
many trees missing, so that stretches look like open field). A fence closes
the headland at the back; marker posts line its front; a few nut trees and
bushes stand by the back road.

World frame: x east, y north, z up, metres.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from sklearn.utils import check_random_state

from ._recording import HIT_PERSON, HIT_STRUCTURE, HIT_TRUNK

#: Zone codes in the paper's numbering (Sec. 4.1).
OPEN_FIELD, HEADLAND, DENSE_TREES, SPARSE_TREES = 1, 2, 3, 4
ZONE_NAMES = {1: "open field", 2: "headland", 3: "dense trees", 4: "sparse trees"}

#: Pairs of zones that share a border on the default map (unordered): the
#: headland surrounds both orchard blocks and lies between them and the road,
#: so every change of zone on a tour passes through it.
ZONE_ADJACENCY = frozenset({(1, 2), (2, 3), (2, 4)})

#: Foliage multiplier per season: (laser density, crown size).
SEASONS = {
    "summer": (1.0, 1.0),
    "spring": (0.6, 0.9),
    "autumn": (0.5, 0.95),
    "winter": (0.12, 0.8),
}


@dataclass
class Person:
    """A person standing (``amplitude == 0``) or walking back and forth.

    The position at time ``t`` is ``anchor + direction * amplitude * sin(2 pi t / period + phase)``.
    """

    anchor: np.ndarray
    direction: np.ndarray
    amplitude: float = 0.0
    period: float = 20.0
    phase: float = 0.0
    radius: float = 0.25
    height: float = 1.75

    def position(self, t):
        """Position ``(x, y)`` at time ``t`` (seconds)."""
        s = self.amplitude * np.sin(2.0 * np.pi * t / self.period + self.phase)
        return self.anchor + self.direction * s


@dataclass
class OrchardWorld:
    """Geometry of a simulated world.

    Parameters
    ----------
    trunks : ndarray of shape (n, 4)
        Solid vertical cylinders ``(x, y, radius, height)`` (tree trunks).
    posts : ndarray of shape (n, 4)
        Solid vertical cylinders ``(x, y, radius, height)`` (marker and fence posts).
    crowns : ndarray of shape (n, 6)
        Foliage ellipsoids ``(x, y, z_centre, radius, half_height, density)``;
        ``density`` is the laser's extinction rate inside the crown (1/m).
    walls : ndarray of shape (n, 7)
        Vertical rectangles ``(x0, y0, x1, y1, height, laser_opacity,
        camera_opacity)``: fences (permeable) and walls (opaque).
    ground : ndarray
        Height field ``(z0, gx, gy, [amp, kx, ky, phase] ...)``: the height at
        ``(x, y)`` is ``z0 + gx x + gy y`` plus ``amp sin(kx x + ky y + phase)``
        for each wave.
    zones : ndarray of shape (n, 5)
        Rectangles ``(x0, y0, x1, y1, zone)``; the first that contains a point
        gives its zone, :data:`OPEN_FIELD` when none does.
    route : ndarray of shape (n, 2)
        Waypoints of the tour.
    route_speed : ndarray of shape (n - 1,)
        Cruise speed on each leg of the route, m/s.
    people : list of Person

    Examples
    --------
    >>> import numpy as np
    >>> from skautomata.datasets import OrchardWorld
    >>> w = OrchardWorld(trunks=np.array([[5.0, 0.0, 0.2, 2.0]]))
    >>> w.zone_at(np.array([[0.0, 0.0]])).tolist()
    [1]
    """

    trunks: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))
    posts: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))
    crowns: np.ndarray = field(default_factory=lambda: np.zeros((0, 6)))
    walls: np.ndarray = field(default_factory=lambda: np.zeros((0, 7)))
    ground: np.ndarray = field(default_factory=lambda: np.zeros(3))
    zones: np.ndarray = field(default_factory=lambda: np.zeros((0, 5)))
    route: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    route_speed: np.ndarray = field(default_factory=lambda: np.zeros(0))
    people: list = field(default_factory=list)
    meta: dict = field(default_factory=dict)

    def __post_init__(self):
        self.trunks = np.asarray(self.trunks, dtype=float).reshape(-1, 4)
        self.posts = np.asarray(self.posts, dtype=float).reshape(-1, 4)
        self.crowns = np.asarray(self.crowns, dtype=float).reshape(-1, 6)
        self.walls = np.asarray(self.walls, dtype=float).reshape(-1, 7)
        self.ground = np.asarray(self.ground, dtype=float).ravel()
        self.zones = np.asarray(self.zones, dtype=float).reshape(-1, 5)
        self.route = np.asarray(self.route, dtype=float).reshape(-1, 2)
        self.route_speed = np.asarray(self.route_speed, dtype=float).ravel()
        if self.ground.size < 3 or (self.ground.size - 3) % 4:
            raise ValueError("ground must hold (z0, gx, gy) followed by groups of 4 wave terms")
        if np.any(self.crowns[:, 5] <= 0):
            raise ValueError("crown densities must be positive")

    def zone_at(self, xy):
        """Zone code of each point of ``xy`` (shape ``(n, 2)``)."""
        xy = np.atleast_2d(np.asarray(xy, dtype=float))
        out = np.full(len(xy), OPEN_FIELD, dtype=np.int64)
        done = np.zeros(len(xy), dtype=bool)
        for x0, y0, x1, y1, z in self.zones:
            inside = (~done & (xy[:, 0] >= x0) & (xy[:, 0] <= x1)
                      & (xy[:, 1] >= y0) & (xy[:, 1] <= y1))
            out[inside] = int(z)
            done |= inside
        return out

    def ground_height(self, x, y):
        """Ground height at ``(x, y)`` (arrays broadcast)."""
        g = self.ground
        h = g[0] + g[1] * np.asarray(x, float) + g[2] * np.asarray(y, float)
        for amp, kx, ky, ph in g[3:].reshape(-1, 4):
            h = h + amp * np.sin(kx * np.asarray(x, float) + ky * np.asarray(y, float) + ph)
        return h

    def people_at(self, t):
        """People as ``(n, 4)`` cylinders ``(x, y, radius, height)`` at time ``t``."""
        if not self.people:
            return np.zeros((0, 4))
        return np.array([[*p.position(t), p.radius, p.height] for p in self.people])

    # --- views of the geometry for the two sensors --------------------------

    def laser_geometry(self, laser_z, t=0.0):
        """Horizontal cross-sections at height ``laser_z`` above the ground at z=0.

        Returns solid circles with labels, crown circles with densities, and
        segments with labels and opacity, as the laser's ray caster takes them.
        """
        solids, labels = [], []
        for arr, lab in ((self.trunks, HIT_TRUNK), (self.posts, HIT_STRUCTURE),
                         (self.people_at(t), HIT_PERSON)):
            keep = arr[:, 3] >= laser_z
            solids.append(arr[keep, :3])
            labels.append(np.full(int(keep.sum()), lab, dtype=np.int8))
        circles = np.concatenate(solids) if solids else np.zeros((0, 3))
        circle_labels = np.concatenate(labels)
        c = self.crowns
        rel = (laser_z - c[:, 2]) / c[:, 4]
        inside = np.abs(rel) < 1.0
        r = np.where(inside, c[:, 3] * np.sqrt(np.clip(1.0 - rel ** 2, 0.0, None)), 0.0)
        keep = r > 0.0
        crowns = np.column_stack([c[keep, 0], c[keep, 1], r[keep]])
        density = c[keep, 5].copy()
        w = self.walls[self.walls[:, 4] >= laser_z]
        return (np.ascontiguousarray(circles), circle_labels,
                np.ascontiguousarray(crowns), density,
                np.ascontiguousarray(w[:, :4]), np.full(len(w), HIT_STRUCTURE, np.int8),
                np.ascontiguousarray(w[:, 5]))

    def camera_geometry(self, t=0.0):
        """3-D shapes as the stereo camera's ray caster takes them.

        Object heights are relative to the ground under each object.
        """
        parts, labels = [], []
        for arr, lab in ((self.trunks, HIT_TRUNK), (self.posts, HIT_STRUCTURE),
                         (self.people_at(t), HIT_PERSON)):
            base = self.ground_height(arr[:, 0], arr[:, 1]) if len(arr) else np.zeros(0)
            parts.append(np.column_stack([arr[:, :3], base, base + arr[:, 3]]))
            labels.append(np.full(len(arr), lab, dtype=np.int8))
        cyl = np.concatenate(parts)
        c = self.crowns
        base = self.ground_height(c[:, 0], c[:, 1])
        ell = np.column_stack([c[:, 0], c[:, 1], base + c[:, 2], c[:, 3], c[:, 4]])
        # vision sees foliage as a surface that is opaque when dense
        ell_opacity = 1.0 - np.exp(-2.0 * c[:, 5])
        w = self.walls
        wb = self.ground_height(0.5 * (w[:, 0] + w[:, 2]), 0.5 * (w[:, 1] + w[:, 3]))
        rect = np.column_stack([w[:, :4], wb - 0.2, wb + w[:, 4]])
        return (np.ascontiguousarray(cyl), np.concatenate(labels),
                np.ascontiguousarray(ell), ell_opacity,
                np.ascontiguousarray(rect), np.full(len(w), HIT_STRUCTURE, np.int8),
                np.ascontiguousarray(w[:, 6]))


def _tree_row(x, y0, y1, spacing, rng, jitter=0.08):
    y = np.arange(y0, y1 + 1e-9, spacing)
    return np.column_stack([x + jitter * rng.standard_normal(len(y)),
                            y + jitter * rng.standard_normal(len(y))])


def _missing_mask(n, rate, rng, mean_gap=2.5):
    """Trees missing in runs (a dead tree is rarely alone), about ``rate`` overall."""
    missing = np.zeros(n, dtype=bool)
    if rate <= 0:
        return missing
    i = 0
    p_start = rate / (mean_gap * (1 - rate) + rate)
    while i < n:
        if rng.random_sample() < p_start:
            gap = int(rng.geometric(1.0 / mean_gap))
            missing[i:i + gap] = True
            i += gap
        else:
            i += 1
    return missing


def make_orchard_world(*, season="summer", n_people=6, missing_tree_rate=0.3,
                       ground_roughness=0.15, ground_tilt=0.01, random_state=None):
    """Build the default orchard map of Fig. 2 of the paper.

    Parameters
    ----------
    season : {"summer", "spring", "autumn", "winter"}, default="summer"
        Sets the foliage density and crown size.
    n_people : int, default=6
        People standing or walking near the route.
    missing_tree_rate : float in [0, 1), default=0.3
        Fraction of missing trees in the sparse (pear) block.
    ground_roughness : float, default=0.15
        Amplitude in metres of the ground's undulations.
    ground_tilt : float, default=0.01
        Slope of the ground's overall tilt.
    random_state : int, RandomState instance or None
        Seed for tree jitter, crown sizes, missing trees and people.

    Returns
    -------
    OrchardWorld

    Examples
    --------
    >>> from skautomata.datasets import make_orchard_world
    >>> w = make_orchard_world(random_state=0)
    >>> w.zone_at([[0, 0], [84, 77], [84, 40], [136, 40]]).tolist()
    [1, 2, 3, 4]
    """
    if season not in SEASONS:
        raise ValueError(f"season must be one of {sorted(SEASONS)}, got {season!r}")
    if int(n_people) != n_people or n_people < 0:
        raise ValueError(f"n_people must be a non-negative integer, got {n_people}")
    if not 0.0 <= missing_tree_rate < 1.0:
        raise ValueError(f"missing_tree_rate must be in [0, 1), got {missing_tree_rate}")
    if ground_roughness < 0:
        raise ValueError(f"ground_roughness must be >= 0, got {ground_roughness}")
    rng = check_random_state(random_state)
    density_f, size_f = SEASONS[season]

    trunks, crowns = [], []

    def add_trees(xy, trunk_r, trunk_h, crown_r, crown_z, crown_h, density):
        n = len(xy)
        cr = size_f * crown_r * (1 + 0.12 * rng.standard_normal(n))
        trunks.append(np.column_stack([xy, np.full(n, trunk_r) * (1 + 0.2 * rng.random_sample(n)),
                                       np.full(n, trunk_h)]))
        crowns.append(np.column_stack([
            xy[:, 0] + 0.15 * rng.standard_normal(n), xy[:, 1] + 0.15 * rng.standard_normal(n),
            crown_z + 0.1 * rng.standard_normal(n), np.clip(cr, 0.2, None),
            crown_h * size_f * (1 + 0.1 * rng.standard_normal(n)),
            density_f * density * np.exp(0.25 * rng.standard_normal(n))]))

    # dense apple block, rows along y every 4 m, lane centred at x = 84
    for x in np.arange(66.0, 102.1, 4.0):
        add_trees(_tree_row(x, 12.0, 68.0, 1.2, rng), 0.07, 1.2, 1.15, 1.5, 1.3, 2.5)
    # sparse pear block, rows every 5 m, lane centred at x = 136; high crowns
    for x in np.arange(118.5, 158.6, 5.0):
        xy = _tree_row(x, 12.0, 68.0, 3.5, rng)
        xy = xy[~_missing_mask(len(xy), missing_tree_rate, rng)]
        add_trees(xy, 0.11, 2.0, 1.1, 2.7, 1.2, 1.5)
    # nut trees south of the back road and a few roadside bushes
    nut = np.column_stack([rng.uniform(35, 75, 9), rng.uniform(-24, -18, 9)])
    add_trees(nut, 0.15, 2.0, 1.8, 3.0, 1.3, 1.8)
    bush = np.column_stack([rng.uniform(10, 60, 6), rng.choice([-4.0, 4.0], 6)
                            + rng.uniform(-1, 1, 6)])
    add_trees(bush, 0.03, 0.3, 0.7, 0.6, 0.6, 3.0)
    trunks = np.concatenate(trunks)
    crowns = np.concatenate(crowns)

    # back fence of the headland (wire mesh: partly permeable) with posts
    fence_y = 80.0
    fx = np.arange(55.0, 170.1, 5.0)
    walls = [[fx[i], fence_y, fx[i + 1], fence_y, 1.2, 0.75, 0.6] for i in range(len(fx) - 1)]
    posts = [[x, fence_y, 0.06, 1.3] for x in fx]
    # markers along the front of the headland
    posts += [[x, 3.5, 0.05, 1.0] for x in np.arange(58.0, 170.0, 8.0)]
    # the garage: opaque walls
    gx0, gy0, gx1, gy1 = -14.0, -6.0, -5.0, 6.0
    for seg in ((gx0, gy0, gx1, gy0), (gx1, gy0, gx1, -2.0), (gx1, 2.0, gx1, gy1),
                (gx1, gy1, gx0, gy1), (gx0, gy1, gx0, gy0)):
        walls.append([*seg, 3.0, 1.0, 1.0])
    walls = np.array(walls)
    posts = np.array(posts)

    ground = [0.0, ground_tilt * 0.6, ground_tilt * 0.8]
    for _ in range(3):
        ang = rng.uniform(0, 2 * np.pi)
        k = 2 * np.pi / rng.uniform(15, 40)
        ground += [ground_roughness * rng.uniform(0.4, 1.0) / 1.6, k * np.cos(ang),
                   k * np.sin(ang), rng.uniform(0, 2 * np.pi)]

    zones = np.array([
        [64.0, 10.0, 104.0, 70.0, DENSE_TREES],
        [114.0, 10.0, 162.0, 70.0, SPARSE_TREES],
        [55.0, 3.0, 170.0, 82.0, HEADLAND],
    ])
    route = np.array([[-2.0, 0.0], [84.0, 0.0], [84.0, 77.0], [136.0, 77.0],
                      [136.0, -14.0], [-2.0, -14.0], [-2.0, -1.0]])
    route_speed = np.array([1.9, 1.1, 1.3, 1.3, 1.9, 1.0])

    world = OrchardWorld(trunks=trunks, posts=posts, crowns=crowns, walls=walls,
                         ground=np.array(ground), zones=zones, route=route,
                         route_speed=route_speed,
                         meta={"season": season, "missing_tree_rate": missing_tree_rate})
    world.people = _place_people(world, int(n_people), rng)
    return world


def _place_people(world, n_people, rng):
    """People near random points of the route, some standing, some walking."""
    route = world.route
    legs = np.diff(route, axis=0)
    lengths = np.hypot(legs[:, 0], legs[:, 1])
    cum = np.concatenate([[0.0], np.cumsum(lengths)])
    people = []
    for _ in range(n_people):
        s = rng.uniform(0.05, 0.95) * cum[-1]
        leg = min(np.searchsorted(cum, s, side="right") - 1, len(legs) - 1)
        tangent = legs[leg] / lengths[leg]
        normal = np.array([-tangent[1], tangent[0]])
        point = route[leg] + tangent * (s - cum[leg])
        anchor = point + normal * rng.choice([-1, 1]) * rng.uniform(1.2, 3.5)
        walking = rng.random_sample() < 0.5
        ang = rng.uniform(0, 2 * np.pi)
        people.append(Person(anchor=anchor, direction=np.array([np.cos(ang), np.sin(ang)]),
                             amplitude=rng.uniform(2.0, 5.0) if walking else 0.0,
                             period=rng.uniform(15.0, 40.0), phase=rng.uniform(0, 2 * np.pi)))
    return people
