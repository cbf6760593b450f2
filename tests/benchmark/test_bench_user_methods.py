"""--methods accepts only scikit-learn classifiers, with one line and exit code 2."""

import os

import pytest
from sklearn.ensemble import RandomForestClassifier
from sklearn.preprocessing import StandardScaler

from skautomata.benchmark import _runner, make_methods
from skautomata.cli import main
from skautomata.datasets import make_quantisation_demo


@pytest.fixture(scope="module")
def table(tmp_path_factory):
    frame = make_quantisation_demo(200, random_state=0, return_X_y=False, as_frame=True).frame
    path = tmp_path_factory.mktemp("data") / "table.csv"
    frame.to_csv(path, index=False)
    return path


@pytest.mark.parametrize("spec, message", [
    ("os.system", "'os.system' is a function, not a scikit-learn classifier"),  # patched below
    ("sklearn.preprocessing.StandardScaler", "'sklearn.preprocessing.StandardScaler' is a class, "
                                             "not a scikit-learn classifier"),
    ("sklearn.cluster.KMeans", "'sklearn.cluster.KMeans' is not a classifier"),
    ("sklearn.linear_model.LinearRegression", "is not a classifier"),
    ("sklearn.ensemble.VotingClassifier", "cannot be created without arguments"),
])
def test_cli_refuses_non_classifiers_before_any_fold(table, tmp_path, monkeypatch, capsys, spec,
                                                     message):
    called = []
    monkeypatch.setattr(os, "system", lambda *a, **k: called.append(a))
    monkeypatch.setattr(_runner, "_run_one",
                        lambda *a, **k: pytest.fail("a fold ran with a non-classifier"))
    code = main(["benchmark", "--data", str(table), "--target", "state", "--methods",
                 f"adaboost,{spec}", "--quick", "--no-scaling", "--out", str(tmp_path / "r")])
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0], err
    assert called == []  # os.system was never called


class _NotAnEstimator:
    pass


def test_objects_must_be_classifiers_too():
    with pytest.raises(ValueError, match="object StandardScaler is not a classifier"):
        make_methods([StandardScaler()])
    with pytest.raises(ValueError, match="object _NotAnEstimator is not a scikit-learn estimator"):
        make_methods([_NotAnEstimator()])


def test_classifiers_are_still_accepted():
    methods = make_methods(["sklearn.ensemble.RandomForestClassifier",
                            "sklearn.tree:DecisionTreeClassifier",
                            RandomForestClassifier(n_estimators=3)], random_state=4)
    assert [m.name for m in methods] == ["RandomForestClassifier", "DecisionTreeClassifier",
                                         "RandomForestClassifier"]
    assert methods[0].estimator.random_state == 4
