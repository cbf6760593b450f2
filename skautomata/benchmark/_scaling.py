"""Timing study of the paper's Fig. 15: more features, more samples.

Runs serially in the calling process (parallel runs would distort times).
"""

from __future__ import annotations

import sys
import time

import numpy as np
import pandas as pd
import sklearn
from sklearn.base import clone
from threadpoolctl import threadpool_limits

from ._methods import Method
from ._runner import _warm_up


def replicate_features(X, n_features):
    """Widen ``X`` to ``n_features`` columns by repeating its columns cyclically.

    The paper (Fig. 15) replicated its five signals two and three times to
    get 10 and 15 features.

    Parameters
    ----------
    X : ndarray of shape (n_samples, n_signals)
        Signals.
    n_features : int
        Columns wanted (``< n_signals`` keeps the first ones).

    Returns
    -------
    X_wide : ndarray of shape (n_samples, n_features)

    Examples
    --------
    >>> import numpy as np
    >>> from skautomata.benchmark import replicate_features
    >>> replicate_features(np.array([[1.0, 2.0]]), 5).tolist()
    [[1.0, 2.0, 1.0, 2.0, 1.0]]
    """
    X = np.asarray(X)
    return X[:, np.arange(n_features) % X.shape[1]]


def tile_rows(X, y, sequence_ids, inp, n_rows, *, jitter=1e-3, block=None, random_state=0):
    """Grow a table to ``n_rows`` by repeating whole copies of it.

    Every copy gets new sequence ids and a small Gaussian jitter (``jitter``
    times each column's standard deviation) so that no row is an exact
    duplicate. With ``block``, every copy is first cut into contiguous blocks
    of ``block`` rows (inside each sequence), the blocks are shuffled and each
    becomes its own sequence: any prefix of the result then samples the whole
    table (every class), not just its first sequence.

    Parameters
    ----------
    X : ndarray of shape (n_samples, n_signals)
    y : ndarray of shape (n_samples,)
    sequence_ids : ndarray of shape (n_samples,)
    inp : ndarray of shape (n_samples,) or None
    n_rows : int
        Rows wanted (the last copy is cut).
    jitter : float, default=1e-3
        Relative noise added to the signals.
    block : int, default=None
        Shuffle contiguous blocks of this many rows in every copy.
    random_state : int, default=0
        Seed of the jitter and of the block shuffle.

    Returns
    -------
    X, y, sequence_ids, inp : arrays of length ``n_rows``

    Examples
    --------
    >>> import numpy as np
    >>> from skautomata.benchmark import tile_rows
    >>> X, y, s, _ = tile_rows(np.ones((3, 1)), np.arange(3), np.zeros(3), None, 7)
    >>> X.shape, y.tolist(), s.tolist()
    ((7, 1), [0, 1, 2, 0, 1, 2, 0], [0, 0, 0, 1, 1, 1, 2])
    """
    rng = np.random.RandomState(random_state)
    n = X.shape[0]
    reps = int(np.ceil(n_rows / n))
    _, seq_code = np.unique(sequence_ids, return_inverse=True)
    if block is None:
        orders = [np.arange(n)] * reps
        codes = [seq_code] * reps
    else:
        # blocks never straddle two sequences
        starts = np.flatnonzero(np.r_[True, np.diff(seq_code) != 0] | (np.arange(n) % block == 0))
        blocks = np.split(np.arange(n), starts[1:])
        orders, codes = [], []
        for _ in range(reps):
            perm = rng.permutation(len(blocks))
            orders.append(np.concatenate([blocks[b] for b in perm]))
            codes.append(np.repeat(np.arange(len(blocks)), [len(blocks[b]) for b in perm]))
    idx = np.concatenate(orders)[:n_rows]
    n_groups = max(c.max() for c in codes) + 1
    st = np.concatenate([c + k * n_groups for k, c in enumerate(codes)])[:n_rows]
    scale = np.nanstd(X, axis=0)
    Xt = X[idx] + jitter * scale * rng.standard_normal((len(idx), X.shape[1]))
    it = None if inp is None else np.asarray(inp)[idx]
    return Xt, np.asarray(y)[idx], st, it


def _time_one(method: Method, X, y, seq, inp, n_train):
    Xm = np.column_stack([X, inp]) if method.uses_input else X
    tr, te = slice(0, n_train), slice(n_train, None)
    fp = {"sequence_ids": seq[tr]} if method.sequence else {}
    pp = {"sequence_ids": seq[te]} if method.sequence else {}
    with sklearn.config_context(enable_metadata_routing=True), threadpool_limits(limits=1):
        est = clone(method.estimator)
        t0 = time.perf_counter()
        est.fit(Xm[tr], y[tr], **fp)
        fit_time = time.perf_counter() - t0
        t0 = time.perf_counter()
        if hasattr(est, "predict_proba"):
            est.predict_proba(Xm[te], **pp)
        else:
            est.predict(Xm[te], **pp)
        return fit_time, time.perf_counter() - t0


