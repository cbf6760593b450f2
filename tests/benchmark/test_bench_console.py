"""The main job's console prints each kind of warning once and counts the rest."""

import warnings

from skautomata.benchmark._console import Console


def _warn(console, *messages, category=UserWarning):
    with warnings.catch_warnings():
        warnings.simplefilter("always")
        warnings.showwarning = console.showwarning
        for m in messages:
            warnings.warn(m, category, stacklevel=1)


def test_a_methods_warnings_of_one_category_are_one_line_with_a_count(capsys):
    console = Console(quiet=True)
    _warn(console,
          "selector: UncertainSelectionWarning: fold 0: 'a' leads 'b' by 0.01",
          "selector: UncertainSelectionWarning: fold 1: 'b' leads 'c' by 0.2",
          "selector: UncertainSelectionWarning: fold 2: 'a' leads 'c' by 0.03",
          "selector: ConvergenceWarning: did not converge",
          "svm_rbf: UncertainSelectionWarning: another method's is its own line")
    assert console.warnings == [
        "selector: UncertainSelectionWarning: fold 0: 'a' leads 'b' by 0.01 "
        "(and 2 more like it)",
        "selector: ConvergenceWarning: did not converge",
        "svm_rbf: UncertainSelectionWarning: another method's is its own line"]
    printed = capsys.readouterr().err.splitlines()
    assert len(printed) == 3 and all(p.startswith("skautomata benchmark: warning: ")
                                     for p in printed)


def test_other_warnings_differing_only_in_numbers_are_one():
    console = Console(quiet=True)
    _warn(console, "90% of the rows are short", "95% of the rows are short",
          "a different warning")
    assert console.warnings == ["90% of the rows are short (and 1 more like it)",
                                "a different warning"]


def test_a_solvers_advice_to_scale_is_not_repeated_for_the_scaled_svms():
    from sklearn.exceptions import ConvergenceWarning

    from skautomata.benchmark._fold import _warning_lines

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        warnings.warn("Solver terminated early (max_iter=200000).  Consider pre-processing "
                      "your data with StandardScaler or MinMaxScaler.", ConvergenceWarning,
                      stacklevel=1)
        warnings.warn("Something else. Consider a smaller grid.", UserWarning, stacklevel=1)
    assert _warning_lines(caught) == [
        "ConvergenceWarning: Solver terminated early (max_iter=200000).",
        "UserWarning: Something else. Consider a smaller grid."]
