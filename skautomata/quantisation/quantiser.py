"""The optimised quantiser of Sec. 3.3 as a scikit-learn transformer."""

from __future__ import annotations

import math
from numbers import Integral, Real

import numpy as np
import pandas as pd
from sklearn.base import BaseEstimator, TransformerMixin
from sklearn.utils import check_random_state
from sklearn.utils.validation import check_is_fitted

from .._atomic import keeps_previous_fit
from .._labels import (
           check_class_labels,
           check_label_types,
           check_unlabelled_marker,
           unlabelled_labels,
           warn_one_class,
)
from .._sklearn_compat import (Interval, StrOptions, check_feature_names_in, fit_context,
                              validate_data)
from ._kde import (BANDWIDTH_RULES, SampleStatistics, fit_grid_density,
                   likelihood_cv_bandwidth, order_values, outlier_fences, robust_spread,
                   rule_of_thumb_bandwidth)
from ._kde_kernels import class_densities
from ._level_kernels import feature_levels
from ._levels import merge_uninformative, posteriors

DEFAULT_PROBABILITIES = np.round(np.arange(1, 10) / 10.0, 10)


class OptimisedQuantiser(TransformerMixin, BaseEstimator):
    """Supervised quantiser placing cut points where class CDFs cross a probability grid.

    Per feature column and per class z, a Gaussian kernel density estimate of
    x | z is fitted (Eq. 4-5). For every probability p_j of the grid and
    every class the x with F_z(x) = p_j is a cut point; sorted, they give
    the initial levels (-inf, x_1], (x_1, x_2], ..., (x_last, inf) of Eq. 12.
    Each level has the posterior P(z | level) of Eq. 10 from CDF differences
    and class priors. Adjacent levels are then merged left to right while
    the current level's dominant class also dominates the next one (Eq. 13),
    re-evaluating the merged level each time.

    Missing readings (NaN) get a level of their own, numbered
    ``n_levels_[j]`` (one past the last interval level); +-inf fall in the
    outer levels.

    Outliers (a glitch of 1e6 among readings of order 1) do not widen the
    kernels: a class's values more than 30 interquartile ranges outside its
    quartiles are left out of its bandwidth and clipped onto its extreme
    inlier for its density, so they count in the outer levels (which
    extend to +-inf) without stretching the grid. Features of any magnitude
    representable in float64 work (values of 1e200, offsets of 1e15); a
    feature whose finite values span more than the float range (1e308 to
    -1e308) is a ``ValueError`` naming the feature.

    Parameters
    ----------
    probabilities : array-like of float in (0, 1), default=None
        The probability grid p_j. ``None`` means 0.1, 0.2, ..., 0.9 as in
        the paper's Fig. 10.
    bandwidth : {"scott", "silverman", "cv"} or float, default="scott"
        Kernel bandwidth per class: a rule of thumb, likelihood
        cross-validation ("cv", Bowman & Azzalini's "maximise
        reconstruction"), or a fixed bandwidth in the units of the feature,
        used exactly as given. A rule giving zero (a class with one distinct
        value) is raised to 1e-3 of the feature's interquartile range.
    class_prior : "balanced", array-like of shape (n_classes,) or None, default=None
        P(z) in Eq. 10. ``None``: class frequencies of the training data;
        ``"balanced"``: uniform.
    merge : bool, default=True
        Apply the merging of Eq. 13. ``False`` keeps the initial levels.
    min_confidence : float in [0, 1] or None, default=None
        After Eq. 13, merge any level whose largest posterior is below this
        value into its confining neighbour (the one with more mass).
    encode : {"ordinal", "onehot", "posterior"}, default="ordinal"
        ``"ordinal"``: integer level per feature (for the automaton).
        ``"onehot"``: one 0/1 column per level, NaN level included.
        ``"posterior"``: P(z | level) of each class per feature, so the
        quantiser can feed any scikit-learn classifier.
    subsample : int or None, default=None
        Largest number of rows the densities are fitted on (as in
        scikit-learn's ``KBinsDiscretizer``): above it, a random subsample
        in which every class keeps its share of the rows, and at least
        ``min(its rows, 2000)``; the class priors still come from all rows.
        ``None`` (the default): every row. A subsample is a different
        estimate, not an approximation of the same one: the rule-of-thumb
        bandwidths shrink with the number of rows. On the orchard table
        tiled to 1.37 M rows, 200,000 rows fitted 3x faster, but moved cut
        points by up to 0.7 of a neighbouring level's width and, in two of
        three draws, merged one level more in one signal (85 to 98 % of the
        rows kept their level).
    random_state : int, RandomState instance or None, default=None
        The subsample's draw (only used above ``subsample`` rows).
    unlabelled : label or None, default=None
        The value of y that marks an unlabelled row (``-1``, as in
        :mod:`sklearn.semi_supervised`, or a string such as ``"?"``): those
        rows are left out of the densities, so the levels are placed on
        the labelled rows only. ``None``: every value of y is a class.
        Labelled rows of a single class are fitted with a warning (there is
        no other class for the levels to separate it from); labels mixing
        strings and numbers are a ValueError ("Mix of label input types").

    Attributes
    ----------
    classes_ : ndarray of shape (n_classes,)
    class_prior_ : ndarray of shape (n_classes,)
    bandwidths_ : ndarray of shape (n_features, n_classes)
        NaN where a class has no finite value in a feature.
    densities_ : list of list of GridDensity or None
        ``densities_[j][z]``: the KDE of feature j in class z, for plots.
    initial_bin_edges_ : ndarray of object, shape (n_features,)
        Per feature, ``[-inf, x_1, ..., x_last, inf]`` before merging (Fig. 10).
    bin_edges_ : ndarray of object, shape (n_features,)
        Per feature, the edges of the final levels (Fig. 11); level ``l``
        is the interval ``(bin_edges_[j][l], bin_edges_[j][l + 1]]``.
    n_levels_ : ndarray of int, shape (n_features,)
        Number of interval levels per feature (the NaN level not counted).
    initial_level_posteriors_ : list of ndarray
        Per feature, P(z | level) of the initial levels.
    level_posteriors_ : list of ndarray of shape (n_levels_[j] + 1, n_classes)
        Per feature, P(z | level); the last row is the NaN level (from the
        classes' share of NaN in training, the prior when there was none).
    level_classes_ : list of ndarray of shape (n_levels_[j] + 1,)
        Dominant class of each level, NaN level last.
    level_centres_ : list of ndarray of shape (n_levels_[j],)
        Median training value in each level, used by ``inverse_transform``.
    n_features_in_ : int
    feature_names_in_ : ndarray of str
        Defined when ``X`` has string column names.

    See Also
    --------
    skautomata.automaton.StochasticAutomatonClassifier : consumes the levels.
    sklearn.preprocessing.KBinsDiscretizer : the unsupervised counterpart.

    Examples
    --------
    >>> from skautomata import OptimisedQuantiser
    >>> from skautomata.datasets import make_quantisation_demo
    >>> X, y = make_quantisation_demo(1000, random_state=0)
    >>> q = OptimisedQuantiser().fit(X, y)
    >>> [len(e) - 1 for e in q.initial_bin_edges_]   # 3 classes x 9 probabilities + 1
    [28, 28]
    >>> bool((q.n_levels_ < 28).all())
    True
    >>> q.transform(X[:3]).shape
    (3, 2)
    """

    _parameter_constraints: dict = {
        "probabilities": ["array-like", None],
        "bandwidth": [StrOptions(set(BANDWIDTH_RULES)), Interval(Real, 0, None, closed="neither")],
        "class_prior": [StrOptions({"balanced"}), "array-like", None],
        "merge": ["boolean"],
        "min_confidence": [Interval(Real, 0, 1, closed="both"), None],
        "encode": [StrOptions({"ordinal", "onehot", "posterior"})],
        "subsample": [Interval(Integral, 1, None, closed="left"), None],
        "random_state": ["random_state"],
        "unlabelled": "no_validation",
    }

    def __init__(self, probabilities=None, *, bandwidth="scott", class_prior=None,
                 merge=True, min_confidence=None, encode="ordinal", subsample=None,
                 random_state=None, unlabelled=None):
        self.probabilities = probabilities
        self.bandwidth = bandwidth
        self.class_prior = class_prior
        self.merge = merge
        self.min_confidence = min_confidence
        self.encode = encode
        self.subsample = subsample
        self.random_state = random_state
        self.unlabelled = unlabelled

    # ------------------------------------------------------------------ fit
    def _probability_grid(self) -> np.ndarray:
        if self.probabilities is None:
            return DEFAULT_PROBABILITIES
        p = np.asarray(self.probabilities, dtype=float)
        if p.ndim != 1 or p.size == 0 or not np.all((p > 0) & (p < 1)):
            raise ValueError("probabilities must be a non-empty 1-D array of values "
                             f"strictly between 0 and 1, got {self.probabilities!r}")
        return np.unique(p)

    def _resolve_prior(self, counts: np.ndarray) -> np.ndarray:
        n_classes = counts.shape[0]
        if self.class_prior is None:
            return counts / counts.sum()
        if isinstance(self.class_prior, str):  # "balanced"
            return np.full(n_classes, 1.0 / n_classes)
        prior = np.asarray(self.class_prior, dtype=float)
        if prior.shape != (n_classes,) or not np.all(np.isfinite(prior)) or np.any(prior < 0) \
                or prior.sum() <= 0:
            raise ValueError(f"class_prior must hold {n_classes} finite non-negative numbers, "
                             f"not all zero (one per class in classes_), got {self.class_prior!r}")
        return prior / prior.sum()

    def _class_bandwidth(self, x: np.ndarray, feature_scale: float,
                         stats: SampleStatistics | None = None) -> float:
        """Bandwidth of one class from its inlier values ``x``.

        ``feature_scale`` is the robust spread of the whole feature: a rule
        giving (nearly) zero is raised to 1e-3 of it, so that a class with one
        distinct value gets a narrow kernel rather than a zero-width one. An
        explicit bandwidth is used as given. ``stats``: the order statistics
        of ``x``, when already computed.
        """
        if not isinstance(self.bandwidth, str):
            return float(self.bandwidth)
        h = (likelihood_cv_bandwidth(x) if self.bandwidth == "cv"
             else rule_of_thumb_bandwidth(x, self.bandwidth, stats))
        floor = 1e-3 * feature_scale if feature_scale > 0 else 1e-3 * max(1.0, abs(float(x[0])))
        return max(h, floor)

    def _class_density(self, x: np.ndarray, feature_scale: float, feature: int):
        """Bandwidth and KDE of one class's finite values, robust to outliers."""
        stats = SampleStatistics(x)
        lo, hi = outlier_fences(x, stats)
        if lo == stats.minimum and hi == stats.maximum:  # no outlier: nothing to clip
            h = self._class_bandwidth(x, feature_scale, stats)
        else:
            h = self._class_bandwidth(x[(x >= lo) & (x <= hi)], feature_scale)
            x = np.minimum(np.maximum(x, lo), hi)
        try:
            return h, fit_grid_density(x, h, bounds=(lo, hi))
        except ValueError as exc:
            raise ValueError(f"feature {feature}: {exc}") from None

    @keeps_previous_fit
    @fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y):
        """Fit per-class densities and place the levels of every feature.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)
            Continuous signals; NaN allowed (own level), +-inf allowed.
        y : array-like of shape (n_samples,)
            Class (state) labels, integers or strings; rows equal to
            ``unlabelled`` are left out.

        Returns
        -------
        self : OptimisedQuantiser
        """
        self._fit(X, y)
        return self

    @keeps_previous_fit
    @fit_context(prefer_skip_nested_validation=True)
    def fit_transform(self, X, y=None, **fit_params):
        """Fit to ``X`` and ``y``, then transform ``X``: ``fit(X, y).transform(X)``.

        ``X`` is validated once instead of twice.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)
        y : array-like of shape (n_samples,)
            Class (state) labels, as in :meth:`fit`.
        **fit_params : dict
            Not accepted (:meth:`fit` takes none); given for the signature
            of ``TransformerMixin.fit_transform``.

        Returns
        -------
        Xt : ndarray
            As :meth:`transform`.
        """
        if fit_params:
            return super().fit_transform(X, y, **fit_params)
        return self._encode(self._fit(X, y))

    def _fit(self, X, y) -> np.ndarray:
        """:meth:`fit`; returns ``X`` validated (every row, for :meth:`fit_transform`)."""
        check_label_types(y, self.unlabelled)
        X, y = validate_data(self, X, y, dtype=np.float64, ensure_all_finite=False)
        X_validated = X
        check_unlabelled_marker(y, self.unlabelled)
        labelled = ~unlabelled_labels(y, self.unlabelled)
        if not labelled.all():  # the levels are placed on labelled rows only
            if not labelled.any():
                raise ValueError(f"every row of y is unlabelled ({self.unlabelled!r}): the "
                                 "levels need labelled rows")
            X, y = X[labelled], y[labelled]
        check_class_labels(y)
        probabilities = self._probability_grid()
        self.classes_, y_code = np.unique(y, return_inverse=True)
        warn_one_class(self.classes_, "y holds" if labelled.all() else
                       "the labelled rows of y hold", "there is no other class for the levels "
                       "to separate it from (every posterior is 1)")
        n_classes = len(self.classes_)
        class_counts = np.bincount(y_code, minlength=n_classes).astype(float)
        self.class_prior_ = self._resolve_prior(class_counts)
        prior = self.class_prior_
        rows = self._subsample_rows(y_code, class_counts)
        if rows is not None:
            X, y_code = X[rows], y_code[rows]
            class_counts = np.bincount(y_code, minlength=n_classes).astype(float)

        n_features = X.shape[1]
        self.bandwidths_ = np.full((n_features, n_classes), np.nan)
        self.densities_ = []
        initial_edges, edges, initial_post, level_post = [], [], [], []
        level_classes, centres = [], []
        # rows grouped by class, in their order within a class
        by_class = np.argsort(y_code, kind="stable")
        class_ends = np.cumsum(class_counts.astype(np.int64)).tolist()
        class_starts = [0] + class_ends[:-1]  # strictly increasing: every class has rows
        bounds = np.array(class_starts, dtype=np.int64), np.array(class_ends, dtype=np.int64)
        for j in range(n_features):
            column = X[by_class, j]
            finite = np.isfinite(column)
            n_finite = np.add.reduceat(finite, class_starts, dtype=np.int64).tolist()
            n_nan = np.add.reduceat(np.isnan(column), class_starts, dtype=np.int64).tolist()
            all_finite = sum(n_finite) == column.shape[0]
            values = column if all_finite else column[finite]
            stats = SampleStatistics(values) if values.shape[0] else None
            scale = robust_spread(values, stats)
            if not math.isfinite(scale):
                raise ValueError(f"feature {j}: the quartiles of its finite values lie further "
                                 "apart than the floating-point range; rescale the feature")
            finite_share = np.array(n_finite) / class_counts
            nan_share = np.array(n_nan) / class_counts
            # in two compiled passes when they cover the classes, else class by class
            compiled = class_densities(column, *bounds, self.bandwidth, scale)
            if compiled is not None:
                self.bandwidths_[j], densities = compiled
            else:
                densities = []
                for z in range(n_classes):
                    start, end = class_starts[z], class_ends[z]
                    x_z = column[start:end]
                    if n_finite[z] < end - start:
                        x_z = x_z[finite[start:end]]
                    if n_finite[z] == 0:
                        densities.append(None)
                        continue
                    h, density = self._class_density(x_z, scale, j)
                    self.bandwidths_[j, z] = h
                    densities.append(density)
            self.densities_.append(densities)

            cuts, mass, first_post, merged_cuts, merged_mass = feature_levels(
                *_stacked(densities), probabilities, finite_share, prior,
                self.merge and self.min_confidence is None)
            initial_edges.append(np.concatenate([[-np.inf], cuts, [np.inf]]))
            initial_post.append(first_post)
            if self.min_confidence is not None:
                cuts, mass = merge_uninformative(cuts, mass, prior, self.min_confidence)
            else:
                cuts, mass = merged_cuts, merged_mass
            post = np.vstack([posteriors(mass, prior), posteriors(nan_share[None, :], prior)])
            edges.append(np.concatenate([[-np.inf], cuts, [np.inf]]))
            level_post.append(post)
            level_classes.append(self.classes_[np.argmax(post, axis=1)])
            centres.append(_level_centres(values, cuts, None if stats is None else stats.ordered))

        self.initial_bin_edges_ = _object_array(initial_edges)
        self.bin_edges_ = _object_array(edges)
        self.n_levels_ = np.array([len(e) - 1 for e in edges], dtype=np.int64)
        self.initial_level_posteriors_ = initial_post
        self.level_posteriors_ = level_post
        self.level_classes_ = level_classes
        self.level_centres_ = centres
        return X_validated

    def _subsample_rows(self, y_code, class_counts):
        """Sorted rows of a class-stratified subsample, or None to use every row."""
        n = len(y_code)
        if self.subsample is None or n <= self.subsample:
            return None
        rng = check_random_state(self.random_state)
        keep = np.minimum(class_counts, np.maximum(np.ceil(self.subsample * class_counts / n),
                                                   2000)).astype(np.int64)
        rows = [rng.choice(np.flatnonzero(y_code == z), keep[z], replace=False)
                for z in range(len(class_counts)) if keep[z] > 0]
        return np.sort(np.concatenate(rows))

    # ------------------------------------------------------------ transform
    def _levels(self, X: np.ndarray) -> np.ndarray:
        levels = np.empty(X.shape, dtype=np.int64)
        for j in range(X.shape[1]):
            column = X[:, j]
            levels[:, j] = np.searchsorted(self.bin_edges_[j][1:-1], column, side="left")
            levels[np.isnan(column), j] = self.n_levels_[j]
        return levels

    def transform(self, X):
        """Map each value to its level, or to its encoding.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)

        Returns
        -------
        Xt : ndarray
            ``"ordinal"``: int64 levels of shape (n_samples, n_features);
            ``"onehot"``: float 0/1 of shape (n_samples, sum(``n_levels_`` + 1));
            ``"posterior"``: float of shape (n_samples, n_features * n_classes).
        """
        check_is_fitted(self)
        X = validate_data(self, X, reset=False, dtype=np.float64, ensure_all_finite=False)
        return self._encode(X)

    def _encode(self, X: np.ndarray) -> np.ndarray:
        """:meth:`transform` of the validated ``X``."""
        levels = self._levels(X)
        if self.encode == "ordinal":
            return levels
        if self.encode == "onehot":
            blocks = [np.eye(n + 1)[levels[:, j]] for j, n in enumerate(self.n_levels_)]
        else:
            blocks = [self.level_posteriors_[j][levels[:, j]] for j in range(X.shape[1])]
        return np.hstack(blocks)

    def inverse_transform(self, X):
        """Representative value of each level: the median training value inside it.

        Parameters
        ----------
        X : array-like
            Output of ``transform`` with ``encode="ordinal"`` or ``"onehot"``.
            The NaN level maps back to NaN. ``"posterior"`` encoding is not
            invertible (several levels can share a posterior row).

        Returns
        -------
        X_original : ndarray of shape (n_samples, n_features)
        """
        check_is_fitted(self)
        if self.encode == "posterior":
            raise ValueError("inverse_transform is not defined for encode='posterior': "
                             "levels with equal posteriors cannot be told apart")
        X = np.asarray(X)
        if self.encode == "onehot":
            widths = self.n_levels_ + 1
            if X.ndim != 2 or X.shape[1] != widths.sum():
                raise ValueError(f"expected {widths.sum()} one-hot columns, got shape {X.shape}")
            bounds = np.concatenate([[0], np.cumsum(widths)])
            X = np.column_stack([np.argmax(X[:, bounds[j]:bounds[j + 1]], axis=1)
                                 for j in range(len(widths))])
        if X.ndim != 2 or X.shape[1] != self.n_features_in_:
            raise ValueError(f"expected {self.n_features_in_} columns of levels, "
                             f"got shape {X.shape}")
        out = np.empty(X.shape, dtype=float)
        for j in range(self.n_features_in_):
            lev = X[:, j].astype(np.int64)
            if np.any((lev < 0) | (lev > self.n_levels_[j])) or np.any(lev != X[:, j]):
                raise ValueError(f"feature {j}: levels must be integers in "
                                 f"[0, {self.n_levels_[j]}]")
            table = np.append(self.level_centres_[j], np.nan)
            out[:, j] = table[lev]
        return out

    def get_feature_names_out(self, input_features=None):
        """Output feature names.

        ``"ordinal"``: the input names; ``"onehot"``: ``name_level{l}`` and
        ``name_nan``; ``"posterior"``: ``name_P(class)``.
        """
        check_is_fitted(self)
        names = check_feature_names_in(self, input_features)
        if self.encode == "ordinal":
            return np.asarray(names, dtype=object)
        out = []
        for j, name in enumerate(names):
            if self.encode == "onehot":
                out += [f"{name}_level{lev}" for lev in range(self.n_levels_[j])] + [f"{name}_nan"]
            else:
                out += [f"{name}_P({c})" for c in self.classes_]
        return np.asarray(out, dtype=object)

    def binning_table(self, feature=0) -> pd.DataFrame:
        """A readable table of one feature's levels.

        Parameters
        ----------
        feature : int or str
            Column index, or name when fitted on a DataFrame.

        Returns
        -------
        DataFrame
            One row per level (NaN level last): ``low``, ``high`` (the level is
            ``(low, high]``), ``centre``, ``P(class)`` for every class and the
            ``dominant`` class.
        """
        check_is_fitted(self)
        j = self._feature_index(feature)
        edges = self.bin_edges_[j]
        n = self.n_levels_[j]
        table = pd.DataFrame({
            "level": list(range(n)) + ["nan"],
            "low": np.append(edges[:-1], np.nan),
            "high": np.append(edges[1:], np.nan),
            "centre": np.append(self.level_centres_[j], np.nan),
        })
        for z, c in enumerate(self.classes_):
            table[f"P({c})"] = self.level_posteriors_[j][:, z]
        table["dominant"] = self.level_classes_[j]
        return table.set_index("level")

    def _feature_index(self, feature) -> int:
        if isinstance(feature, str):
            names = list(getattr(self, "feature_names_in_", []))
            if feature not in names:
                raise ValueError(f"unknown feature {feature!r}; known: {names}")
            return names.index(feature)
        j = int(feature)
        if not 0 <= j < self.n_features_in_:
            raise ValueError(f"feature index {feature} out of range [0, {self.n_features_in_})")
        return j

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.target_tags.required = True
        tags.input_tags.allow_nan = True
        tags.transformer_tags.preserves_dtype = []
        return tags


