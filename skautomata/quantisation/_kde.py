"""One-dimensional Gaussian kernel density estimates on a fine grid (Eq. 4-6).

The quantiser needs, per class, the CDF at arbitrary points and its inverse
at a handful of probabilities. Both come from a binned estimate: the samples
are linearly binned onto a grid fine against the bandwidth (spacing at most
h/16 unless the grid would exceed ``MAX_GRID`` nodes) and convolved with the
Gaussian kernel, or with its integral for the CDF, so that a 50,000-sample
class costs milliseconds instead of the O(n) per evaluation of an exact sum.

Outliers: a single glitch (a reading of 1e6 among values of order 1) must
not widen every kernel or stretch the grid. Spreads therefore come from
quartiles (:func:`robust_spread`), and values beyond :func:`outlier_fences`
are left out of the bandwidth and clipped onto the nearest inlier before
binning, so their mass stays in the outer levels (which reach +-inf anyway)
while the grid spans only the inliers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.signal import fftconvolve
from scipy.special import ndtr

#: Kernel support in bandwidths; beyond it the Gaussian weighs below 3e-7.
KERNEL_REACH = 5.0
MIN_GRID = 256
MAX_GRID = 2**18
BANDWIDTH_RULES = ("scott", "silverman", "cv")
#: Values further than this many robust spreads outside the quartiles are outliers.
OUTLIER_FENCE = 30.0
#: The grid spacing never goes below this many units in the last place of
#: the grid's values (distinct nodes for data with a large offset).
MIN_STEP_ULPS = 2.0


#: Samples up to this size are sorted whole; larger ones are only partitioned
#: at the ranks asked for (the same values, in linear instead of n log n time).
SORT_LIMIT = 20_000
#: The percentiles a spread is taken from, as ``np.percentile``'s ``[1, 25, 75, 99] / 100``.
SPREAD_LEVELS = (0.01, 0.25, 0.75, 0.99)


def order_values(x: np.ndarray, ranks) -> tuple[list, np.ndarray | None]:
    """The order statistics of the 1-D finite sample ``x`` at ``ranks`` (0-based).

    Returns them as Python floats, with the sorted sample when ``x`` was small
    enough to sort (at most ``SORT_LIMIT`` values), else ``None`` (it was
    only partitioned at ``ranks``).
    """
    if x.shape[0] <= SORT_LIMIT:
        ordered = np.sort(x)
        return ordered[ranks].tolist(), ordered
    ranks = list(ranks)
    return np.partition(x, sorted(set(ranks)))[ranks].tolist(), None


class SampleStatistics:
    """The order statistics of a non-empty 1-D finite sample that its density needs.

    The same values as ``np.min``, ``np.max``, ``np.median`` and
    ``np.percentile(x, [1, 25, 75, 99])`` (linear method), read off one sort
    of the sample (one partition for large samples) with the same floating
    point operations, so that a few hundred values do not pay for a dozen
    numpy calls.

    Attributes
    ----------
    n : int
    minimum, maximum, median : float
    percentiles : tuple of float
        The 1st, 25th, 75th and 99th percentiles.
    ordered : ndarray or None
        The sorted sample; ``None`` when it was only partitioned.
    """

    __slots__ = ("n", "minimum", "maximum", "median", "percentiles", "ordered")

    def __init__(self, x: np.ndarray):
        n = self.n = x.shape[0]
        last = n - 1
        # np.percentile's linear method: index (n - 1) q between floor and floor + 1
        where = [(last * q, math.floor(last * q)) for q in SPREAD_LEVELS]
        ranks = [0, last, last // 2, n // 2]
        for _, below in where:
            ranks += [below, min(below + 1, last)]
        values, self.ordered = order_values(x, ranks)
        self.minimum, self.maximum = values[0], values[1]
        # np.median: the mean of the middle two when n is even
        self.median = values[2] if n % 2 else (values[2] + values[3]) / 2
        percentiles = []
        for k, (index, below) in enumerate(where):
            a, b = values[4 + 2 * k], values[5 + 2 * k]
            if index >= last:  # n == 1
                percentiles.append(values[1])
                continue
            t = index - below
            diff = b - a
            # numpy's _lerp: from the nearer end, so that t = 1 gives b exactly
            percentiles.append(b - diff * (1 - t) if t >= 0.5 else a + diff * t)
        self.percentiles = tuple(percentiles)


def robust_spread(x: np.ndarray, stats: SampleStatistics | None = None) -> float:
    """A spread of the 1-D finite sample ``x`` that one outlier cannot inflate.

    The interquartile range; if it is zero (more than half the values tied),
    the range between the 1st and 99th percentiles; if that is zero too, the
    full range (0.0 for a constant sample). ``inf`` when even the quartiles
    lie further apart than the floating-point range. ``stats``: the sample's
    :class:`SampleStatistics`, when already computed.
    """
    if x.shape[0] == 0:
        return 0.0
    return _spread(stats if stats is not None else SampleStatistics(x))


def _spread(stats: SampleStatistics) -> float:
    """:func:`robust_spread` from the order statistics of the sample."""
    q01, q25, q75, q99 = stats.percentiles
    iqr, inner = q75 - q25, q99 - q01
    for spread in (iqr, inner):
        if spread > 0 and math.isfinite(spread):
            return spread
    if math.isinf(iqr):
        return iqr
    return stats.maximum - stats.minimum


def outlier_fences(x: np.ndarray, stats: SampleStatistics | None = None) -> tuple[float, float]:
    """Lowest and highest inlier value of the 1-D finite sample ``x``.

    Outliers lie more than ``OUTLIER_FENCE`` robust spreads below the first
    or above the third quartile (40 standard deviations for a Gaussian): only
    gross glitches, so that the long but genuine tails of real signals keep
    shaping the outer levels. The bounds returned are the extreme values
    inside those fences. ``stats``: the sample's :class:`SampleStatistics`,
    when already computed.
    """
    if stats is None:
        stats = SampleStatistics(x)
    _, q25, q75, _ = stats.percentiles
    reach = OUTLIER_FENCE * _spread(stats)
    low, high = q25 - reach, q75 + reach
    if stats.minimum >= low and stats.maximum <= high:  # no outlier
        return stats.minimum, stats.maximum
    inside = x[(x >= low) & (x <= high)]
    return float(inside.min()), float(inside.max())


def rule_of_thumb_bandwidth(x: np.ndarray, rule: str,
                            stats: SampleStatistics | None = None) -> float:
    """Scott's or Silverman's bandwidth for a 1-D sample, as in ``scipy.stats.gaussian_kde``.

    Scott: ``n ** (-1/5) * std``; Silverman: ``(3 n / 4) ** (-1/5) * std``.
    Returns 0.0 for fewer than two distinct values. The standard deviation
    is computed on values centred and scaled first, so that samples of
    order 1e200 do not overflow. ``stats``: the sample's
    :class:`SampleStatistics`, when already computed.
    """
    n = x.shape[0]
    if n > 1:
        sd = _stable_std(x, stats if stats is not None else SampleStatistics(x))
    else:
        sd = 0.0
    if rule == "scott":
        return n ** (-0.2) * sd
    if rule == "silverman":
        return (0.75 * n) ** (-0.2) * sd
    raise ValueError(f"unknown bandwidth rule {rule!r}")


def _stable_std(x: np.ndarray, stats: SampleStatistics) -> float:
    """``np.std(x, ddof=1)`` without overflow for huge values.

    ``x`` is centred on its median and divided by its largest deviation
    from it before numpy's two-pass formula (mean, then the sum of squared
    deviations), spelt out in ufunc calls on one buffer.
    """
    centre = stats.median
    # x - centre rounds monotonically, so its largest magnitude is at an extreme
    scale = max(stats.maximum - centre, centre - stats.minimum)
    if scale == 0 or not math.isfinite(scale):
        return 0.0 if scale == 0 else float(np.std(x, ddof=1))
    n = x.shape[0]
    u = np.subtract(x, centre)
    np.divide(u, scale, out=u)
    np.subtract(u, float(np.add.reduce(u)) / n, out=u)
    np.multiply(u, u, out=u)
    return scale * math.sqrt(float(np.add.reduce(u)) / (n - 1))


@dataclass(frozen=True)
class GridDensity:
    """A kernel density estimate sampled on a regular grid.

    Attributes
    ----------
    grid : ndarray of shape (n_nodes,)
    pdf, cdf : ndarray of shape (n_nodes,)
        Density and cumulative distribution at the grid nodes.
    bandwidth : float
    n_samples : int
    """

    grid: np.ndarray
    pdf: np.ndarray
    cdf: np.ndarray
    bandwidth: float
    n_samples: int

    def cdf_at(self, x) -> np.ndarray:
        """F(x); 0 left of the grid, 1 right of it, also for +-inf.

        Between nodes the CDF follows the integral of the linearly
        interpolated density (rescaled to meet the node values), which is
        exact to third order in the grid spacing.
        """
        return DensityStack([self]).cdf(np.ravel(x))[0].reshape(np.shape(x))

    def pdf_at(self, x) -> np.ndarray:
        """f(x); 0 outside the grid."""
        return np.interp(x, self.grid, self.pdf, left=0.0, right=0.0)

    def quantile(self, p) -> np.ndarray:
        """The smallest x with F(x) >= p (the inverse of :meth:`cdf_at`)."""
        return DensityStack([self]).quantile(np.ravel(p))[0].reshape(np.shape(p))[()]


class DensityStack:
    """Several densities' nodes end to end, to evaluate them all in one vectorised pass.

    ``densities`` may hold ``None`` (a class without finite samples):
    ``members`` lists the positions of the others, and the rows of
    :meth:`cdf` and :meth:`quantile` follow it. ``first``, ``size``,
    ``start``, ``stop`` and ``step`` are columns, one row per member: the
    index of its first node in ``grid``, ``pdf`` and ``cdf``, its number of
    nodes, its first and last node and its spacing.
    """

    def __init__(self, densities):
        self.members = [k for k, d in enumerate(densities) if d is not None]
        fitted = self.densities = [densities[k] for k in self.members]
        if not fitted:
            raise ValueError("a DensityStack needs at least one density")
        if len(fitted) == 1:
            self.grid, self.pdf, self.cdf_nodes = fitted[0].grid, fitted[0].pdf, fitted[0].cdf
        else:
            self.grid = np.concatenate([d.grid for d in fitted])
            self.pdf = np.concatenate([d.pdf for d in fitted])
            self.cdf_nodes = np.concatenate([d.cdf for d in fitted])
        sizes = [d.grid.shape[0] for d in fitted]
        self.size = np.array(sizes)[:, None]
        self.first = np.cumsum([0] + sizes[:-1])[:, None]
        self.start = self.grid[self.first]
        self.stop = self.grid[self.first + self.size - 1]
        self.step = self.grid[self.first + 1] - self.start

    def _shape(self, i):
        """The density at both ends of the cells starting at flat node indices ``i``, and
        their sum."""
        f0, f1 = self.pdf[i], self.pdf[i + 1]
        return f0, f1, f0 + f1

    def cdf(self, x: np.ndarray) -> np.ndarray:
        """:meth:`GridDensity.cdf_at` of each member at the 1-D points ``x``:
        shape (n_members, n)."""
        x = np.asarray(x, dtype=float)
        finite = np.where(np.isfinite(x), x, 0.0)
        # the cell [grid[i], grid[i + 1]] of each point and its position t in [0, 1]
        pos = np.subtract(finite, self.start)
        np.divide(pos, self.step, out=pos)
        i = np.floor(pos, out=pos).astype(np.int64)
        _clamp(i, 0, self.size - 2)
        i += self.first
        t = np.subtract(finite, self.grid[i])
        np.divide(t, self.step, out=t)
        _clamp(t, 0.0, 1.0)
        f0, f1, total = self._shape(i)
        positive = total > 0
        g = (2.0 * f0 * t + (f1 - f0) * t * t) / np.where(positive, total, 1.0)
        g = np.where(positive, g, t)
        c0 = self.cdf_nodes[i]
        out = c0 + (self.cdf_nodes[i + 1] - c0) * g
        return np.where(x <= self.start, 0.0, np.where(x >= self.stop, 1.0, out))

    def quantile(self, p: np.ndarray) -> np.ndarray:
        """:meth:`GridDensity.quantile` of each member at the 1-D probabilities ``p``:
        shape (n_members, n)."""
        p = np.asarray(p, dtype=float)
        # the cell [i, i + 1] holding each p, as flat node indices
        i = np.array([np.searchsorted(d.cdf, p, side="left") for d in self.densities])
        _clamp(i, 1, self.size - 1)
        i += self.first - 1
        cdf = self.cdf_nodes
        c0 = cdf[i]
        span = cdf[i + 1] - c0
        spanned = span > 0
        u = np.where(spanned, (p - c0) / np.where(spanned, span, 1.0), 0.0)
        _clamp(u, 0.0, 1.0)
        f0, f1, total = self._shape(i)
        positive = total > 0
        # solve (f1 - f0) t^2 + 2 f0 t = u (f0 + f1) for t in [0, 1], divided
        # by f0 + f1 so that densities of 1e300 (tiny units) do not overflow
        safe = np.where(positive, total, 1.0)
        a, b = (f1 - f0) / safe, 2.0 * f0 / safe
        root = np.sqrt(np.maximum(b * b + 4.0 * a * u, 0.0))
        denom = b + root
        usable = denom > 0
        t = np.where(positive & usable, 2.0 * u / np.where(usable, denom, 1.0), u)
        g0 = self.grid[i]
        return g0 + _clamp(t, 0.0, 1.0) * (self.grid[i + 1] - g0)


def _clamp(a: np.ndarray, lo, hi) -> np.ndarray:
    """``np.clip(a, lo, hi, out=a)`` for NaN-free ``a``, without np.clip's Python wrapper."""
    np.maximum(a, lo, out=a)
    return np.minimum(a, hi, out=a)


