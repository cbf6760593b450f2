"""Property-based hunting over the diagnosis inputs (hypothesis).

Random lengths, sequence ids, beliefs (some with NaN, negative or
non-normalised rows, or the wrong number of columns), windows, onsets and
persistences (ints, floats, inf, NaN). Every call either returns what its
docstring promises (shapes, rates and probabilities in [0, 1], alarms and
onsets only at valid rows, NaN only where documented; windowed means and
repeat runs equal to a brute-force loop) or raises ValueError / TypeError,
and an input that breaks a documented rule is always refused.
"""

import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from sklearn.utils import Bunch

from skautomata.diagnosis import (
    ConfidentDecision,
    ConsistencyMonitor,
    MissionMonitor,
    StuckSignalMonitor,
    decide,
    decision_curve,
    decision_report,
    detection_delay,
    repeat_runs,
    stick_signal,
    windowed_log_likelihood,
)

SETTINGS = settings(max_examples=40, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow])
REFUSED = (ValueError, TypeError)


def is_int(value):
    return isinstance(value, (int, np.integer)) and not isinstance(value, bool)


def breaks(*names):
    """Which one input an example breaks: ``None`` about half the time, else one of ``names``."""
    return st.sampled_from([None] * len(names) + list(names))


def counts(lo, hi, broken=False):
    """An integer in [lo, hi], or (broken) what a count must not be: too small, a float
    (integral or not, inf, NaN), a bool, a string or None."""
    if not broken:
        return st.integers(lo, hi)
    return st.one_of(st.integers(lo - 3, lo - 1),
                     st.sampled_from([float(lo), lo + 0.5, np.inf, -np.inf, np.nan, True,
                                      str(lo), None, np.float64(lo)]))


@st.composite
def lengths_and_ids(draw, n, broken=False):
    """Sequence ids for n rows: None or interleaved ids; broken: a wrong length, a scalar,
    a 2-D array or a missing id."""
    rng = np.random.default_rng(draw(st.integers(0, 2**31 - 1)))
    ids = rng.integers(0, draw(st.integers(1, 3)), size=n)
    if not broken:
        return draw(st.sampled_from([None, ids]))
    kind = draw(st.sampled_from(["long", "scalar", "2-D"] + (["short", "missing"] if n else [])))
    if kind == "short":
        return ids[:max(n - draw(st.integers(1, 3)), 0)]
    if kind == "long":
        return np.r_[ids, ids[:1] if n else [0]]
    if kind == "scalar":
        return 0
    if kind == "2-D":
        return ids[:, None]
    missing = ids.astype(float)
    missing[rng.integers(n)] = np.nan
    return missing


@st.composite
def beliefs(draw, n=None, broken=False):
    """(proba, classes): beliefs over k classes; broken: one row NaN, infinite, negative or
    not summing to 1, or one class too many."""
    n = draw(st.integers(0 if not broken else 1, 12)) if n is None else n
    k = draw(st.integers(1, 4))
    rng = np.random.default_rng(draw(st.integers(0, 2**31 - 1)))
    proba = rng.dirichlet(np.ones(k) * draw(st.sampled_from([0.2, 1.0, 5.0])), size=n)
    if draw(st.booleans()):   # exactly confident rows and ties
        proba[rng.random(n) < 0.3] = np.eye(k)[0]
    classes = np.arange(10, 10 + k)
    if not broken:
        return proba, classes
    fault = draw(st.sampled_from(["nan", "inf", "negative", "scale", "columns"] if n else
                                 ["columns"]))
    row = rng.integers(0, max(n, 1))
    if fault == "nan":
        proba[row, rng.integers(k)] = np.nan
    elif fault == "inf":
        proba[row, rng.integers(k)] = np.inf
    elif fault == "negative":   # still summing to 1 when it can
        proba[row] = 0.0
        proba[row, 0] = -0.25
        proba[row, -1] += 1.25 if k > 1 else 0.0
    elif fault == "scale":
        proba[row] *= draw(st.sampled_from([0.5, 1.5, 3.0]))
    else:
        classes = np.arange(10, 10 + k + 1)
    return proba, classes


def check(valid, call):
    """``call()``'s result when the input is valid; a refusal (None) exactly when it is not."""
    try:
        result = call()
    except REFUSED:
        assert not valid, "a valid input was refused"
        event("refused")
        return None
    assert valid, "an invalid input was accepted"
    event("accepted")
    return result


def _no_nan(*arrays):
    for a in arrays:
        assert not np.any(np.isnan(np.asarray(a, dtype=float)))


