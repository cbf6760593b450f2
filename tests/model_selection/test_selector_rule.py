"""The selector keeps its reference unless another candidate is clearly better, and says when
the held-out folds cannot tell: on constructed score tables against the rule written out here,
and on one real fit."""

import warnings

import numpy as np
import pytest
from sklearn.linear_model import LogisticRegression
from sklearn.pipeline import make_pipeline

from skautomata import OptimisedQuantiser, StochasticAutomatonClassifier
from skautomata.model_selection import SequenceModelSelector, UncertainSelectionWarning
from skautomata.model_selection._selector import choose_candidate


def _clearly_better(reference_folds, candidate_folds):
    """A lower mean log-loss by more than one standard error of the per-fold differences."""
    gain = np.asarray(reference_folds) - np.asarray(candidate_folds)
    return gain.mean() > gain.std(ddof=1) / np.sqrt(gain.size)


def _expected(losses, reference):
    """The rule and the doubt, written out: (chosen, lead within the spread, winner changes)."""
    means = losses.mean(axis=1)
    best = int(np.argmin(means))
    chosen = best if best != reference and _clearly_better(losses[reference], losses[best]) \
        else reference
    rival = min((c for c in range(len(losses)) if c != chosen), key=lambda c: means[c])
    within = not (means[chosen] < means[rival] and _clearly_better(losses[rival],
                                                                   losses[chosen]))
    changes = len(set(np.argmin(losses, axis=0).tolist())) > 1
    return chosen, within, changes


def test_a_lead_within_the_spread_keeps_the_reference_and_says_so():
    losses = np.array([[0.50, 0.60, 0.55],      # the reference
                       [0.30, 0.70, 0.60]])     # a lower mean, but the folds disagree
    chosen, doubt = choose_candidate(losses, 0, ["simple", "fancy"])
    assert chosen == 0
    assert "within one standard error" in doubt and "changes from fold to fold" in doubt


def test_a_clearly_better_candidate_wins_without_a_warning():
    losses = np.array([[0.50, 0.60, 0.55], [0.40, 0.50, 0.45], [0.45, 0.58, 0.50]])
    assert choose_candidate(losses, 0) == (1, None)


def test_a_clear_winner_whose_rival_changes_places_with_it_is_in_doubt():
    """The winner beats the reference clearly, but not the runner-up, which wins one fold."""
    losses = np.array([[0.80, 0.90, 0.85], [0.40, 0.50, 0.45], [0.42, 0.48, 0.47]])
    chosen, doubt = choose_candidate(losses, 0, ["a", "b", "c"])
    assert chosen == 1
    assert "'b' over 'c'" in doubt and "fold 1: 'c'" in doubt


@pytest.mark.parametrize("seed", range(200))
def test_random_tables_follow_the_rule(seed):
    rng = np.random.default_rng(seed)
    n_candidates, n_folds = rng.integers(2, 5), rng.integers(2, 6)
    losses = rng.normal(1.0, 0.1, (n_candidates, 1)) + rng.normal(0, 0.05, (n_candidates,
                                                                            n_folds))
    reference = int(rng.integers(n_candidates))
    chosen, doubt = choose_candidate(losses, reference)
    want, within, changes = _expected(losses, reference)
    assert chosen == want
    assert (doubt is not None) == (within or changes)
    assert (doubt is not None and "within one standard error" in doubt) == within
    assert (doubt is not None and "changes from fold to fold" in doubt) == changes
    least, _ = choose_candidate(losses, None)
    assert least == int(np.argmin(losses.mean(axis=1)))


def test_a_candidate_that_could_not_be_scored_is_never_chosen_nor_a_rival():
    losses = np.array([[np.nan, 0.2, 0.3], [0.50, 0.60, 0.55], [0.40, 0.50, 0.45]])
    chosen, doubt = choose_candidate(losses, 0)          # the reference failed
    assert chosen == 2 and doubt is None


@pytest.fixture(scope="module")
def noisy():
    rng = np.random.default_rng(5)
    y = np.repeat(rng.integers(0, 3, 80), 15)
    X = rng.normal(y, 0.8)[:, None]
    y = np.where(rng.random(len(y)) < 0.25, rng.integers(0, 3, len(y)), y)
    return X, y, np.repeat(np.arange(8), 150)


def test_a_real_fit_chooses_by_the_rule_on_its_own_fold_scores(noisy):
    X, y, ids = noisy
    candidates = {"automaton": make_pipeline(OptimisedQuantiser(),
                                             StochasticAutomatonClassifier(output_weight=0.5)),
                  "logistic": LogisticRegression()}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        selector = SequenceModelSelector(candidates, cv=4).fit(X, y, sequence_ids=ids)
    results = selector.cv_results_
    losses = -np.array([results[f"split{f}_test_score"] for f in range(4)]).T
    chosen, within, changes = _expected(losses, 0)
    assert selector.best_name_ == list(candidates)[chosen]
    assert selector.reference_name_ == "automaton"
    doubts = [w for w in caught if issubclass(w.category, UncertainSelectionWarning)]
    assert len(doubts) == int(within or changes)
    least = SequenceModelSelector(candidates, cv=4, reference=None).fit(X, y, sequence_ids=ids)
    assert least.best_name_ == results["candidate"][np.argmax(results["mean_test_score"])]
    named = SequenceModelSelector(candidates, cv=4, reference="logistic")
    assert named.fit(X, y, sequence_ids=ids).reference_name_ == "logistic"
    with pytest.raises(ValueError, match="reference='tree'"):
        SequenceModelSelector(candidates, reference="tree").fit(X, y, sequence_ids=ids)
