"""Every Python example of the getting-started page and the user guide runs on its own, in a
fresh namespace, as pasted; the claims the text makes next to an example hold."""

import re
import textwrap

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")

from checkout import require  # noqa: E402

DOCS = require("docs")
PAGES = [DOCS / "getting_started.rst", DOCS / "install.rst", DOCS / "which_model.rst",
         *sorted((DOCS / "user_guide").glob("*.rst"))]
_DIRECTIVE = re.compile(r"^(\s*)\.\. code-block:: python\s*$")


def python_blocks(text):
    """The bodies of the ``.. code-block:: python`` directives of an rst text, dedented."""
    lines = text.splitlines()
    blocks, i = [], 0
    while i < len(lines):
        match = _DIRECTIVE.match(lines[i])
        i += 1
        if not match:
            continue
        indent = len(match.group(1))
        while i < len(lines) and lines[i].strip().startswith(":"):  # directive options
            i += 1
        body = []
        while i < len(lines) and (not lines[i].strip()
                                  or len(lines[i]) - len(lines[i].lstrip()) > indent):
            body.append(lines[i])
            i += 1
        blocks.append(textwrap.dedent("\n".join(body)).strip() + "\n")
    return blocks


BLOCKS = {f"{page.relative_to(DOCS).as_posix()}:{k}": block
          for page in PAGES for k, block in enumerate(python_blocks(page.read_text()))}


def test_the_extractor_reads_rst_blocks():
    text = ("Intro\n\n.. code-block:: python\n   :caption: x\n\n   a = 1\n\n   b = a + 1\n"
            "\nAfter.\n\n.. code-block:: bash\n\n   ls\n\n  .. code-block:: python\n\n"
            "     c = 3\n")
    assert python_blocks(text) == ["a = 1\n\nb = a + 1\n", "c = 3\n"]


def test_there_are_examples_on_every_page():
    assert len(PAGES) >= 10
    pages_with_code = {name.split(":")[0] for name in BLOCKS}
    for page in ("getting_started.rst", "user_guide/quantisation.rst",
                 "user_guide/automaton.rst", "user_guide/sequences.rst",
                 "user_guide/robot.rst"):
        assert page in pages_with_code


def _first_model(ns):
    model, X, y = ns["model"], ns["X"], ns["y"]
    proba = ns["proba"]
    assert proba.shape == (1000, 3)
    np.testing.assert_allclose(proba.sum(axis=1), 1)
    assert model.score(X[2000:], y[2000:]) > 0.95
    assert (model[0].n_levels_ < 28).all()
    # causal: the belief at a step does not depend on the rows after it
    np.testing.assert_allclose(model.predict_proba(X[2000:2100]), proba[:100])


def _levels_alone(ns):
    score = ns["model"].score(ns["X"][2000:], ns["y"][2000:])
    assert max(ns["alone"]) + 0.1 < score
    np.testing.assert_allclose(ns["alone"], [0.793, 0.645], atol=5e-4)


def _quantiser(ns):
    q = ns["quantiser"]
    assert [len(e) - 1 for e in q.initial_bin_edges_] == [28, 28]
    assert (q.n_levels_ < 28).all()
    for posteriors in q.level_posteriors_:
        np.testing.assert_allclose(posteriors.sum(axis=1), 1)


def _orchard(ns):
    held_out = ns["data"].target[~ns["train"]]
    assert (ns["result"].state == held_out).mean() > 0.85
    still = ns["automaton"].transition_matrix_[0]
    np.testing.assert_array_equal(still, np.eye(len(still)))


def _over_hgb(ns):
    data, test = ns["data"], ns["test"]
    assert ns["over_hgb"].score(ns["X"][test], data.target[test]) > ns["frame_by_frame"]


def _cross_validation(ns):
    # negative held-out log-loss per fold, scored per sequence
    assert ns["scores"].shape == (3,) and -0.6 < ns["scores"].mean() < 0
    assert ns["search"].best_params_["stochasticautomatonclassifier__output_model"] in (
        "joint", "independent")


def _selector(ns):
    selector, train = ns["selector"], ns["train"]
    results = selector.cv_results_
    assert list(results["candidate"]) == ["paper_joint", "paper_independent", "over_logistic"]
    # the choice is the candidate of least held-out log-loss
    assert selector.best_name_ == results["candidate"][np.argmax(results["mean_test_score"])]
    assert selector.best_name_ == "paper_joint"
    assert selector.score(ns["X"][~train], ns["y"][~train]) > 0.9