@SETTINGS
@given(data=st.data(), broken=breaks("proba", "threshold"))
def test_decide(data, broken):
    proba, classes = data.draw(beliefs(broken=broken == "proba"))
    threshold = data.draw(st.floats(-0.5, 1.5) if broken != "threshold" else
                          st.sampled_from([np.nan, np.inf, "0.5", None, True]))
    out = check(broken is None, lambda: decide(proba, classes, threshold))
    if out is None:
        return
    assert out.shape == (len(proba),)
    for row, said in zip(proba, out):
        if said == "uncertain":
            assert row.max() < threshold
        else:
            assert row.max() >= threshold and said == classes[np.argmax(row)]


@SETTINGS
@given(data=st.data(), broken=breaks("proba", "outside", "short", "empty"),
       rate=st.floats(0, 1))
def test_decision_curve_and_confident_decision(data, broken, rate):
    proba, classes = data.draw(beliefs(broken=broken == "proba"))
    if broken != "empty" and len(proba) == 0:
        proba = np.full((1, len(classes)), 1.0 / len(classes))
    if broken == "empty":
        proba = proba[:0]
    n = len(proba)
    rng = np.random.default_rng(n)
    y = classes[rng.integers(0, min(len(classes), proba.shape[1]), size=n)]
    if broken == "outside":
        y[-1] = -1
    if broken == "short":
        y = y[:-1]

    def call():
        return (decision_curve(proba, y, classes),
                ConfidentDecision(false_alarm_rate=rate).fit(proba, y, classes=classes))

    out = check(broken is None, call)
    if out is None:
        return
    curve, rule = out
    fa, md, unc = curve.false_alarm_rate, curve.missed_detection_rate, curve.uncertain_rate
    _no_nan(curve.thresholds, fa, md, unc)
    for rates in (fa, md, unc):
        assert np.all((rates >= 0) & (rates <= 1))
    assert np.all(np.diff(curve.thresholds) >= 0) and np.all(np.diff(fa) <= 1e-12)
    # every row is reported right, reported wrong or uncertain
    np.testing.assert_allclose(fa + (1 - md) + unc, 1.0)
    assert 0 <= rule.threshold_ <= np.nextafter(1.0, 2.0)
    assert rule.false_alarm_rate_ <= rate + 1e-12
    said = rule.predict(proba)
    wrong = np.array([s != "uncertain" and s != t for s, t in zip(said, y)])
    assert wrong.mean() == pytest.approx(rule.false_alarm_rate_)


@SETTINGS
@given(n=st.integers(1, 15), data=st.data(),
       broken=breaks("ids", "decisions", "frame_period", "empty"))
def test_decision_report(n, data, broken):
    n = 0 if broken == "empty" else n
    ids = data.draw(lengths_and_ids(n, broken == "ids"))
    rng = np.random.default_rng(n)
    truth = rng.integers(0, 3, size=n)
    said = np.where(rng.random(n) < 0.3, "uncertain", rng.integers(0, 3, size=n).astype(object))
    if broken == "decisions":
        said = said[:-1]
    period = data.draw(st.sampled_from([None, 0.5]) if broken != "frame_period" else
                       st.sampled_from([0.0, -1.0, np.nan, np.inf, "1"]))
    r = check(broken is None,
              lambda: decision_report(truth, said, sequence_ids=ids, frame_period=period))
    if r is None:
        return
    rates = [r.false_alarm_rate, r.missed_detection_rate, r.uncertain_rate, r.correct_rate]
    _no_nan(rates)
    assert all(0 <= v <= 1 for v in rates)
    assert r.false_alarm_rate + r.correct_rate + r.uncertain_rate == pytest.approx(1.0)
    # brute force: a change is a row whose previous row in the same sequence has another truth
    seq = np.zeros(n) if ids is None else np.asarray(ids)
    changes = []
    for row in range(n):
        earlier = np.flatnonzero((seq == seq[row]) & (np.arange(n) < row))
        if earlier.size and truth[earlier[-1]] != truth[row]:
            changes.append(row)
    assert r.change_rows.tolist() == changes
    # delays are NaN (never detected, documented) or a whole number of steps within the data
    finite = r.delays[np.isfinite(r.delays)]
    assert np.all((finite >= 0) & (finite < n) & (finite == np.round(finite)))
    assert r.never_detected == int(np.isnan(r.delays).sum())


