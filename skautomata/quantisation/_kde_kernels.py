"""The per-class densities of one feature in a few compiled passes, for small samples.

:func:`class_densities` gives the same bandwidths and grids as
:class:`~skautomata.quantisation._kde.SampleStatistics`,
:func:`~skautomata.quantisation._kde.outlier_fences`,
:func:`~skautomata.quantisation._kde.rule_of_thumb_bandwidth` and
:func:`~skautomata.quantisation._kde.fit_grid_density` called class by class,
with the same floating-point operations (numpy's pairwise summation
included), so that a fit of a few hundred rows per class does not pay for
some thirty numpy calls per class. The kernels' ``exp`` and ``ndtr`` stay
numpy's and scipy's (numba's ``exp`` differs from numpy's in the last bit),
and so do the convolutions (numpy's are BLAS dot products, summed in an
order of their own): the densities are the same bit for bit, so that no
level's merging can turn on a rounding difference.

Every case the compiled passes do not cover (``bandwidth="cv"``, classes
above ``SORT_LIMIT`` values, values near the floating-point range) returns
``None``: the caller then takes the numpy path, which also raises its
errors.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from scipy.special import ndtr

from ._kde import (KERNEL_REACH, MAX_GRID, MIN_GRID, MIN_STEP_ULPS, OUTLIER_FENCE, SORT_LIMIT,
                   GridDensity, _convolve)

_RULES = {"scott": 0, "silverman": 1}
_FIXED = 2
# class status
_FITTED, _EMPTY, _NUMPY = 0, 1, 2


@njit(cache=True, nogil=True)
def _block_sum(a, lo, n):
    """numpy's pairwise summation of at most 128 values: eight running sums."""
    if n < 8:
        res = 0.0
        for i in range(lo, lo + n):
            res += a[i]
        return res
    r0, r1, r2, r3 = a[lo], a[lo + 1], a[lo + 2], a[lo + 3]
    r4, r5, r6, r7 = a[lo + 4], a[lo + 5], a[lo + 6], a[lo + 7]
    i = 8
    m = n - n % 8
    while i < m:
        r0 += a[lo + i]
        r1 += a[lo + i + 1]
        r2 += a[lo + i + 2]
        r3 += a[lo + i + 3]
        r4 += a[lo + i + 4]
        r5 += a[lo + i + 5]
        r6 += a[lo + i + 6]
        r7 += a[lo + i + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        res += a[lo + i]
        i += 1
    return res


@njit(cache=True, nogil=True)
def _pairwise_sum(a, lo, n):
    """``np.add.reduce(a[lo:lo + n])`` for contiguous float64: numpy's pairwise summation.

    Above 128 values numpy sums both halves (the first a multiple of 8 long)
    and adds them; here the halving runs on an explicit stack (numba's cache
    cannot reload a recursive function).
    """
    if n <= 128:
        return _block_sum(a, lo, n)
    los = np.empty(64, dtype=np.int64)
    ns = np.empty(64, dtype=np.int64)
    left_done = np.zeros(64, dtype=np.bool_)
    left_sum = np.empty(64)
    top = 0
    los[0], ns[0], left_done[0] = lo, n, False
    while True:
        if ns[top] > 128:  # descend into the first half
            half = ns[top] // 2
            half -= half % 8
            top += 1
            los[top], ns[top], left_done[top] = los[top - 1], half, False
            continue
        v = _block_sum(a, los[top], ns[top])
        top -= 1
        while top >= 0 and left_done[top]:  # a second half: add it to the first
            v = left_sum[top] + v
            top -= 1
        if top < 0:
            return v
        # a first half: keep it, then the second half
        half = ns[top] // 2
        half -= half % 8
        left_done[top], left_sum[top] = True, v
        top += 1
        los[top], ns[top], left_done[top] = los[top - 1] + half, ns[top - 1] - half, False


@njit(cache=True, nogil=True)
def _ulp(x):
    """``math.ulp`` of a float (numba has none)."""
    x = abs(x)
    if math.isinf(x):
        return x
    up = np.nextafter(x, np.inf)
    if math.isinf(up):  # the largest finite float: the gap below it is the same
        return x - np.nextafter(x, 0.0)
    return up - x


@njit(cache=True, nogil=True)
def _order_statistics(s, lo, n):
    """Minimum, maximum, median and the 1st, 25th, 75th, 99th percentiles of the sorted
    ``s[lo:lo + n]``, as :class:`SampleStatistics` computes them."""
    last = n - 1
    median = s[lo + last // 2] if n % 2 else (s[lo + last // 2] + s[lo + n // 2]) / 2
    out = np.empty(7)
    out[0], out[1], out[2] = s[lo], s[lo + last], median
    k = 3
    for q in (0.01, 0.25, 0.75, 0.99):
        index = last * q
        below = math.floor(index)
        if index >= last:
            out[k] = s[lo + last]
        else:
            a, b = s[lo + below], s[lo + min(below + 1, last)]
            t = index - below
            diff = b - a
            out[k] = b - diff * (1 - t) if t >= 0.5 else a + diff * t
        k += 1
    return out


@njit(cache=True, nogil=True)
def _spread(st):
    """``_kde._spread`` of :func:`_order_statistics`' output."""
    iqr, inner = st[5] - st[4], st[6] - st[3]
    if iqr > 0 and math.isfinite(iqr):
        return iqr
    if inner > 0 and math.isfinite(inner):
        return inner
    if math.isinf(iqr):
        return iqr
    return st[1] - st[0]


@njit(cache=True, nogil=True)
def _grid_nodes(lo, hi, h):
    """``_kde._grid_for``'s start, stop and number of nodes; 0 nodes where it would take
    numpy's path (subnormal spacing) or raise (a span beyond the float range)."""
    pad = max(KERNEL_REACH * h, 2.0 * MIN_STEP_ULPS * _ulp(max(abs(lo), abs(hi))))
    if h == 0 and hi == lo:
        pad = max(pad, 0.5)
    start, stop = lo - pad, hi + pad
    width = stop - start
    if not math.isfinite(width):
        return start, stop, 0
    if h > 0:
        nodes = 16.0 * width / h
        n_nodes = MAX_GRID if nodes >= MAX_GRID else max(math.ceil(nodes) + 1, MIN_GRID)
    else:
        n_nodes = MAX_GRID
    n_nodes = min(n_nodes, MAX_GRID)
    most = width / (MIN_STEP_ULPS * _ulp(max(abs(start), abs(stop))))
    if most < n_nodes:
        n_nodes = math.floor(most) + 1
    n_nodes = max(n_nodes, 3)
    if width / (n_nodes - 1) == 0:
        return start, stop, 0
    return start, stop, n_nodes


@njit(cache=True, nogil=True)
def _prepare(column, starts, ends, rule, fixed_h, feature_scale):
    """First pass: per class, its bandwidth, grid, binned counts and kernel arguments.

    Returns ``status`` (per class: fitted, no finite value, or numpy's path
    needed), ``h``, the number of finite values, the grid's ``first`` node, ``n_nodes``, ``start``,
    ``stop`` and ``reach``, the stacked ``counts``, and the kernels' scaled
    offsets (``offsets / h``, stacked, ``2 reach + 1`` per class).
    """
    n_classes = starts.shape[0]
    status = np.zeros(n_classes, dtype=np.int64)
    h_out = np.full(n_classes, np.nan)
    n_nodes = np.zeros(n_classes, dtype=np.int64)
    reach = np.zeros(n_classes, dtype=np.int64)
    grid_start = np.zeros(n_classes)
    grid_stop = np.zeros(n_classes)
    size = np.zeros(n_classes, dtype=np.int64)
    values = np.empty(column.shape[0])  # each class's finite values, clipped, in row order
    for z in range(n_classes):
        row0, n = starts[z], 0
        for r in range(starts[z], ends[z]):
            if math.isfinite(column[r]):
                values[row0 + n] = column[r]
                n += 1
        size[z] = n
        if n == 0:
            status[z] = _EMPTY
            continue
        x = values[row0:row0 + n]
        s = np.sort(x)
        st = _order_statistics(s, 0, n)
        minimum, maximum = st[0], st[1]
        fence = OUTLIER_FENCE * _spread(st)
        low, high = st[4] - fence, st[5] + fence
        clipped = not (minimum >= low and maximum <= high)
        lo, hi = minimum, maximum
        n_in, in_first = n, 0
        if clipped:
            in_first = 0
            while s[in_first] < low:
                in_first += 1
            in_last = n - 1
            while s[in_last] > high:
                in_last -= 1
            lo, hi = s[in_first], s[in_last]
            n_in = in_last - in_first + 1
        if rule == _FIXED:
            h = fixed_h
        else:
            inliers = x
            if clipped:
                inliers = np.empty(n_in)
                k = 0
                for i in range(n):
                    if x[i] >= lo and x[i] <= hi:
                        inliers[k] = x[i]
                        k += 1
            sd = 0.0
            if n_in > 1:
                st_in = st if not clipped else _order_statistics(s, in_first, n_in)
                centre = st_in[2]
                scale = max(st_in[1] - centre, centre - st_in[0])
                if not math.isfinite(scale):
                    status[z] = _NUMPY
                    continue
                if scale != 0:
                    u = (inliers - centre) / scale
                    u -= _pairwise_sum(u, 0, n_in) / n_in
                    u *= u
                    sd = scale * math.sqrt(_pairwise_sum(u, 0, n_in) / (n_in - 1))
            if rule == 0:
                h = float(n_in) ** (-0.2) * sd
            else:
                h = (0.75 * n_in) ** (-0.2) * sd
            if feature_scale > 0:
                floor = 1e-3 * feature_scale
            else:
                floor = 1e-3 * max(1.0, abs(inliers[0]))
            h = max(h, floor)
        h_out[z] = h
        start, stop, nodes = _grid_nodes(lo, hi, h)
        if nodes == 0 or not h > 0:
            status[z] = _NUMPY
            continue
        step = (stop - start) / (nodes - 1)
        # the spacing the density reads off its grid: node 1 minus node 0
        step = (1.0 * step + start) - start
        width = max(math.ceil(KERNEL_REACH * h / step), 1)
        if clipped:
            for i in range(n):
                x[i] = min(max(x[i], lo), hi)
        n_nodes[z], reach[z] = nodes, width
        grid_start[z], grid_stop[z] = start, stop
    first = np.zeros(n_classes + 1, dtype=np.int64)
    kernel_first = np.zeros(n_classes + 1, dtype=np.int64)
    for z in range(n_classes):
        first[z + 1] = first[z] + n_nodes[z]
        kernel_first[z + 1] = kernel_first[z] + (2 * reach[z] + 1 if n_nodes[z] else 0)
    grid = np.empty(first[n_classes])
    counts = np.zeros(first[n_classes])
    scaled = np.empty(kernel_first[n_classes])
    for z in range(n_classes):
        nodes = n_nodes[z]
        if nodes == 0:
            continue
        g = grid[first[z]:first[z] + nodes]
        start, stop = grid_start[z], grid_stop[z]
        spacing = (stop - start) / (nodes - 1)
        for k in range(nodes):  # np.linspace's nodes
            g[k] = k * spacing + start
        g[nodes - 1] = stop
        step = g[1] - start
        # linear binning as two np.bincount calls: each node's two sums kept apart
        c = counts[first[z]:first[z] + nodes]
        right = np.zeros(nodes)
        n = size[z]
        x = values[starts[z]:starts[z] + n]
        for i in range(n):
            pos = (x[i] - start) / step
            left = min(int(pos), nodes - 2)
            frac = min(pos - left, 1.0)
            c[left] += 1.0 - frac
            right[left + 1] += frac
        for k in range(nodes):
            c[k] = (c[k] + right[k]) / n
        width = reach[z]
        h = h_out[z]
        base = kernel_first[z] + width
        for k in range(-width, width + 1):
            scaled[base + k] = (k * step) / h
    return status, h_out, size, first, n_nodes, reach, grid, counts, kernel_first, scaled


@njit(cache=True, nogil=True)
def _normalise_kernels(pdf_kernel, kernel_first, grid, first, n_nodes):
    """Each class's density kernel divided by its sum times the grid spacing, in place."""
    for z in range(n_nodes.shape[0]):
        if n_nodes[z]:
            k0, k1 = kernel_first[z], kernel_first[z + 1]
            pk = pdf_kernel[k0:k1]
            pk /= _pairwise_sum(pk, 0, k1 - k0) * (grid[first[z] + 1] - grid[first[z]])


@njit(cache=True, nogil=True)
def _finish(pdf, cdf, counts, first, n_nodes, reach):
    """``fit_grid_density`` after its convolutions, for every class, in place: the density
    clipped at 0, the mass beyond the kernel's reach added to the CDF, which is clipped to
    [0, 1], made non-decreasing and ended at 1."""
    for z in range(n_nodes.shape[0]):
        nodes = n_nodes[z]
        if nodes == 0:
            continue
        a, width = first[z], reach[z]
        for k in range(a, a + nodes):
            pdf[k] = max(pdf[k], 0.0)
        total = 0.0
        for k in range(width + 1, nodes):  # np.cumsum, sequential
            total += counts[a + k - width - 1]
            cdf[a + k] += total
        running = 0.0
        for k in range(a, a + nodes):
            v = min(max(cdf[k], 0.0), 1.0)
            running = v if k == a else max(running, v)
            cdf[k] = running
        cdf[a + nodes - 1] = 1.0


def class_densities(column, starts, ends, bandwidth, feature_scale):
    """Bandwidths and :class:`GridDensity` of every class of one feature, or ``None``.

    Parameters
    ----------
    column : ndarray of float64
        The feature's values, rows grouped by class (NaN and +-inf allowed).
    starts, ends : ndarray of int64
        Each class's rows ``column[starts[z]:ends[z]]``.
    bandwidth : {"scott", "silverman"} or float
        The quantiser's ``bandwidth`` (``"cv"`` is not covered).
    feature_scale : float
        The robust spread of the feature's finite values.

    Returns
    -------
    (bandwidths, densities) or None
        ``bandwidths[z]`` (NaN without finite values) and ``densities[z]``
        (``None`` without finite values); ``None`` where numpy's path is
        needed.
    """
    if (ends - starts).max(initial=0) > SORT_LIMIT:
        # large classes: numpy partitions rather than sorts them, and per-call costs are moot
        return None
    if isinstance(bandwidth, str):
        if bandwidth not in _RULES:
            return None
        rule, fixed = _RULES[bandwidth], 0.0
    else:
        rule, fixed = _FIXED, float(bandwidth)
    status, h, size, first, n_nodes, reach, grid, counts, kernel_first, scaled = _prepare(
        column, starts, ends, rule, fixed, float(feature_scale))
    if (status == _NUMPY).any():
        return None
    pdf_kernel, cdf_kernel = np.exp(-0.5 * scaled ** 2), ndtr(scaled)
    _normalise_kernels(pdf_kernel, kernel_first, grid, first, n_nodes)
    pdf, cdf = np.empty(counts.shape[0]), np.empty(counts.shape[0])
    for z in np.flatnonzero(n_nodes).tolist():  # numpy's convolutions: the same sums
        a, b, k0, k1 = first[z], first[z + 1], kernel_first[z], kernel_first[z + 1]
        pdf[a:b] = _convolve(counts[a:b], pdf_kernel[k0:k1])
        cdf[a:b] = _convolve(counts[a:b], cdf_kernel[k0:k1])
    _finish(pdf, cdf, counts, first, n_nodes, reach)
    densities = []
    for z, state in enumerate(status.tolist()):
        if state == _EMPTY:
            densities.append(None)
            continue
        a, b = first[z], first[z + 1]
        densities.append(GridDensity(grid=grid[a:b], pdf=pdf[a:b], cdf=cdf[a:b],
                                     bandwidth=float(h[z]), n_samples=int(size[z])))
    return h, densities
