"""The harness: determinism, joblib and Dask give the same results, errors per fold, memory."""

import numpy as np
import pandas as pd
import pytest
from sklearn.base import BaseEstimator, ClassifierMixin

from skautomata.benchmark import run_benchmark
from skautomata.benchmark._result import RESULT_COLUMNS
from skautomata.datasets import make_quantisation_demo

METHODS = ["svm_rbf", "adaboost", "ghmm"]


@pytest.fixture(scope="module")
def data():
    X, y = make_quantisation_demo(400, random_state=0)
    ids = np.repeat(np.arange(4), 100)
    return X, y, ids


def _stable(result):
    """Everything but the times."""
    return result.folds[RESULT_COLUMNS + ["confusion"]].astype({"confusion": str})


@pytest.fixture(scope="module")
def serial(data):
    X, y, ids = data
    return run_benchmark(X, y, ids, methods=METHODS, quick=True, random_state=3,
                         n_repeats=2, verbose=False)


def test_result_layout(serial):
    folds = serial.folds
    assert len(folds) == 2 * 4 * len(METHODS)
    assert (folds["error"] == "").all()
    assert set(folds["protocol"]) == {"paper", "sequence"}
    assert folds["log_loss"].notna().all()  # every method gives probabilities (SVMs calibrated)
    for cm, n in zip(folds["confusion"], folds["n_test"]):
        assert np.sum(cm) == n
    np.testing.assert_allclose(serial.mean_confusion("paper", "ghmm").sum(axis=0), 1.0)
    sig = serial.significance(reference="ghmm")
    assert set(sig["method"]) == {"svm_rbf", "adaboost"} and len(sig) == 4


def test_deterministic_for_a_seed(data, serial):
    X, y, ids = data
    again = run_benchmark(X, y, ids, methods=METHODS, quick=True, random_state=3,
                          n_repeats=2, verbose=False)
    pd.testing.assert_frame_equal(_stable(serial), _stable(again))
    other = run_benchmark(X, y, ids, methods=METHODS, quick=True, random_state=4,
                          n_repeats=2, verbose=False)
    assert not _stable(serial).equals(_stable(other))


def test_joblib_workers_same_results(data, serial):
    X, y, ids = data
    par = run_benchmark(X, y, ids, methods=METHODS, quick=True, random_state=3,
                        n_repeats=2, n_jobs=2, verbose=False)
    pd.testing.assert_frame_equal(_stable(serial), _stable(par))


def test_dask_local_cluster_same_results(data, serial):
    distributed = pytest.importorskip("distributed")
    X, y, ids = data
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        dist = run_benchmark(X, y, ids, methods=METHODS, quick=True, random_state=3,
                             n_repeats=2,
                             scheduler=cluster.scheduler_address, verbose=False)
    assert dist.meta["scheduler"].startswith("tcp://")
    pd.testing.assert_frame_equal(_stable(serial), _stable(dist))


def test_progress_lines_and_quiet(data, capsys):
    X, y, ids = data
    run_benchmark(X[:200], y[:200], methods=["adaboost"], protocol="paper", n_repeats=1,
                  verbose=True)
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 + 2 and "[   2/2]" in err[-1] and "adaboost" in err[-1]
    run_benchmark(X[:200], y[:200], methods=["adaboost"], protocol="paper", n_repeats=1,
                  verbose=False)
    assert capsys.readouterr().err == ""


def test_user_estimator_by_name_and_object(data):
    from sklearn.neighbors import KNeighborsClassifier

    X, y, _ = data
    res = run_benchmark(X, y, methods=["sklearn.tree.DecisionTreeClassifier",
                                       KNeighborsClassifier(3)],
                        protocol="paper", n_repeats=1, verbose=False)
    assert set(res.folds["method"]) == {"DecisionTreeClassifier", "KNeighborsClassifier"}
    assert (res.folds["accuracy"] > 0.7).all()
    with pytest.raises(ValueError, match="unknown method"):
        run_benchmark(X, y, methods=["no_such_method"], verbose=False)