def run_scaling(methods, X, y, sequence_ids=None, inp=None, *, feature_counts=(5, 10, 15),
                sample_sizes=(1000, 3000, 10000, 30000, 100000), base_size=None,
                time_budget=60.0, block=20, random_state=0, verbose=True):
    """Training and classification times versus features and samples (Fig. 15).

    Each measurement fits on ``size`` rows and classifies another ``size``
    rows. Features: ``base_size`` rows (default: half the table, as in the
    paper's 1141 of 2281), the signals replicated to each of
    ``feature_counts`` columns. Samples: the table grown by
    :func:`tile_rows` (shuffled blocks) to ``2 * size`` rows at its own
    width. A method stops
    growing once one measurement takes longer than ``time_budget`` seconds or
    the next one is predicted to (linear extrapolation from the last).

    Parameters
    ----------
    methods : list of Method
        From :func:`make_methods`.
    X : ndarray of shape (n_samples, n_signals)
    y : ndarray of shape (n_samples,)
    sequence_ids : ndarray of shape (n_samples,), default=None
    inp : ndarray of shape (n_samples,), default=None
        Input levels (for methods that use them; never replicated).
    feature_counts : sequence of int, default=(5, 10, 15)
    sample_sizes : sequence of int, default=(1000, 3000, 10000, 30000, 100000)
    base_size : int, default=None
    time_budget : float, default=60.0
        Seconds per measurement (fit plus classification).
    block : int, default=20
        See :func:`tile_rows`: the rows are shuffled in contiguous blocks of
        this length so that every size sees every class.
    random_state : int, default=0
    verbose : bool, default=True
        A progress line per measurement on stderr.

    Returns
    -------
    scaling : pandas.DataFrame
        Columns ``study`` ("features" or "samples"), ``method``,
        ``n_features``, ``n_samples``, ``fit_time``, ``predict_time``,
        ``status`` ("ok", "over budget", "skipped" or the error).

    Examples
    --------
    >>> from skautomata.datasets import make_quantisation_demo
    >>> from skautomata.benchmark import make_methods, run_scaling
    >>> X, y = make_quantisation_demo(400, random_state=0)
    >>> df = run_scaling(make_methods(["adaboost"]), X, y, feature_counts=(2, 4),
    ...                  sample_sizes=(200, 400), verbose=False)
    >>> df[["study", "n_features", "n_samples", "status"]].values.tolist()
    [['features', 2, 200, 'ok'], ['features', 4, 200, 'ok'], ['samples', 2, 200, 'ok'], ['samples', 2, 400, 'ok']]
    """
    X = np.asarray(X, dtype=float)
    y = np.asarray(y)
    seq = np.zeros(len(y), dtype=np.int64) if sequence_ids is None else np.asarray(sequence_ids)
    base = int(base_size or max(len(y) // 2, 2))
    rows = []

    def log(msg):
        if verbose:
            print(msg, file=sys.stderr, flush=True)

    Xb, yb, sb, ib = tile_rows(X, y, seq, inp, 2 * base, block=block,
                               random_state=random_state)
    for m in methods:
        _warm_up(m, Xb if not m.uses_input else np.column_stack([Xb, ib]), yb, sb,
                 np.arange(base))
        for k in feature_counts:
            row = {"study": "features", "method": m.name, "n_features": int(k),
                   "n_samples": base, "fit_time": np.nan, "predict_time": np.nan}
            try:
                mk = m
                if "build" in m.extra:
                    with sklearn.config_context(enable_metadata_routing=True):
                        mk = Method(m.name, m.extra["build"](int(k)), m.sequence, m.uses_input)
                ft, pt = _time_one(mk, replicate_features(Xb, k), yb, sb, ib, base)
                row.update(fit_time=ft, predict_time=pt, status="ok")
            except Exception as exc:
                row["status"] = f"{type(exc).__name__}: {exc}".splitlines()[0][:200]
            rows.append(row)
            log(f"scaling features {m.name:<20} {k:>3} features: {row['status']} "
                f"fit={row['fit_time']:.3f}s predict={row['predict_time']:.3f}s")
        last = None
        for size in sorted(sample_sizes):
            row = {"study": "samples", "method": m.name, "n_features": int(X.shape[1]),
                   "n_samples": int(size), "fit_time": np.nan, "predict_time": np.nan}
            if last is not None and (last[1] > time_budget or
                                     last[1] * size / last[0] > time_budget):
                row["status"] = "skipped"
                rows.append(row)
                continue
            Xs, ys, ss, is_ = tile_rows(X, y, seq, inp, 2 * size, block=block,
                                        random_state=random_state)
            try:
                ft, pt = _time_one(m, Xs, ys, ss, is_, size)
                total = ft + pt
                row.update(fit_time=ft, predict_time=pt,
                           status="ok" if total <= time_budget else "over budget")
                last = (size, total)
            except Exception as exc:  # e.g. a class missing from a small sample: go on
                row["status"] = f"{type(exc).__name__}: {exc}".splitlines()[0][:200]
            rows.append(row)
            log(f"scaling samples  {m.name:<20} {size:>7} rows: {row['status']} "
                f"fit={row['fit_time']:.3f}s predict={row['predict_time']:.3f}s")
    return pd.DataFrame(rows, columns=["study", "method", "n_features", "n_samples",
                                       "fit_time", "predict_time", "status"])