def _grid_for(lo: float, hi: float, h: float) -> np.ndarray:
    """The regular grid of a sample spanning [lo, hi] for bandwidth h (``np.linspace``'s nodes)."""
    # at least a few units in the last place either side, so that a sample
    # with a huge offset (1e17 + values of order 1) still gets distinct nodes
    ulp = math.ulp(max(abs(lo), abs(hi)))
    pad = max(KERNEL_REACH * h, 2.0 * MIN_STEP_ULPS * ulp)
    if h == 0 and hi == lo:  # a single distinct value and no kernel
        pad = max(pad, 0.5)
    start, stop = lo - pad, hi + pad
    width = stop - start
    if not math.isfinite(width):
        raise ValueError(f"values from {lo:.3g} to {hi:.3g} span more than the "
                         "floating-point range; rescale the feature")
    n_nodes = 16.0 * width / h if h > 0 else MAX_GRID
    n_nodes = MAX_GRID if n_nodes >= MAX_GRID else max(math.ceil(n_nodes) + 1, MIN_GRID)
    n_nodes = min(n_nodes, MAX_GRID)
    most = width / (MIN_STEP_ULPS * math.ulp(max(abs(start), abs(stop))))
    if most < n_nodes:
        n_nodes = math.floor(most) + 1
    n_nodes = max(n_nodes, 3)
    step = width / (n_nodes - 1)
    if step == 0:  # subnormal spacing: np.linspace's own path
        return np.linspace(start, stop, n_nodes)
    grid = np.arange(n_nodes, dtype=float)  # np.linspace, spelt out
    grid *= step
    grid += start
    grid[-1] = stop
    return grid