def _brute_window(ll, window, ids):
    n = len(ll)
    seq = np.zeros(n) if ids is None else np.asarray(ids)
    out = np.full(n, np.nan)
    for k in range(n):
        mine = np.flatnonzero((seq == seq[k]) & (np.arange(n) <= k))[-window:]
        vals = ll[mine][np.isfinite(ll[mine])]
        if vals.size:
            out[k] = vals.mean()
    return out


@SETTINGS
@given(n=st.integers(0, 15), data=st.data(), broken=breaks("ids", "window", "log_likelihood"))
def test_windowed_log_likelihood(n, data, broken):
    ids = data.draw(lengths_and_ids(n, broken == "ids"))
    window = data.draw(counts(1, 6, broken == "window"))
    rng = np.random.default_rng(n)
    ll = np.where(rng.random(n) < 0.2, data.draw(st.sampled_from([-np.inf, np.nan])),
                  -rng.exponential(size=n))
    if broken == "log_likelihood":
        ll = ll[:, None]
    score = check(broken is None, lambda: windowed_log_likelihood(ll, window, ids))
    if score is not None:
        np.testing.assert_allclose(score, _brute_window(ll, window, ids))  # NaN at the same rows


@SETTINGS
@given(data=st.data(),
       broken=breaks("proba", "ids", "plan", "persistence", "max_skip", "threshold"))
def test_mission_monitor(data, broken):
    proba, classes = data.draw(beliefs(broken=broken == "proba"))
    n = len(proba)
    ids = data.draw(lengths_and_ids(n, broken == "ids"))
    zones = list(classes[:proba.shape[1]])
    plan = data.draw(st.lists(st.sampled_from(zones), min_size=1, max_size=4)
                     if broken != "plan" else
                     st.sampled_from([[], [99], [zones[0], 99], [zones[:1]]]))
    persistence = data.draw(counts(1, 4, broken == "persistence"))
    max_skip = data.draw(counts(0, 2, broken == "max_skip"))
    threshold = data.draw(st.floats(0, 1) if broken != "threshold" else
                          st.sampled_from([-0.1, 1.1, np.nan, np.inf, "0.9", None]))
    monitor = MissionMonitor(plan, threshold=threshold, persistence=persistence,
                             max_skip=max_skip)
    r = check(broken is None, lambda: monitor.run(proba, classes, sequence_ids=ids))
    if r is None:
        return
    assert r.progress.shape == r.alarm.shape == (n,) and r.alarm.dtype == bool
    assert np.all((r.progress >= 0) & (r.progress < r.plan.size))
    assert set(r.planned.tolist()) <= set(r.plan.tolist())
    n_sequences = 0 if n == 0 else (1 if ids is None else np.unique(ids).size)
    assert r.completed.shape == (n_sequences,)
    # onsets are alarmed rows, in increasing order
    assert np.all(r.alarm[r.onsets]) and np.all(np.diff(r.onsets) > 0)
    for row in range(n):
        if r.alarm[row]:   # an alarm needs a confident zone off the current plan step
            assert r.confident[row] is not None and r.confident[row] != r.planned[row]
            assert proba[row].max() >= threshold


@SETTINGS
@given(n=st.integers(0, 12), fit_columns=st.integers(1, 3), margin=st.integers(0, 2),
       data=st.data(), broken=breaks("ids", "columns"))
def test_stuck_signal_monitor(n, fit_columns, margin, data, broken):
    ids = data.draw(lengths_and_ids(n, broken == "ids"))
    monitor_columns = fit_columns if broken != "columns" else data.draw(
        st.sampled_from([c for c in (1, 2, 3, 4) if c != fit_columns]))
    rng = np.random.default_rng(n)
    healthy = rng.integers(0, 3, size=(n, fit_columns)).astype(float)
    watched = rng.integers(0, 2, size=(n, monitor_columns)).astype(float)
    monitor = StuckSignalMonitor(margin=margin).fit(healthy)
    runs = repeat_runs(healthy)
    for k in range(n):   # brute force: a run counts back while the value repeats
        for j in range(fit_columns):
            back = 1
            while k - back >= 0 and healthy[k - back, j] == healthy[k, j]:
                back += 1
            assert runs[k, j] == back
    r = check(broken is None, lambda: monitor.monitor(watched, sequence_ids=ids))
    if r is None:
        return
    assert r.stuck.shape == (n, fit_columns) and r.flag.shape == (n,)
    np.testing.assert_array_equal(r.stuck, repeat_runs(watched, ids) > monitor.max_run_ + margin)
    np.testing.assert_array_equal(r.flag, r.stuck.any(axis=1))
    assert np.all(r.flag[r.onsets]) and np.all((r.onsets >= 0) & (r.onsets < n))


