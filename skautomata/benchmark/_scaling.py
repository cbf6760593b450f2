"""Timing study of the paper's Fig. 15: more features, more samples.

Runs serially in the calling process (parallel runs would distort times).
"""

from __future__ import annotations

import dataclasses
import sys
import time

import numpy as np
import pandas as pd
import sklearn
from sklearn.base import clone
from threadpoolctl import threadpool_limits

from ._fold import warm_up
from ._method import Method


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


#: Log-log slope assumed for a method's time in the sample count until two sizes are measured
#: (the SVMs of the paper's Fig. 15 grow with about 1.6 to 1.9: 2 errs on the safe side).
ASSUMED_SLOPE = 2.0


def predict_time(known, size):
    """Seconds a measurement at ``size`` rows is predicted to take, from smaller or larger ones.

    Parameters
    ----------
    known : list of (int, float)
        (rows, seconds) of earlier measurements of the same method and width.
    size : int
        Rows of the next measurement.

    Returns
    -------
    seconds : float or None
        ``None`` without any earlier measurement. Growing from the nearest
        smaller size: the log-log slope of the two largest smaller sizes,
        at least 1 (at most 3), or :data:`ASSUMED_SLOPE` with one (or when
        they are less than 1.5 times apart); shrinking
        from a larger size: linear (slope 1), which over-estimates.

    Examples
    --------
    >>> from skautomata.benchmark._scaling import predict_time
    >>> predict_time([(1000, 1.0)], 2000)      # one size: slope 2 assumed
    4.0
    >>> predict_time([(1000, 1.0), (2000, 2.0)], 4000)  # measured slope 1
    4.0
    >>> predict_time([(6000, 3.0)], 1000)
    0.5
    """
    known = sorted((int(n), float(t)) for n, t in known if t is not None and np.isfinite(t))
    if not known:
        return None
    below = [(n, t) for n, t in known if n <= size]
    if not below:
        n, t = known[0]
        return t * size / n
    n1, t1 = below[-1]
    slope = ASSUMED_SLOPE
    if len(below) >= 2:
        n0, t0 = below[-2]
        if n1 >= 1.5 * n0 and t0 > 0 and t1 > 0:  # sizes too close give a noisy slope
            slope = float(np.clip(np.log(t1 / t0) / np.log(n1 / n0), 1.0, 3.0))
    return t1 * (size / n1) ** slope