def test_failing_fold_is_recorded_not_raised(data):
    from sklearn.base import BaseEstimator, ClassifierMixin

    class Broken(ClassifierMixin, BaseEstimator):
        def fit(self, X, y):
            raise RuntimeError("boom")

    X, y, _ = data
    res = run_benchmark(X, y, methods=[Broken(), "adaboost"], protocol="paper", n_repeats=1,
                        verbose=False)
    broken = res.folds[res.folds["method"] == "Broken"]
    assert (broken["error"] == "RuntimeError: boom").all()
    assert "Broken" not in res.summary().index.get_level_values(1)


class _FailsOnSentinel(ClassifierMixin, BaseEstimator):
    """A frame classifier that cannot be trained on the row holding a sentinel value."""

    def fit(self, X, y):
        if np.any(np.asarray(X) == SENTINEL):
            raise ValueError("sentinel in the training rows")
        self.classes_ = np.unique(y)
        self.mode_ = self.classes_[np.argmax(np.unique(y, return_counts=True)[1])]
        return self

    def predict(self, X):
        return np.full(len(X), self.mode_)


SENTINEL = 1e6


def test_errors_are_kept_per_fold(data):
    X, y, ids = data
    X = X.copy()
    X[0, 0] = SENTINEL  # row 0 is a training row of one fold of every repetition
    res = run_benchmark(X, y, ids, methods=[_FailsOnSentinel(), "adaboost"], protocol="paper",
                        n_repeats=3, verbose=False)
    mine = res.folds[res.folds["method"] == "_FailsOnSentinel"]
    failed = mine[mine["error"] != ""]
    assert len(failed) == 3 and set(failed["repeat"]) == {0, 1, 2}
    assert (failed["error"] == "ValueError: sentinel in the training rows").all()
    assert failed["accuracy"].isna().all()
    ok = mine[mine["error"] == ""]
    assert len(ok) == 3 and ok["accuracy"].notna().all() and ok["log_loss"].isna().all()
    assert res.summary().loc[("paper", "_FailsOnSentinel"), "n_folds"] == 3
    assert (res.folds.loc[res.folds["method"] == "adaboost", "error"] == "").all()


def test_memory_keeps_finished_folds_across_runs(data, tmp_path, monkeypatch):
    from skautomata.benchmark import _runner

    X, y, ids = data
    kwargs = dict(protocol="paper", n_repeats=1, verbose=False, memory=tmp_path / "store")
    first = run_benchmark(X, y, ids, methods=["adaboost", "ghmm"], **kwargs)
    calls = []
    real = _runner._run_one

    def counting(*args, **kw):
        calls.append(args[0].name)
        return real(*args, **kw)

    monkeypatch.setattr(_runner, "_run_one", counting)
    again = run_benchmark(X, y, ids, methods=["adaboost", "ghmm"], **kwargs)
    assert calls == []  # every fold read back, times included
    pd.testing.assert_frame_equal(first.folds, again.folds)
    more = run_benchmark(X, y, ids, methods=["adaboost", "ghmm", "hgb"], **kwargs)
    assert calls == ["hgb", "hgb"]  # only the new method's folds run
    pd.testing.assert_frame_equal(more.folds[more.folds["method"] != "hgb"].reset_index(drop=True),
                                  first.folds)
    other_seed = run_benchmark(X, y, ids, methods=["adaboost"], random_state=1, **kwargs)
    assert calls[2:] == ["adaboost", "adaboost"] and len(other_seed.folds) == 2


def test_a_scheduler_that_never_answers_is_an_error_within_the_deadline(monkeypatch):
    """A port that accepts the connection and then says nothing."""
    import socket
    import threading

    pytest.importorskip("distributed")
    from skautomata.benchmark import _runner

    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(4)
    accepted = []
    threading.Thread(target=lambda: accepted.append(server.accept()), daemon=True).start()
    monkeypatch.setattr(_runner, "SCHEDULER_TIMEOUT", 2)
    with pytest.raises(ConnectionError, match="no Dask scheduler answered"):
        with _runner._backend(f"tcp://127.0.0.1:{server.getsockname()[1]}"):
            pass
    server.close()