def _which_model(ns):
    selector, train = ns["selector"], ns["train"]
    results = selector.cv_results_
    names = list(results["candidate"])
    folds = sorted(k for k in results if k.startswith("split") and k.endswith("_test_score"))
    scores = np.array([[results[k][i] for k in folds] for i in range(len(names))])
    # the reference (the first candidate) is kept unless another's lead over it is more than
    # one standard error of the per-fold differences
    best = int(np.argmax(scores.mean(axis=1)))
    lead = scores[best] - scores[0]
    clearly_better = lead.mean() > lead.std(ddof=1) / np.sqrt(len(folds))
    assert selector.best_name_ == (names[best] if clearly_better else names[0])
    assert selector.best_name_ == "paper_joint"          # "On the orchard it is the selector's"
    assert selector.score(ns["X"][~train], ns["y"][~train]) > 0.9


def _diagnosis(ns):
    result, followed = ns["result"], ns["followed"]
    assert result.flag[:1000].sum() == 7            # healthy part of the held-out tour
    first = result.onsets[result.onsets >= 1000]
    assert first.size and first[0] == 1147           # the stuck ground plane, 147 frames later
    assert followed.progress[-1] == len(ns["plan"]) - 1


def _observer(ns):
    X, pipe = ns["X"], ns["pipe"]
    np.testing.assert_allclose(ns["beliefs"], pipe.predict_proba(X[2000:2010]))
    np.testing.assert_allclose(ns["load_model"](ns["path"]).update(X[2000]),
                               pipe.predict_proba(X[2000:2001])[0])


def _simulated_tour(ns):
    rec = ns["rec"]
    assert len(rec) == 300 and rec.scans.shape == (300, 181)
    assert set(rec.zone.tolist()) == {1, 2, 3, 4}


def _signals(ns):
    m = ns["medians"]
    assert m.loc[3, "y_gp"] < m.loc[1, "y_gp"] and m.loc[3, "y_o"] > m.loc[1, "y_o"]
    assert m.loc[3, "y_fs"] < m.loc[1, "y_fs"]
    assert m.loc[4, "y_fs"] > 0.9 * m.loc[1, "y_fs"]  # aliasing of open field and sparse rows


def _real_data(ns):
    assert ns["walls"].data.shape == (5456, 24) and len(ns["walls"].target_names) == 4
    assert ns["rooms"].data.shape == (8143, 5)


def _plots(ns):
    assert ns["reliability"].counts.sum() == 1000


# a text found in exactly one block -> the claims the page makes about that block
CLAIMS = {
    "print(model[0].binning_table(0))": _first_model,
    "alone = [": _levels_alone,
    "quantiser = OptimisedQuantiser().fit(X, y)": _quantiser,
    "automaton.filter(": _orchard,
    "over_hgb = StochasticAutomatonClassifier(": _over_hgb,
    "cross_val_score(": _cross_validation,
    "SequenceModelSelector(candidates)": _selector,
    'SequenceModelSelector(candidates, reference="first")': _which_model,
    "ConsistencyMonitor(model": _diagnosis,
    "RecursiveObserver(pipe)": _observer,
    "ax = plot_orchard_tour(rec)": _simulated_tour,
    "PerceptionSignals()": _signals,
    "load_wall_following()": _real_data,
    "ReliabilityDisplay.from_estimator(": _plots,
}


def _claims_of(name):
    return [check for text, check in CLAIMS.items() if text in BLOCKS[name]]


def test_every_claim_has_its_block():
    for text in CLAIMS:
        hits = [name for name, block in BLOCKS.items() if text in block]
        assert len(hits) == 1, f"expected one docs block with {text!r}, found {hits}"


@pytest.mark.parametrize("name", list(BLOCKS))
def test_block_runs_alone(name):
    import matplotlib.pyplot as plt

    namespace = {"__name__": "__docs__"}
    try:
        exec(compile(BLOCKS[name], f"docs/{name}", "exec"), namespace)
        for check in _claims_of(name):
            check(namespace)
    finally:
        plt.close("all")