def plan_scaling(reference_times, n_features, *, feature_counts, sample_sizes, base_size,
                 time_budget, total_budget=None):
    """The measurements a scaling study can make within its budget, chosen before it starts.

    Each method's time at a size is predicted by :func:`predict_time` from its
    reference time (measured elsewhere, e.g. the cross-validation folds); a
    width's time grows linearly with the features. A method keeps the sample
    sizes whose predicted time is within ``time_budget``, and is left out of
    the samples study when fewer than two are (one size gives no slope); it
    is in the features study when its widest measurement is within the budget.
    While the predicted total exceeds ``total_budget``, the most expensive
    method's largest size goes (its samples study with it when one size would
    be left). So the study measures what it shows and says what it left out,
    instead of skipping measurements as the time runs out.

    Parameters
    ----------
    reference_times : dict
        Method name -> (training rows, seconds of fit plus classification).
        Methods without one are left out.
    n_features : int
        The table's own width (the reference times' width).
    feature_counts, sample_sizes : sequence of int
        As in :func:`run_scaling`.
    base_size : int
        Rows of the features study.
    time_budget : float
        Seconds allowed for one measurement.
    total_budget : float, default=None
        Seconds allowed for the predicted total (``None``: no limit).

    Returns
    -------
    plan : dict
        ``"samples"``: method -> the sizes it measures; ``"features"``: the
        methods of the features study; ``"left_out"``: method -> why its
        samples study is shorter or missing (a sentence).

    Examples
    --------
    >>> from skautomata.benchmark import plan_scaling
    >>> plan = plan_scaling({"fast": (1000, 0.1), "slow": (1000, 4.0)}, 5,
    ...                     feature_counts=(5, 10), sample_sizes=(300, 1000, 3000),
    ...                     base_size=1000, time_budget=10.0)
    >>> plan["samples"]
    {'fast': [300, 1000, 3000], 'slow': [300, 1000]}
    >>> plan["features"]
    ['fast', 'slow']
    >>> print(plan["left_out"]["slow"])
    measured up to 1,000 rows: predicted 36.0 s at 3,000 rows, over the 10 s of one measurement
    """
    sizes = sorted(int(n) for n in sample_sizes)
    plan = {"samples": {}, "features": [], "left_out": {}}
    cost = {}
    for name, ref in reference_times.items():
        within = []
        for size in sizes:
            pred = predict_time([ref], size)
            if pred > time_budget:
                plan["left_out"][name] = (
                    (f"measured up to {within[-1]:,} rows: " if within else "")
                    + f"predicted {pred:.1f} s at {size:,} rows, over the {time_budget:g} s of "
                    "one measurement")
                break
            within.append(size)
            cost[name, size] = pred
        if len(within) >= 2:
            plan["samples"][name] = within
        elif name not in plan["left_out"]:  # pragma: no cover - one size configured
            plan["left_out"][name] = "one size only"
        widths = [predict_time([ref], base_size) * max(k / n_features, 1.0)
                  for k in feature_counts]
        if max(widths, default=0.0) <= time_budget:
            plan["features"].append(name)
            cost.update({(name, f"features {k}"): t for k, t in zip(feature_counts, widths)})
        if len(within) < 2:
            for size in within:
                del cost[name, size]
    while total_budget is not None and sum(cost.values()) > total_budget and plan["samples"]:
        name = max(plan["samples"], key=lambda m: cost[m, plan["samples"][m][-1]])
        kept = plan["samples"][name]
        dropped = kept.pop()
        del cost[name, dropped]
        why = (f"predicted {sum(cost.values()):.0f} s in all with {dropped:,} rows, over the "
               f"{total_budget:g} s of the study")
        if len(kept) < 2:
            del plan["samples"][name]
            for size in kept:
                del cost[name, size]
            plan["left_out"][name] = f"not measured: {why}"
        else:
            plan["left_out"][name] = f"measured up to {kept[-1]:,} rows: {why}"
    return plan


