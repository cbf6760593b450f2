"""Compiled ray casting of laser beams and camera rays against simple shapes.

The world is made of circles (trunks, posts, people, and the cross-section of
foliage crowns at the laser's height), segments (fences, walls) and, for the
camera, their 3-D versions (vertical cylinders, ellipsoids, vertical
rectangles) over a smooth height-field ground.

Foliage is *permeable*: a beam entering a crown travels an exponentially
distributed depth (rate ``density`` per metre) before it returns; if that
depth is longer than the chord the beam passes through. Random numbers are a
counter-based hash of ``(seed, frame, ray, object)``, so results do not depend
on the order of evaluation and need no random state inside the kernels.
"""

from __future__ import annotations

import numpy as np
from numba import njit



@njit(cache=True)
def _mix64(z):
    # splitmix64 finaliser
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


@njit(cache=True)
def hash_uniform(seed, a, b, c):
    """Uniform number in (0, 1) determined by four integers."""
    z = _mix64(np.uint64(seed) + np.uint64(0x9E3779B97F4A7C15))
    z = _mix64(z ^ np.uint64(a))
    z = _mix64(z ^ (np.uint64(b) * np.uint64(0x9E3779B97F4A7C15)))
    z = _mix64(z ^ (np.uint64(c) * np.uint64(0xD1B54A32D192ED03)))
    return ((z >> np.uint64(11)) + np.uint64(1)) * (1.0 / 9007199254740994.0)


@njit(cache=True)
def ray_circle(ox, oy, dx, dy, cx, cy, r):
    """Entry and exit distances of the ray ``o + t d`` (unit ``d``) through a circle.

    Returns ``(inf, inf)`` for a miss; the entry is clipped at 0 when the
    origin is inside.
    """
    fx = ox - cx
    fy = oy - cy
    b = fx * dx + fy * dy
    c = fx * fx + fy * fy - r * r
    disc = b * b - c
    if disc < 0.0:
        return np.inf, np.inf
    sq = np.sqrt(disc)
    t1 = -b + sq
    if t1 < 0.0:
        return np.inf, np.inf
    t0 = -b - sq
    if t0 < 0.0:
        t0 = 0.0
    return t0, t1


@njit(cache=True)
def ray_segment(ox, oy, dx, dy, x0, y0, x1, y1):
    """Distance along the ray ``o + t d`` to the segment, ``inf`` if it misses."""
    ex = x1 - x0
    ey = y1 - y0
    den = dx * ey - dy * ex
    if abs(den) < 1e-12:
        return np.inf
    wx = x0 - ox
    wy = y0 - oy
    t = (wx * ey - wy * ex) / den
    u = (wx * dy - wy * dx) / den
    if t < 0.0 or u < 0.0 or u > 1.0:
        return np.inf
    return t


@njit(cache=True)
def _point_segment_distance(px, py, x0, y0, x1, y1):
    ex = x1 - x0
    ey = y1 - y0
    ll = ex * ex + ey * ey
    u = 0.0
    if ll > 0.0:
        u = ((px - x0) * ex + (py - y0) * ey) / ll
        u = min(1.0, max(0.0, u))
    qx = x0 + u * ex - px
    qy = y0 + u * ey - py
    return np.sqrt(qx * qx + qy * qy)