def _level_centres(values: np.ndarray, cuts: np.ndarray, ordered=None) -> np.ndarray:
    """Median of the finite ``values`` in each level ``(cuts[l - 1], cuts[l]]``.

    The levels are intervals, so level l holds the order statistics between
    the counts of values at or below ``cuts[l - 1]`` and ``cuts[l]``: its
    median is read off ``ordered`` (``values`` sorted) or off one partition
    of ``values``. A level without values gets the middle of its finite
    edges (0.0 when it has none).
    """
    n = values.shape[0]
    if ordered is not None:
        inner = np.searchsorted(ordered, cuts, side="right")
    else:  # the counts from the level of each value
        level = np.searchsorted(cuts, values, side="left")
        inner = np.cumsum(np.bincount(level, minlength=len(cuts) + 1))[:-1]
    bounds = [0] + inner.tolist() + [n]
    ranks = []
    for lo, hi in zip(bounds[:-1], bounds[1:]):
        if hi > lo:
            ranks += [lo + (hi - lo - 1) // 2, lo + (hi - lo) // 2]
    if ordered is not None:
        middle = ordered[ranks].tolist()
    elif ranks:
        middle = order_values(values, ranks)[0]
    cut_list = cuts.tolist()
    out, k = [], 0
    for lev, (lo, hi) in enumerate(zip(bounds[:-1], bounds[1:])):
        if hi > lo:  # np.median: the mean of the middle two when the count is even
            a, b = middle[k], middle[k + 1]
            out.append(a if (hi - lo) % 2 else (a + b) / 2)
            k += 2
            continue
        # no training value here: the middle, or the one finite edge (np.nanmean)
        edges = [c for c in cut_list[max(lev - 1, 0):lev + 1] if math.isfinite(c)]
        out.append(0.0 if not edges else edges[0] if len(edges) == 1 else sum(edges) / 2)
    return np.array(out, dtype=float)


def _stacked(densities):
    """The nodes of the fitted ``densities`` end to end: grid, pdf, cdf, each one's first
    node and number of nodes, and its position in ``densities`` (``None`` for a class without
    finite values)."""
    fitted = [d for d in densities if d is not None]
    members = np.array([z for z, d in enumerate(densities) if d is not None], dtype=np.int64)
    size = np.array([d.grid.shape[0] for d in fitted], dtype=np.int64)
    first = np.cumsum(size) - size
    if not fitted:
        return np.empty(0), np.empty(0), np.empty(0), first, size, members
    return (np.concatenate([d.grid for d in fitted]), np.concatenate([d.pdf for d in fitted]),
            np.concatenate([d.cdf for d in fitted]), first, size, members)


def _object_array(arrays) -> np.ndarray:
    out = np.empty(len(arrays), dtype=object)
    out[:] = arrays
    return out
