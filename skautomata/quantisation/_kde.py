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


def robust_spread(x: np.ndarray) -> float:
    """A spread of the 1-D finite sample ``x`` that one outlier cannot inflate.

    The interquartile range; if it is zero (more than half the values tied),
    the range between the 1st and 99th percentiles; if that is zero too, the
    full range (0.0 for a constant sample). ``inf`` when even the quartiles
    lie further apart than the floating-point range.
    """
    if x.shape[0] == 0:
        return 0.0
    return _spread(x, np.percentile(x, [1, 25, 75, 99]))


def _spread(x: np.ndarray, quantiles) -> float:
    """:func:`robust_spread` from the 1st, 25th, 75th and 99th percentiles of ``x``."""
    q01, q25, q75, q99 = quantiles
    with np.errstate(over="ignore"):
        iqr, inner = q75 - q25, q99 - q01
    for spread in (iqr, inner):
        if spread > 0 and np.isfinite(spread):
            return float(spread)
    if np.isinf(iqr):
        return float(iqr)
    with np.errstate(over="ignore"):
        return float(np.max(x) - np.min(x))


def outlier_fences(x: np.ndarray) -> tuple[float, float]:
    """Lowest and highest inlier value of the 1-D finite sample ``x``.

    Outliers lie more than ``OUTLIER_FENCE`` robust spreads below the first
    or above the third quartile (40 standard deviations for a Gaussian): only
    gross glitches, so that the long but genuine tails of real signals keep
    shaping the outer levels. The bounds returned are the extreme values
    inside those fences.
    """
    quantiles = np.percentile(x, [1, 25, 75, 99])  # one call for the quartiles and the spread
    q25, q75 = quantiles[1], quantiles[2]
    reach = OUTLIER_FENCE * _spread(x, quantiles)
    inside = x[(x >= q25 - reach) & (x <= q75 + reach)]
    return float(inside.min()), float(inside.max())


def rule_of_thumb_bandwidth(x: np.ndarray, rule: str) -> float:
    """Scott's or Silverman's bandwidth for a 1-D sample, as in ``scipy.stats.gaussian_kde``.

    Scott: ``n ** (-1/5) * std``; Silverman: ``(3 n / 4) ** (-1/5) * std``.
    Returns 0.0 for fewer than two distinct values. The standard deviation
    is computed on values centred and scaled first, so that samples of
    order 1e200 do not overflow.
    """
    n = x.shape[0]
    sd = _stable_std(x) if n > 1 else 0.0
    if rule == "scott":
        return n ** (-0.2) * sd
    if rule == "silverman":
        return (0.75 * n) ** (-0.2) * sd
    raise ValueError(f"unknown bandwidth rule {rule!r}")


def _stable_std(x: np.ndarray) -> float:
    """``np.std(x, ddof=1)`` without overflow for huge values."""
    centre = float(np.median(x))
    scale = float(np.max(np.abs(x - centre)))
    if scale == 0 or not np.isfinite(scale):
        return 0.0 if scale == 0 else float(np.std(x, ddof=1))
    return scale * float(np.std((x - centre) / scale, ddof=1))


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

    def _cell(self, x):
        """Cell index i (x in [grid[i], grid[i+1]]) and position t in [0, 1]."""
        grid = self.grid
        step = grid[1] - grid[0]
        i = np.clip(np.floor((x - grid[0]) / step).astype(np.int64), 0, len(grid) - 2)
        return i, np.clip((x - grid[i]) / step, 0.0, 1.0)

    def _shape(self, i):
        f0, f1 = self.pdf[i], self.pdf[i + 1]
        return f0, f1, f0 + f1

    def cdf_at(self, x) -> np.ndarray:
        """F(x); 0 left of the grid, 1 right of it, also for +-inf.

        Between nodes the CDF follows the integral of the linearly
        interpolated density (rescaled to meet the node values), which is
        exact to third order in the grid spacing.
        """
        x = np.asarray(x, dtype=float)
        finite = np.where(np.isfinite(x), x, 0.0)
        i, t = self._cell(finite)
        f0, f1, total = self._shape(i)
        safe = np.where(total > 0, total, 1.0)
        g = np.where(total > 0, (2.0 * f0 * t + (f1 - f0) * t * t) / safe, t)
        out = self.cdf[i] + (self.cdf[i + 1] - self.cdf[i]) * g
        out = np.where(x <= self.grid[0], 0.0, np.where(x >= self.grid[-1], 1.0, out))
        return out

    def pdf_at(self, x) -> np.ndarray:
        """f(x); 0 outside the grid."""
        return np.interp(x, self.grid, self.pdf, left=0.0, right=0.0)

    def quantile(self, p) -> np.ndarray:
        """The smallest x with F(x) >= p (the inverse of :meth:`cdf_at`)."""
        p = np.asarray(p, dtype=float)
        cdf, grid = self.cdf, self.grid
        i = np.clip(np.searchsorted(cdf, p, side="left"), 1, len(cdf) - 1) - 1
        span = cdf[i + 1] - cdf[i]
        u = np.clip(np.where(span > 0, (p - cdf[i]) / np.where(span > 0, span, 1.0), 0.0), 0, 1)
        f0, f1, total = self._shape(i)
        # solve (f1 - f0) t^2 + 2 f0 t = u (f0 + f1) for t in [0, 1], divided
        # by f0 + f1 so that densities of 1e300 (tiny units) do not overflow
        safe = np.where(total > 0, total, 1.0)
        a, b, c = (f1 - f0) / safe, 2.0 * f0 / safe, u
        root = np.sqrt(np.maximum(b * b + 4.0 * a * c, 0.0))
        denom = b + root
        t = np.where((total > 0) & (denom > 0), 2.0 * c / np.where(denom > 0, denom, 1.0), u)
        return grid[i] + np.clip(t, 0.0, 1.0) * (grid[i + 1] - grid[i])