@njit(cache=True)
def cast_scan(ox, oy, heading, angles, max_range,
              circles, circle_labels, crowns, crown_density,
              segments, segment_labels, segment_opacity,
              seed, frame, foliage_label):
    """Cast one horizontal laser scan.

    Parameters
    ----------
    ox, oy, heading : float
        Laser origin and heading in the world frame.
    angles : ndarray of shape (n_beams,)
        Beam directions relative to the heading.
    max_range : float
    circles : ndarray of shape (n_circles, 3)
        Solid circles ``(x, y, r)``; ``circle_labels`` gives their hit codes.
    crowns : ndarray of shape (n_crowns, 3)
        Permeable circles ``(x, y, r)`` with ``crown_density`` (1/m) each.
    segments : ndarray of shape (n_segments, 4)
        ``(x0, y0, x1, y1)``; a beam is stopped with probability
        ``segment_opacity``.
    seed, frame : int
        Keys of the counter-based random numbers.
    foliage_label : int
        Hit code given to returns inside crowns.

    Returns
    -------
    ranges : ndarray of shape (n_beams,)
        Distance to the first return, ``max_range`` where there is none.
    labels : ndarray of shape (n_beams,) of int8
        Hit code of the return, 0 where there is none.
    """
    n = angles.shape[0]
    ranges = np.full(n, max_range)
    labels = np.zeros(n, dtype=np.int8)
    # objects that can be reached at all
    reach_c = np.empty(circles.shape[0], dtype=np.int64)
    nc = 0
    for k in range(circles.shape[0]):
        ddx = circles[k, 0] - ox
        ddy = circles[k, 1] - oy
        if np.sqrt(ddx * ddx + ddy * ddy) - circles[k, 2] < max_range:
            reach_c[nc] = k
            nc += 1
    reach_f = np.empty(crowns.shape[0], dtype=np.int64)
    nf = 0
    for k in range(crowns.shape[0]):
        ddx = crowns[k, 0] - ox
        ddy = crowns[k, 1] - oy
        if crowns[k, 2] > 0.0 and np.sqrt(ddx * ddx + ddy * ddy) - crowns[k, 2] < max_range:
            reach_f[nf] = k
            nf += 1
    reach_s = np.empty(segments.shape[0], dtype=np.int64)
    ns = 0
    for k in range(segments.shape[0]):
        if _point_segment_distance(ox, oy, segments[k, 0], segments[k, 1],
                                   segments[k, 2], segments[k, 3]) < max_range:
            reach_s[ns] = k
            ns += 1
    for j in range(n):
        a = heading + angles[j]
        dx = np.cos(a)
        dy = np.sin(a)
        best = max_range
        lab = 0
        for q in range(nc):
            k = reach_c[q]
            t0, t1 = ray_circle(ox, oy, dx, dy, circles[k, 0], circles[k, 1], circles[k, 2])
            if t0 < best:
                best = t0
                lab = circle_labels[k]
        for q in range(ns):
            k = reach_s[q]
            t = ray_segment(ox, oy, dx, dy, segments[k, 0], segments[k, 1],
                            segments[k, 2], segments[k, 3])
            if t < best:
                if segment_opacity[k] >= 1.0 or \
                        hash_uniform(seed, frame, j, 1000003 + k) < segment_opacity[k]:
                    best = t
                    lab = segment_labels[k]
        for q in range(nf):
            k = reach_f[q]
            t0, t1 = ray_circle(ox, oy, dx, dy, crowns[k, 0], crowns[k, 1], crowns[k, 2])
            if t0 < best:
                u = hash_uniform(seed, frame, j, k)
                depth = -np.log(u) / crown_density[k]
                t = t0 + depth
                if t < t1 and t < best:
                    best = t
                    lab = foliage_label
        if lab != 0:
            ranges[j] = best
            labels[j] = lab
    return ranges, labels


@njit(cache=True)
def ground_height(x, y, ground):
    """Height of the ground at ``(x, y)``.

    ``ground`` holds ``(z0, gx, gy)`` followed by waves ``(amp, kx, ky, phase)``.
    """
    h = ground[0] + ground[1] * x + ground[2] * y
    k = 3
    while k + 3 < ground.shape[0]:
        h += ground[k] * np.sin(ground[k + 1] * x + ground[k + 2] * y + ground[k + 3])
        k += 4
    return h


@njit(cache=True)
def _ground_slope(x, y, ground):
    gx = ground[1]
    gy = ground[2]
    k = 3
    while k + 3 < ground.shape[0]:
        c = ground[k] * np.cos(ground[k + 1] * x + ground[k + 2] * y + ground[k + 3])
        gx += c * ground[k + 1]
        gy += c * ground[k + 2]
        k += 4
    return gx, gy


@njit(cache=True)
def _ray_ground(px, py, pz, dx, dy, dz, ground, max_range):
    if dz >= -1e-6:
        return np.inf
    # Newton's method on f(t) = ray height - ground height, from the crossing
    # of the horizontal plane through the ground below the camera
    t = (ground_height(px, py, ground) - pz) / dz
    for _ in range(12):
        x = px + t * dx
        y = py + t * dy
        f = pz + t * dz - ground_height(x, y, ground)
        gx, gy = _ground_slope(x, y, ground)
        df = dz - gx * dx - gy * dy
        if df >= 0.0:
            return np.inf
        step = f / df
        t -= step
        if t < 0.0 or t > 2.0 * max_range:
            return np.inf
        if abs(step) < 1e-7:
            return t
    return t