def run_scaling(methods, X, y, sequence_ids=None, inp=None, *, feature_counts=(5, 10, 15),
                sample_sizes=(1000, 3000, 10000, 30000, 100000), base_size=None,
                time_budget=60.0, total_budget=None, reference_times=None, block=20,
                random_state=0, verbose=True, progress=None, plan=None):
    """Training and classification times versus features and samples (Fig. 15).

    Each measurement fits on ``size`` rows and classifies another ``size``
    rows. Features: ``base_size`` rows (default: half the table, as in the
    paper's 1141 of 2281), the signals replicated to each of
    ``feature_counts`` columns. Samples: the table grown by
    :func:`tile_rows` (shuffled blocks) to ``2 * size`` rows at its own
    width. The measurements run from the smallest to the largest, every
    method at one size before any at the next.

    The budget is enforced before a measurement starts, not after: a
    measurement is skipped when its time predicted by :func:`predict_time`
    (from the same method's smaller sizes, or from ``reference_times``)
    exceeds ``time_budget``, or would end the study past ``total_budget``
    (of which the features study may use a third; the warm-up fits that
    compile the kernels before the first measurement are not counted).
    A measurement without any earlier one to predict from (the first of a
    method without a reference time) always runs.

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
        Seconds allowed for one measurement (fit plus classification).
    total_budget : float, default=None
        Seconds allowed for the whole study (``None``: no limit).
    reference_times : dict, default=None
        Method name -> (training rows, seconds of fit plus classification)
        measured elsewhere at the table's own width, e.g. the mean of the
        cross-validation folds: the first prediction of each method.
    block : int, default=20
        See :func:`tile_rows`: the rows are shuffled in contiguous blocks of
        this length so that every size sees every class.
    random_state : int, default=0
    verbose : bool, default=True
        A progress line per measurement on stderr.
    progress : object with an ``update(n)`` method, default=None
        Told of every measurement, run or skipped (e.g. a ``tqdm`` bar).
    plan : dict, default=None
        From :func:`plan_scaling`: only the measurements it names are made
        (and get a row), each whatever its prediction (the plan kept to the
        budget), except after a smaller size of the same method ran over
        ``time_budget``; ``None``: every method at every size and width, each
        skipped when predicted over the budgets.

    Returns
    -------
    scaling : pandas.DataFrame
        Columns ``study`` ("features" or "samples"), ``method``,
        ``n_features``, ``n_samples``, ``fit_time``, ``predict_time``,
        ``predicted_time`` (seconds predicted before it ran or was
        skipped; NaN without a prediction), ``status`` ("ok", "over budget"
        for one that ran longer than predicted and than ``time_budget``,
        "skipped: ..." saying why, or the error).

    Examples
    --------
    >>> from skautomata.datasets import make_quantisation_demo
    >>> from skautomata.benchmark import make_methods, run_scaling
    >>> X, y = make_quantisation_demo(400, random_state=0)
    >>> df = run_scaling(make_methods(["adaboost"]), X, y, feature_counts=(2, 4),
    ...                  sample_sizes=(200, 400), verbose=False)
    >>> df[["study", "n_features", "n_samples", "status"]].values.tolist()
    ... # doctest: +NORMALIZE_WHITESPACE
    [['features', 2, 200, 'ok'], ['features', 4, 200, 'ok'], ['samples', 2, 200, 'ok'],
     ['samples', 2, 400, 'ok']]
    """
    X = np.asarray(X, dtype=float)
    y = np.asarray(y)
    seq = np.zeros(len(y), dtype=np.int64) if sequence_ids is None else np.asarray(sequence_ids)
    base = int(base_size or max(len(y) // 2, 2))
    if plan is not None:
        methods = [m for m in methods if m.name in plan["features"] or m.name in plan["samples"]]
    reference_times = dict(reference_times or {})
    rows = []
    t_start = time.perf_counter()
    width = max([20] + [len(m.name) for m in methods])
    n_total = (len(methods) * (len(feature_counts) + len(sample_sizes)) if plan is None else
               len(plan["features"]) * len(feature_counts)
               + sum(len(v) for v in plan["samples"].values()))

    def log(msg):
        if verbose:
            print(msg, file=sys.stderr, flush=True)

    over_measurement = set()  # (study, method) predicted or measured over time_budget

    def budget_check(m, pred, study):
        """Why a measurement predicted to take ``pred`` seconds is skipped, or ''."""
        if pred is None:
            return ""
        if pred > time_budget:
            over_measurement.add((study, m.name))
            return f"skipped: predicted {pred:.1f}s > budget {time_budget:g}s per measurement"
        if total_budget is not None:
            # the features study may use a third of the study's time, the samples the rest
            share = total_budget / 3 if study == "features" else total_budget
            left = share - (time.perf_counter() - t_start)
            if pred > left:
                part = "the features study's third of " if study == "features" else ""
                return (f"skipped: predicted {pred:.1f}s > {max(left, 0):.1f}s left of "
                        f"{part}the {total_budget:g}s of the scaling study")
        return ""

    def measure(m, study, k, size, Xs, ys, ss, is_, pred, why=""):
        row = {"study": study, "method": m.name, "n_features": int(k), "n_samples": int(size),
               "fit_time": np.nan, "predict_time": np.nan,
               "predicted_time": np.nan if pred is None else float(pred)}
        # a planned measurement runs: the plan already kept to the budget, and the method's
        # own smaller sizes on a busy machine would over-predict and leave holes in it
        why = why or ("" if plan is not None else budget_check(m, pred, study))
        if why:
            row["status"] = why
        else:
            try:
                mk = m
                if study == "features" and m.build is not None:
                    with sklearn.config_context(enable_metadata_routing=True):
                        mk = dataclasses.replace(m, estimator=m.build(int(k)))
                ft, pt = _time_one(mk, Xs, ys, ss, is_, size)
                row.update(fit_time=ft, predict_time=pt,
                           status="ok" if ft + pt <= time_budget else "over budget")
                if ft + pt > time_budget:
                    over_measurement.add((study, m.name))
            except Exception as exc:  # noqa: BLE001 - e.g. a class missing from a small sample
                row["status"] = f"{type(exc).__name__}: {exc}".splitlines()[0][:200]
        rows.append(row)
        done = len(rows)
        what = f"{k:>3} features" if study == "features" else f"{size:>7} rows"
        times = (f" fit={row['fit_time']:.3f}s predict={row['predict_time']:.3f}s"
                 if np.isfinite(row["fit_time"]) else "")
        log(f"[{done:>3}/{n_total}] scaling {study:<8} {m.name:<{width}} {what}: "
            f"{row['status']}{times} ({time.perf_counter() - t_start:.0f}s elapsed)")
        if progress is not None:
            progress.update(1)
        return row

    def total(row):
        return row["fit_time"] + row["predict_time"] if row["status"] in ("ok", "over budget") \
            else None

    # features: every method at each width, narrowest first
    Xb, yb, sb, ib = tile_rows(X, y, seq, inp, 2 * base, block=block,
                               random_state=random_state)
    for m in methods:
        warm_up(m, Xb if not m.uses_input else np.column_stack([Xb, ib]), yb, sb,
                 np.arange(base))
    t_start = time.perf_counter()  # the budget counts measurements, not the compiling warm-up
    feat_known = {m.name: [] for m in methods}   # (n_features, seconds) at base rows
    def planned(m, size=None):
        if plan is None:
            return True
        if size is None:
            return m.name in plan["features"]
        return size in plan["samples"].get(m.name, ())

    for k in sorted(feature_counts):
        for m in methods:
            if not planned(m):
                continue
            ref = reference_times.get(m.name)
            known = feat_known[m.name]
            if known:  # time grows about linearly with the width
                k0, t0 = known[-1]
                pred = t0 * max(k / k0, 1.0)
            elif ref is not None:
                pred = predict_time([ref], base) * max(k / X.shape[1], 1.0)
            else:
                pred = None
            row = measure(m, "features", k, base, replicate_features(Xb, k), yb, sb, ib, pred)
            if total(row) is not None:
                known.append((k, total(row)))
    # samples: every method at each size, smallest first
    samp_known = {m.name: [] for m in methods}  # (rows, seconds) measured here
    stopped = set()
    for size in sorted(sample_sizes):
        Xs, ys, ss, is_ = tile_rows(X, y, seq, inp, 2 * size, block=block,
                                    random_state=random_state)
        for m in methods:
            if not planned(m, size):
                continue
            # the method's own measurements; before the first, the reference (measured
            # elsewhere, e.g. in parallel cross-validation, so not mixed with them)
            own = samp_known[m.name]
            ref = reference_times.get(m.name)
            pred = predict_time(own if own or ref is None else [ref], size)
            why = ("skipped: a smaller size was already over the budget"
                   if m.name in stopped else "")
            row = measure(m, "samples", X.shape[1], size, Xs, ys, ss, is_, pred, why)
            if total(row) is not None:
                samp_known[m.name].append((size, total(row)))
            if ("samples", m.name) in over_measurement:  # larger sizes are not tried
                stopped.add(m.name)
    order = {m.name: i for i, m in enumerate(methods)}
    df = pd.DataFrame(rows, columns=["study", "method", "n_features", "n_samples", "fit_time",
                                     "predict_time", "predicted_time", "status"])
    df["_o"] = df["method"].map(order)
    df = df.sort_values(["study", "_o", "n_features", "n_samples"], kind="stable")
    return df.drop(columns="_o").reset_index(drop=True)