def _grid_for(x: np.ndarray, h: float):
    lo, hi = float(x.min()), float(x.max())
    # at least a few units in the last place either side, so that a sample
    # with a huge offset (1e17 + values of order 1) still gets distinct nodes
    ulp = float(np.spacing(max(abs(lo), abs(hi))))
    pad = max(KERNEL_REACH * h, 2.0 * MIN_STEP_ULPS * ulp)
    if h == 0 and hi == lo:  # a single distinct value and no kernel
        pad = max(pad, 0.5)
    lo, hi = lo - pad, hi + pad
    width = hi - lo
    if not np.isfinite(width):
        raise ValueError(f"values from {x.min():.3g} to {x.max():.3g} span more than the "
                         "floating-point range; rescale the feature")
    n_nodes = np.clip(np.ceil(16.0 * width / h) + 1 if h > 0 else MAX_GRID, MIN_GRID, MAX_GRID)
    min_step = MIN_STEP_ULPS * float(np.spacing(max(abs(lo), abs(hi))))
    n_nodes = max(min(n_nodes, np.floor(width / min_step) + 1), 3)
    return np.linspace(lo, hi, int(n_nodes))


def _linear_binning(x: np.ndarray, grid: np.ndarray) -> np.ndarray:
    step = grid[1] - grid[0]
    pos = (x - grid[0]) / step
    left = np.clip(np.floor(pos).astype(np.int64), 0, len(grid) - 2)
    frac = np.clip(pos - left, 0.0, 1.0)
    counts = np.bincount(left, weights=1.0 - frac, minlength=len(grid))
    counts += np.bincount(left + 1, weights=frac, minlength=len(grid))
    return counts


def _convolve(signal: np.ndarray, kernel: np.ndarray) -> np.ndarray:
    """Centred ("same") convolution; direct for short kernels, FFT otherwise."""
    if kernel.shape[0] * signal.shape[0] <= 4_000_000:
        full = np.convolve(signal, kernel, mode="full")
        start = (kernel.shape[0] - 1) // 2
        return full[start:start + signal.shape[0]]
    return fftconvolve(signal, kernel, mode="same")


def fit_grid_density(x: np.ndarray, h: float) -> GridDensity:
    """Gaussian KDE of the finite 1-D sample ``x`` with bandwidth ``h`` > 0.

    The grid spans ``x`` and five bandwidths either side: clip outliers
    first (see :func:`outlier_fences`) to keep it short.
    """
    grid = _grid_for(x, h)
    step = grid[1] - grid[0]
    counts = _linear_binning(x, grid) / x.shape[0]
    reach = max(int(np.ceil(KERNEL_REACH * h / step)), 1)
    offsets = np.arange(-reach, reach + 1) * step
    if h > 0:
        # normalised on the grid: exact for fine grids, still a density when
        # the grid is coarse against h (huge offsets, MAX_GRID reached)
        pdf_kernel = np.exp(-0.5 * (offsets / h) ** 2)
        pdf_kernel /= pdf_kernel.sum() * step
        cdf_kernel = ndtr(offsets / h)
    else:  # degenerate: the empirical distribution on the grid
        pdf_kernel = (offsets == 0) / step
        cdf_kernel = (offsets >= 0).astype(float)
    pdf = np.maximum(_convolve(counts, pdf_kernel), 0.0)
    # Beyond the kernel's reach the integrated kernel is 1: add the mass of
    # every sample more than `reach` nodes to the left.
    below = np.concatenate([np.zeros(reach + 1), np.cumsum(counts)[:-reach - 1]])
    cdf = _convolve(counts, cdf_kernel) + below
    cdf = np.maximum.accumulate(np.clip(cdf, 0.0, 1.0))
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