@njit(cache=True)
def _ray_cylinder(px, py, pz, dx, dy, dz, cx, cy, r, z0, z1):
    hxy = np.sqrt(dx * dx + dy * dy)
    best = np.inf
    if hxy > 1e-9:
        t0, t1 = ray_circle(px, py, dx / hxy, dy / hxy, cx, cy, r)
        if t0 < np.inf:
            t = t0 / hxy
            z = pz + t * dz
            if z0 <= z <= z1 and t > 0.0:
                best = t
    if dz < 0.0 and pz > z1:
        t = (z1 - pz) / dz
        qx = px + t * dx - cx
        qy = py + t * dy - cy
        if qx * qx + qy * qy <= r * r and t < best:
            best = t
    return best


@njit(cache=True)
def _ray_ellipsoid(px, py, pz, dx, dy, dz, cx, cy, cz, r, h):
    # scale z so that the ellipsoid becomes a sphere of radius r
    s = r / h
    fx = px - cx
    fy = py - cy
    fz = (pz - cz) * s
    ez = dz * s
    a = dx * dx + dy * dy + ez * ez
    b = fx * dx + fy * dy + fz * ez
    c = fx * fx + fy * fy + fz * fz - r * r
    disc = b * b - a * c
    if disc < 0.0:
        return np.inf
    sq = np.sqrt(disc)
    t0 = (-b - sq) / a
    if t0 > 0.0:
        return t0
    return np.inf


@njit(cache=True)
def _ray_rectangle(px, py, pz, dx, dy, dz, x0, y0, x1, y1, z0, z1):
    hxy = np.sqrt(dx * dx + dy * dy)
    if hxy < 1e-9:
        return np.inf
    t = ray_segment(px, py, dx / hxy, dy / hxy, x0, y0, x1, y1)
    if t == np.inf:
        return np.inf
    t = t / hxy
    z = pz + t * dz
    if z0 <= z <= z1:
        return t
    return np.inf


@njit(cache=True)
def _in_wedge(ddx, ddy, r, ax, ay, half):
    """Whether a circle at offset ``(ddx, ddy)`` meets the wedge of half-angle ``half``."""
    dc = np.sqrt(ddx * ddx + ddy * ddy)
    if dc <= r or half >= np.pi:
        return True
    c = min(1.0, max(-1.0, (ddx * ax + ddy * ay) / dc))
    return np.arccos(c) <= half + np.arcsin(r / dc)