def _linear_binning(x: np.ndarray, grid: np.ndarray) -> np.ndarray:
    n_nodes = len(grid)
    start = grid[0]
    pos = np.subtract(x, start)
    np.divide(pos, grid[1] - start, out=pos)
    # pos >= 0 (the grid starts below x): truncation is the floor, frac is >= 0
    left = np.minimum(pos.astype(np.int64), n_nodes - 2)
    frac = np.minimum(np.subtract(pos, left, out=pos), 1.0, out=pos)
    counts = np.bincount(left, weights=1.0 - frac, minlength=n_nodes)
    left += 1
    counts += np.bincount(left, weights=frac, minlength=n_nodes)
    return counts


def _convolve(signal: np.ndarray, kernel: np.ndarray) -> np.ndarray:
    """Centred ("same") convolution; direct for short kernels, FFT otherwise."""
    if kernel.shape[0] * signal.shape[0] <= 4_000_000:
        if kernel.shape[0] <= signal.shape[0]:  # the middle of the full one, computed alone
            return np.convolve(signal, kernel, mode="same")
        full = np.convolve(signal, kernel, mode="full")
        start = (kernel.shape[0] - 1) // 2
        return full[start:start + signal.shape[0]]
    return fftconvolve(signal, kernel, mode="same")


def fit_grid_density(x: np.ndarray, h: float, *, bounds=None) -> GridDensity:
    """Gaussian KDE of the finite 1-D sample ``x`` with bandwidth ``h`` > 0.

    The grid spans ``x`` and five bandwidths either side: clip outliers
    first (see :func:`outlier_fences`) to keep it short. ``bounds``: the
    smallest and largest value of ``x``, when already known.
    """
    lo, hi = (float(x.min()), float(x.max())) if bounds is None else bounds
    grid = _grid_for(lo, hi, h)
    n_nodes = grid.shape[0]
    step = grid[1] - grid[0]
    counts = _linear_binning(x, grid)
    counts /= x.shape[0]
    reach = max(math.ceil(KERNEL_REACH * h / step), 1)
    offsets = np.arange(-reach, reach + 1) * step
    if h > 0:
        # normalised on the grid: exact for fine grids, still a density when
        # the grid is coarse against h (huge offsets, MAX_GRID reached)
        scaled = offsets / h
        pdf_kernel = np.exp(-0.5 * scaled ** 2)
        pdf_kernel /= np.add.reduce(pdf_kernel) * step
        cdf_kernel = ndtr(scaled)
    else:  # degenerate: the empirical distribution on the grid
        pdf_kernel = (offsets == 0) / step
        cdf_kernel = (offsets >= 0).astype(float)
    pdf = np.maximum(_convolve(counts, pdf_kernel), 0.0)
    # Beyond the kernel's reach the integrated kernel is 1: add the mass of
    # every sample more than `reach` nodes to the left.
    cdf = _convolve(counts, cdf_kernel)
    cdf[reach + 1:] += np.cumsum(counts[:max(n_nodes - reach - 1, 0)])
    cdf = np.maximum.accumulate(_clamp(cdf, 0.0, 1.0))
    cdf[-1] = 1.0
    return GridDensity(grid=grid, pdf=pdf, cdf=cdf, bandwidth=float(h), n_samples=x.shape[0])


def likelihood_cv_bandwidth(x: np.ndarray, *, n_candidates: int = 25,
                            max_points: int = 4000) -> float:
    """Bandwidth maximising the leave-one-out log-likelihood (Bowman & Azzalini).

    Candidates span 0.05 to 3 times Scott's bandwidth on a log scale. Large
    samples are thinned deterministically to ``max_points`` order statistics.
    Samples with many tied values (counts) push the optimum towards the
    smallest candidate, which is the bound.
    """
    x = np.sort(x)
    if x.shape[0] > max_points:
        x = x[np.linspace(0, x.shape[0] - 1, max_points).astype(np.int64)]
    n = x.shape[0]
    scott = rule_of_thumb_bandwidth(x, "scott")
    if n < 3 or scott <= 0:
        return scott
    best_h, best_score = scott, -np.inf
    for h in scott * np.geomspace(0.05, 3.0, n_candidates):
        density = fit_grid_density(x, h)
        at_points = density.pdf_at(x)
        self_weight = 1.0 / (h * np.sqrt(2.0 * np.pi))
        loo = (n * at_points - self_weight) / (n - 1)
        score = np.sum(np.log(np.maximum(loo, 1e-300)))
        if score > best_score:
            best_h, best_score = h, score
    return float(best_h)
