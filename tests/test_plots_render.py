"""The pictures render: saved as PNG in the test's temp dir and non-empty."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from skautomata import OptimisedQuantiser, StochasticAutomatonClassifier  # noqa: E402
from skautomata.datasets import make_quantisation_demo  # noqa: E402
from skautomata.inference import plot_belief  # noqa: E402
from skautomata.quantisation import plot_quantisation  # noqa: E402


@pytest.mark.parametrize("kind", ["cdf", "levels"])
def test_quantisation_figures(tmp_path, kind):
    X, y = make_quantisation_demo(800, random_state=0)
    q = OptimisedQuantiser().fit(X, y)
    fig, axes = plt.subplots(1, 2, figsize=(10, 3))
    for j, ax in enumerate(axes):
        plot_quantisation(q, j, kind=kind, ax=ax)
    lines = axes[0].get_lines()
    expected = (len(q.initial_bin_edges_[0]) - 2 if kind == "cdf" else q.n_levels_[0] - 1)
    dotted = [ln for ln in lines if ln.get_linestyle() == ":"]
    assert len(dotted) == expected
    path = tmp_path / f"quantisation_{kind}.png"
    fig.savefig(path)
    plt.close(fig)
    assert path.stat().st_size > 5000
    with pytest.raises(ValueError, match="kind must be"):
        plot_quantisation(q, 0, kind="histogram")


def test_belief_figure(tmp_path):
    X, y = make_quantisation_demo(600, random_state=1)
    model = StochasticAutomatonClassifier().fit(OptimisedQuantiser().fit(X, y).transform(X), y)
    Xq = OptimisedQuantiser().fit(X, y).transform(X)
    ax = plot_belief(model.predict_proba(Xq), model.classes_, y_true=y)
    path = tmp_path / "belief.png"
    ax.figure.savefig(path)
    plt.close(ax.figure)
    assert path.stat().st_size > 5000
    with pytest.raises(ValueError, match="proba must have shape"):
        plot_belief(np.ones((3, 2)), ["a", "b", "c"])