@SETTINGS
@given(n=st.integers(1, 10), data=st.data(), broken=breaks("onset", "flag", "frame_period"))
def test_detection_delay(n, data, broken):
    flag = np.random.default_rng(n).random(n) < 0.3
    if broken == "flag":
        flag = data.draw(st.sampled_from([flag[:0], np.r_[2, flag[1:]], flag[:, None] * 1.0]))
    onset = data.draw(counts(0, n - 1) if broken != "onset" else
                      st.one_of(counts(0, n - 1, broken=True), st.integers(n, n + 3)))
    period = data.draw(st.sampled_from([None, 0.2]) if broken != "frame_period" else
                       st.sampled_from([0.0, -0.2, np.nan, np.inf]))
    d = check(broken is None, lambda: detection_delay(flag, onset, frame_period=period))
    if d is None:
        return
    assert 0 <= d.share_after <= 1 and d.flags_before == int(flag[:onset].sum())
    if d.steps is None:
        assert not flag[onset:].any() and d.seconds is None
    else:
        assert flag[onset + d.steps] and not flag[onset:onset + d.steps].any()


@SETTINGS
@given(n=st.integers(1, 8), data=st.data(), broken=breaks("onset", "stop", "column"))
def test_stick_signal(n, data, broken):
    X = np.arange(2.0 * n).reshape(n, 2)
    onset = data.draw(counts(0, n - 1) if broken != "onset" else
                      st.one_of(counts(0, n - 1, broken=True), st.integers(n, n + 2)))
    stop = data.draw(st.one_of(st.none(), st.integers(onset + 1, n)) if broken is None else
                     st.one_of(st.none(), st.integers(1, n)) if broken != "stop" else
                     st.sampled_from([0, n + 1, 1.5, float(n), "2"]))
    column = data.draw(st.sampled_from([0, 1]) if broken != "column" else
                       st.sampled_from([2, -1, 1.0, "a"]))
    if broken == "stop" and is_int(stop) and is_int(onset) and onset < stop <= n:
        stop = onset    # keep it broken: a fault must cover at least one row
    out = check(broken is None, lambda: stick_signal(X, column, onset, stop))
    if out is None:
        return
    end = n if stop is None else stop
    assert np.all(out[onset:end, column] == X[onset, column])
    np.testing.assert_array_equal(np.delete(out, np.s_[onset:end], axis=0),
                                  np.delete(X, np.s_[onset:end], axis=0))


class _FakeAutomaton:
    """The public API of an automaton, its per-step log-likelihood being X's first column."""

    classes_ = np.array([0, 1])

    def filter(self, X, sequence_ids=None):
        ll = np.asarray(X, dtype=float)[:, 0]
        proba = np.tile([0.5, 0.5], (len(ll), 1))
        return Bunch(proba=proba, confidence=proba.max(1), state=np.zeros(len(ll), int),
                     log_likelihood=ll, recovered=~np.isfinite(ll), mode=(~np.isfinite(ll)) * 1)


@SETTINGS
@given(n=st.integers(1, 20), data=st.data(),
       broken=breaks("fit_ids", "ids", "window", "false_alarm_rate", "y"))
def test_consistency_monitor(n, data, broken):
    fit_ids = data.draw(lengths_and_ids(n, broken == "fit_ids"))
    ids = data.draw(lengths_and_ids(n, broken == "ids"))
    window = data.draw(counts(1, 6, broken == "window"))
    rate = data.draw(st.sampled_from([0.0, 0.1, 1.0]) if broken != "false_alarm_rate" else
                     st.sampled_from([2.0, -0.1, np.nan, np.inf]))
    y = None if broken != "y" else np.zeros(n - 1 if n > 1 else 2)
    X = -np.random.default_rng(n).exponential(size=(n, 1))
    monitor = ConsistencyMonitor(_FakeAutomaton(), window=window, false_alarm_rate=rate)

    def call():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return monitor.fit(X, y, sequence_ids=fit_ids).monitor(X, ids)

    r = check(broken is None, call)
    if r is None:
        return
    assert r.flag.shape == r.score.shape == (n,)
    assert monitor.healthy_flag_rate_ <= rate + 1e-12
    np.testing.assert_allclose(r.score, _brute_window(X[:, 0], window, ids))
    _no_nan(r.score, [monitor.healthy_flag_rate_])
    assert np.all(r.flag[r.onsets])
