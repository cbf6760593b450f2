"""Signal y_vp, vegetation permeability (Sec. 2.3.5).

Point-wise saliency of the laser returns after Lalonde et al. (2006): the
eigenvalues ``l1 >= l2`` of the covariance of a return's neighbours in the
scan plane. Foliage scatters returns in depth (``l1 ~ l2``); a wall, a trunk
or a person gives an edge (``l1 >> l2``, ``l2`` at the sensor noise). Each
return is classified by maximum likelihood between two Gaussian class models
of the features ``(log10(l2 / l1), log10(sqrt(l2)))``.

Layering: a signal module -- it imports no other module of the package, the
frame loop (:mod:`._frame`) calls it and
:class:`~._transformers.VegetationPermeabilitySignal` wraps it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from ..datasets import HIT_FOLIAGE, HIT_PERSON, HIT_STRUCTURE, HIT_TRUNK

SOLID, PERMEABLE = 0, 1
SOLID_HITS = (HIT_TRUNK, HIT_PERSON, HIT_STRUCTURE)
_TINY = 1e-10  # m^2: floor of l2 so that a perfect line has a finite log


@njit(cache=True, nogil=True)
def _saliency_kernel(x, y, r, valid, step, max_half_window, radius, min_neighbours):
    n = x.shape[0]
    out = np.full((n, 2), np.nan)
    r2 = radius * radius
    for i in range(n):
        if not valid[i]:
            continue
        # beams that can reach within `radius` of return i
        reach = np.arcsin(min(1.0, radius / r[i])) / step
        k = min(max_half_window, int(np.ceil(reach)) + 1)
        c = 0
        sx = sy = sxx = syy = sxy = 0.0
        for j in range(max(0, i - k), min(n, i + k + 1)):
            if not valid[j]:
                continue
            dx = x[j] - x[i]
            dy = y[j] - y[i]
            if dx * dx + dy * dy > r2:
                continue
            c += 1
            sx += dx
            sy += dy
            sxx += dx * dx
            syy += dy * dy
            sxy += dx * dy
        if c < min_neighbours:
            continue
        mx = sx / c
        my = sy / c
        cxx = sxx / c - mx * mx
        cyy = syy / c - my * my
        cxy = sxy / c - mx * my
        half_trace = 0.5 * (cxx + cyy)
        root = np.sqrt(max(half_trace * half_trace - (cxx * cyy - cxy * cxy), 0.0))
        l1 = half_trace + root
        l2 = max(half_trace - root, _TINY)
        if l1 <= _TINY:
            continue
        out[i, 0] = np.log10(l2 / l1)
        out[i, 1] = 0.5 * np.log10(l2)
    return out


def saliency_features(ranges, angles, max_range, *, radius, min_neighbours,
                      max_half_window=60):
    """Per-beam features ``(log10(l2/l1), log10(sqrt(l2)))``; NaN rows for beams
    without a return or with fewer than ``min_neighbours`` neighbours.

    The neighbours of return ``i`` are the returns within ``radius`` metres of
    it (itself included), searched among the beams that can reach that far,
    at most ``max_half_window`` on each side.
    """
    r = np.asarray(ranges, dtype=np.float64)
    angles = np.asarray(angles, dtype=np.float64)
    valid = np.isfinite(r) & (r < max_range) & (r > 0)
    rr = np.where(valid, r, 0.0)
    step = float(np.median(np.abs(np.diff(angles)))) if angles.size > 1 else 1.0
    return _saliency_kernel(rr * np.cos(angles), rr * np.sin(angles), rr, valid,
                            max(step, 1e-6), int(max_half_window), float(radius),
                            int(min_neighbours))


@dataclass(frozen=True)
class PermeabilityModels:
    """Gaussian class-conditional models of the saliency features.

    Attributes
    ----------
    means : ndarray of shape (2, 2)
        Row ``SOLID`` (0) and row ``PERMEABLE`` (1).
    covariances : ndarray of shape (2, 2, 2)
    source : str
        ``"default"`` or ``"labels"`` (fitted from ``scan_labels``).

    Examples
    --------
    >>> import numpy as np
    >>> from skautomata.perception import DEFAULT_MODELS
    >>> edge, leaves = [-3.0, -2.0], [-0.4, -0.8]   # (log10(l2/l1), log10(sqrt(l2)))
    >>> DEFAULT_MODELS.predict(np.array([edge, leaves])).tolist()   # 0 solid, 1 permeable
    [0, 1]
    """

    means: np.ndarray
    covariances: np.ndarray
    source: str = "default"

    def log_likelihood(self, features):
        """Log-density of each feature row under each class, shape (n, 2)."""
        out = np.empty((features.shape[0], 2))
        for k in (SOLID, PERMEABLE):
            diff = features - self.means[k]
            inv = np.linalg.inv(self.covariances[k])
            _, logdet = np.linalg.slogdet(self.covariances[k])
            out[:, k] = -0.5 * (np.einsum("ij,jk,ik->i", diff, inv, diff) + logdet)
        return out

    def predict(self, features):
        """Maximum-likelihood class (0 solid, 1 permeable) of each row."""
        ll = self.log_likelihood(features)
        return (ll[:, PERMEABLE] > ll[:, SOLID]).astype(np.int64)


#: Defaults from the sensor geometry, used without labels. Over a 0.5 m
#: neighbourhood a solid edge is thin (sqrt(l2) ~ 1 cm, the range noise) and
#: elongated (l2/l1 ~ 3e-3); foliage returns scatter in depth about as much as
#: across (l2/l1 ~ 0.3, sqrt(l2) ~ 0.15 m). The solid model is broad in shape
#: so that short, curved or noisy edges stay solid.
DEFAULT_MODELS = PermeabilityModels(
    means=np.array([[-2.5, -1.9], [-0.5, -0.85]]),
    covariances=np.array([np.diag([0.9**2, 0.35**2]), np.diag([0.3**2, 0.18**2])]),
)


def fit_permeability_models(features, labels, *, min_samples=20):
    """Fit the two Gaussian models from features and ``HIT_*`` labels.

    Returns ``None`` when either class has fewer than ``min_samples`` rows.
    """
    ok = ~np.isnan(features).any(axis=1)
    features, labels = features[ok], labels[ok]
    groups = [features[np.isin(labels, SOLID_HITS)], features[labels == HIT_FOLIAGE]]
    if min(len(g) for g in groups) < min_samples:
        return None
    means = np.array([g.mean(axis=0) for g in groups])
    covs = np.array([np.cov(g.T) + 1e-6 * np.eye(2) for g in groups])
    return PermeabilityModels(means, covs, "labels")


def permeability(features, models, *, summary):
    """Share (or number) of classified returns that are permeable; NaN share
    when no return can be classified."""
    ok = ~np.isnan(features).any(axis=1)
    n = int(ok.sum())
    n_perm = int(models.predict(features[ok]).sum()) if n else 0
    if summary == "count":
        return float(n_perm)
    return n_perm / n if n else np.nan