@njit(cache=True)
def cast_camera(px, py, pz, dirs, max_range, ground,
                cylinders, cylinder_labels,
                ellipsoids, ellipsoid_opacity,
                rectangles, rectangle_labels, rectangle_opacity,
                seed, frame, ground_label, foliage_label):
    """Cast camera rays in 3-D and return the first surface each ray meets.

    Parameters
    ----------
    px, py, pz : float
        Camera centre in the world frame.
    dirs : ndarray of shape (n_rays, 3)
        Unit ray directions in the world frame.
    max_range : float
        Rays longer than this give no point.
    ground : ndarray
        Height-field parameters, see :func:`ground_height`.
    cylinders : ndarray of shape (n, 5)
        Vertical cylinders ``(x, y, r, z0, z1)`` with hit codes.
    ellipsoids : ndarray of shape (n, 5)
        Crowns ``(x, y, z_centre, r, half_height)``; a ray is stopped at the
        surface with probability ``ellipsoid_opacity``.
    rectangles : ndarray of shape (n, 6)
        Vertical rectangles ``(x0, y0, x1, y1, z0, z1)`` with hit codes and
        opacity.

    Returns
    -------
    t : ndarray of shape (n_rays,)
        Distance to the surface, ``inf`` where nothing is hit.
    labels : ndarray of shape (n_rays,) of int8
    """
    n = dirs.shape[0]
    out_t = np.full(n, np.inf)
    out_l = np.zeros(n, dtype=np.int8)
    # cull, then sort by nearest possible distance so that the search per ray
    # can stop as soon as no object can be closer than the current hit
    m_all = cylinders.shape[0] + ellipsoids.shape[0] + rectangles.shape[0]
    near = np.empty(m_all)
    kind = np.empty(m_all, dtype=np.int64)
    idx = np.empty(m_all, dtype=np.int64)
    # horizontal wedge that holds every ray: objects outside it are skipped
    ax = 0.0
    ay = 0.0
    for j in range(n):
        ax += dirs[j, 0]
        ay += dirs[j, 1]
    norm = np.sqrt(ax * ax + ay * ay)
    half = np.pi
    if norm > 1e-9:
        ax /= norm
        ay /= norm
        cmin = 1.0
        for j in range(n):
            hxy = np.sqrt(dirs[j, 0] ** 2 + dirs[j, 1] ** 2)
            if hxy < 1e-9:
                cmin = -1.0
                break
            cmin = min(cmin, (dirs[j, 0] * ax + dirs[j, 1] * ay) / hxy)
        half = np.arccos(max(-1.0, cmin))
    m = 0
    for k in range(cylinders.shape[0]):
        ddx = cylinders[k, 0] - px
        ddy = cylinders[k, 1] - py
        d = np.sqrt(ddx * ddx + ddy * ddy) - cylinders[k, 2]
        if d < max_range and _in_wedge(ddx, ddy, cylinders[k, 2], ax, ay, half):
            near[m] = max(d, 0.0)
            kind[m] = 0
            idx[m] = k
            m += 1
    for k in range(ellipsoids.shape[0]):
        ddx = ellipsoids[k, 0] - px
        ddy = ellipsoids[k, 1] - py
        d = np.sqrt(ddx * ddx + ddy * ddy) - ellipsoids[k, 3]
        if d < max_range and _in_wedge(ddx, ddy, ellipsoids[k, 3], ax, ay, half):
            near[m] = max(d, 0.0)
            kind[m] = 1
            idx[m] = k
            m += 1
    for k in range(rectangles.shape[0]):
        d = _point_segment_distance(px, py, rectangles[k, 0], rectangles[k, 1],
                                    rectangles[k, 2], rectangles[k, 3])
        if d < max_range:
            near[m] = d
            kind[m] = 2
            idx[m] = k
            m += 1
    order = np.argsort(near[:m])
    for j in range(n):
        dx = dirs[j, 0]
        dy = dirs[j, 1]
        dz = dirs[j, 2]
        hxy = np.sqrt(dx * dx + dy * dy)
        best = _ray_ground(px, py, pz, dx, dy, dz, ground, max_range)
        lab = ground_label if best < np.inf else 0
        for q in range(m):
            o = order[q]
            # horizontal distance bounds the 3-D distance from below
            if near[o] > best * hxy:
                break
            k = idx[o]
            if kind[o] == 0:
                t = _ray_cylinder(px, py, pz, dx, dy, dz, cylinders[k, 0], cylinders[k, 1],
                                  cylinders[k, 2], cylinders[k, 3], cylinders[k, 4])
                if t < best:
                    best = t
                    lab = cylinder_labels[k]
            elif kind[o] == 1:
                t = _ray_ellipsoid(px, py, pz, dx, dy, dz, ellipsoids[k, 0], ellipsoids[k, 1],
                                   ellipsoids[k, 2], ellipsoids[k, 3], ellipsoids[k, 4])
                if t < best and hash_uniform(seed, frame, j, k) < ellipsoid_opacity[k]:
                    best = t
                    lab = foliage_label
            else:
                t = _ray_rectangle(px, py, pz, dx, dy, dz, rectangles[k, 0], rectangles[k, 1],
                                   rectangles[k, 2], rectangles[k, 3], rectangles[k, 4],
                                   rectangles[k, 5])
                if t < best and (rectangle_opacity[k] >= 1.0 or hash_uniform(
                        seed, frame, j, 2000003 + k) < rectangle_opacity[k]):
                    best = t
                    lab = rectangle_labels[k]
        if best <= max_range:
            out_t[j] = best
            out_l[j] = lab
    return out_t, out_l
