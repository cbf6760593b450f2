"""The displays of skautomata.plotting: they render, keep their objects, and draw the inputs."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.colors import to_rgba  # noqa: E402
from scipy.stats import gaussian_kde  # noqa: E402
from sklearn.linear_model import LogisticRegression  # noqa: E402
from sklearn.pipeline import make_pipeline  # noqa: E402

from skautomata import (ImpossibleObservationWarning, OptimisedQuantiser,  # noqa: E402
                        StochasticAutomatonClassifier)
from skautomata.benchmark import expected_calibration_error  # noqa: E402
from skautomata.datasets import (load_orchard_signals, make_quantisation_demo,  # noqa: E402
                                 simulate_orchard_tour)
from skautomata.inference import plot_belief  # noqa: E402
from skautomata.automaton import JointOutputModel  # noqa: E402
from skautomata.plotting import (AutomatonGraphDisplay, BeliefDisplay,  # noqa: E402
                                 QuantisationDisplay, ReliabilityDisplay,
                                 SignalDensityDisplay)
from skautomata.quantisation import plot_quantisation  # noqa: E402


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


@pytest.fixture(scope="module")
def demo():
    X, y = make_quantisation_demo(1500, random_state=0)
    quantiser = OptimisedQuantiser().fit(X, y)
    return X, y, quantiser


@pytest.fixture(scope="module")
def orchard():
    return load_orchard_signals(as_frame=True)


def saved(figure, tmp_path, name):
    path = tmp_path / f"{name}.png"
    figure.savefig(path)
    assert path.stat().st_size > 5000
    return path


# ---------------------------------------------------------------- quantisation
@pytest.mark.parametrize("j", [0, 1])
def test_quantisation_levels_draw_the_fitted_edges(demo, tmp_path, j):
    _, _, q = demo
    disp = QuantisationDisplay.from_estimator(q, j, kind="levels")
    assert disp.ax_.figure is disp.figure_ and disp.kind == "levels"
    drawn = [line.get_xdata()[0] for line in disp.edge_lines_]
    np.testing.assert_array_equal(drawn, q.bin_edges_[j][1:-1])
    # one shaded span per merged level, in the colour of its dominant class
    assert len(disp.spans_) == q.n_levels_[j] == len(disp.texts_)
    for span, text, dominant in zip(disp.spans_, disp.texts_, q.level_classes_[j]):
        z = int(np.flatnonzero(q.classes_ == dominant)[0])
        assert span.get_facecolor()[:3] == to_rgba(f"C{z}")[:3]
        assert text.get_text() == str(dominant)
    # the curves are the quantiser's KDEs
    for z, line in enumerate(disp.lines_):
        np.testing.assert_allclose(line.get_ydata(), q.densities_[j][z].pdf_at(disp.x))
    saved(disp.figure_, tmp_path, f"levels_{j}")


def test_quantisation_cdf_draws_initial_edges_and_grid(demo, tmp_path):
    _, _, q = demo
    disp = QuantisationDisplay.from_estimator(q, 1, kind="cdf")
    drawn = [line.get_xdata()[0] for line in disp.edge_lines_]
    np.testing.assert_array_equal(drawn, q.initial_bin_edges_[1][1:-1])
    assert len(disp.spans_) == len(q.initial_bin_edges_[1]) - 1
    horizontal = [ln for ln in disp.ax_.get_lines() if np.ptp(ln.get_ydata()) == 0
                  and ln not in disp.lines_]
    assert sorted(ln.get_ydata()[0] for ln in horizontal) == pytest.approx(q._probability_grid())
    for z, line in enumerate(disp.lines_):
        np.testing.assert_allclose(line.get_ydata(), q.densities_[1][z].cdf_at(disp.x))
    # plot() again without shading, on given axes
    fig, ax = plt.subplots()
    assert disp.plot(ax=ax, kind="levels", shade=False).ax_ is ax and disp.spans_ == []
    saved(disp.figure_, tmp_path, "cdf")
    with pytest.raises(ValueError, match="kind must be"):
        disp.plot(kind="histogram")


def test_plot_quantisation_is_the_display(demo):
    _, _, q = demo
    fig, (a, b) = plt.subplots(1, 2)
    assert plot_quantisation(q, 0, kind="cdf", ax=a) is a
    QuantisationDisplay.from_estimator(q, 0, kind="cdf", ax=b)
    assert len(a.get_lines()) == len(b.get_lines()) and len(a.patches) == len(b.patches)


# ---------------------------------------------------------------- belief
def _strict_model(demo):
    """An automaton that cannot leave a state: recoveries on the test data."""
    X, y, q = demo
    levels = q.transform(X)
    strict = StochasticAutomatonClassifier(
        transition_mask=np.eye(3, dtype=bool), transition_bias=0.0,
        output_model=JointOutputModel(pseudocount=0.0, smoothing=0.0))
    with pytest.warns(UserWarning):
        strict.fit(levels, y)
    return make_pipeline(q, strict)


def test_belief_from_estimator_marks_truth_doubt_and_recoveries(demo, tmp_path):
    X, y, _ = demo
    model = _strict_model(demo)
    X_test, y_test = make_quantisation_demo(400, random_state=3)
    with pytest.warns(ImpossibleObservationWarning):
        disp = BeliefDisplay.from_estimator(model, X_test, y_test, threshold=0.9)
    with pytest.warns(ImpossibleObservationWarning):
        result = model[-1].filter(model[0].transform(X_test))
    np.testing.assert_allclose(disp.proba, result.proba)
    assert result.recovered.any()
    np.testing.assert_array_equal(disp.recovered, result.recovered)
    # one red line per recovery row, at its time
    segments = disp.recovered_lines_.get_segments()
    assert [s[0][0] for s in segments] == np.flatnonzero(result.recovered).tolist()
    # the truth band covers every sample once, in the colour of the true state
    covered = np.zeros(len(y_test))
    for z, band in enumerate(disp.truth_band_):
        for path in band.get_paths():
            left, right = path.vertices[:, 0].min(), path.vertices[:, 0].max()
            covered[int(round(left)):int(round(right))] += 1
            assert (y_test[int(round(left)):int(round(right))] == disp.classes[z]).all()
    np.testing.assert_array_equal(covered, 1)
    # the doubt band covers exactly the rows with confidence below the threshold
    doubt = np.zeros(len(y_test), dtype=bool)
    for path in disp.doubt_band_.get_paths():
        doubt[int(round(path.vertices[:, 0].min())):int(round(path.vertices[:, 0].max()))] = True
    np.testing.assert_array_equal(doubt, result.confidence < 0.9)
    assert disp.ax_.get_ylabel() == "P(state | past)" and disp.map_ax_ is None
    assert len(disp.stack_) == 3
    labels = [t.get_text() for t in disp.ax_.get_legend().get_texts()]
    assert "true state (top band)" in labels and "observer recovered" in labels
    saved(disp.figure_, tmp_path, "belief")


def test_belief_on_the_tour_map(tmp_path):
    rec = simulate_orchard_tour(random_state=0, n_frames=60, n_cloud_points=100)
    rng = np.random.default_rng(0)
    proba = rng.dirichlet(np.ones(4), size=len(rec))
    disp = BeliefDisplay.from_predictions(proba, [1, 2, 3, 4], y_true=rec.zone,
                                          xy=rec.pose[:, :2], world=rec.meta["world"])
    assert disp.map_ax_ is not None and disp.map_ax_ is not disp.ax_
    assert disp.figure_ is disp.map_ax_.figure
    drawn = np.concatenate([p.get_offsets() for p in disp.path_])
    assert len(drawn) == len(rec)
    for path in disp.path_:
        state = int(path.get_label().split()[-1])
        np.testing.assert_allclose(path.get_offsets(), rec.pose[disp.state == state, :2])
    saved(disp.figure_, tmp_path, "belief_map")


def test_plot_belief_is_the_display_and_validates():
    proba = np.array([[0.9, 0.1], [0.4, 0.6], [0.5, 0.5]])
    ax = plot_belief(proba, ["a", "b"], y_true=["a", "b", "b"])
    assert ax.get_ylabel() == "P(state | past)"
    assert len(ax.collections) >= 2 + 2 + 1        # stack, truth band, doubt band
    with pytest.raises(ValueError, match="proba must have shape"):
        BeliefDisplay.from_predictions(np.ones((3, 2)), ["a", "b", "c"])
    with pytest.raises(ValueError, match="y_true must have shape"):
        BeliefDisplay(proba, ["a", "b"], y_true=["a"])
    with pytest.raises(ValueError, match="xy must have 3 rows"):
        BeliefDisplay(proba, ["a", "b"], xy=np.zeros((2, 2)))


# ---------------------------------------------------------------- automaton graph
def test_graph_arrows_follow_the_transition_matrix(tmp_path):
    rng = np.random.default_rng(0)
    n = 1200
    y = np.repeat(rng.integers(0, 3, size=n // 40), 40)
    moving = (rng.random(n) < 0.7).astype(int)
    y[1:][moving[1:] == 0] = y[:-1][moving[1:] == 0]        # standing still: same state
    X = np.column_stack([moving, (y + rng.integers(0, 2, size=n)) % 3])
    mask = np.stack([np.eye(3, dtype=bool), np.ones((3, 3), bool)])
    model = StochasticAutomatonClassifier(input_features=[0], transition_mask=mask).fit(X, y)
    T = model.transition_matrix_
    disp = AutomatonGraphDisplay.from_estimator(model, threshold=1e-3, min_width=1.0,
                                                max_width=5.0)
    assert [ax.get_title() for ax in disp.axes_] == ["x0 = 0", "x0 = 1"]
    assert disp.ax_ is disp.axes_[0] and disp.figure_ is disp.ax_.figure
    drawn = T >= 1e-3
    assert set(disp.arrows_) == {tuple(k) for k in np.argwhere(drawn)}
    np.testing.assert_allclose(disp.widths_[drawn], 1.0 + 4.0 * T[drawn])
    np.testing.assert_array_equal(disp.widths_[~drawn], 0)
    for (v, i, j), patch in disp.arrows_.items():
        assert patch.get_linewidth() == pytest.approx(1.0 + 4.0 * T[v, i, j])
        assert disp.labels_[(v, i, j)].get_text() == f"{T[v, i, j]:.3g}"
    # standing still forbids a change: no arrow between states under input 0
    assert not any(v == 0 and i != j for v, i, j in disp.arrows_)
    assert len(disp.nodes_) == 2 and len(disp.nodes_[0]) == 3
    saved(disp.figure_, tmp_path, "graph")
    one = AutomatonGraphDisplay.from_estimator(make_pipeline(OptimisedQuantiser(), model)
                                               .fit(X, y), inputs=[1])
    assert len(one.axes_) == 1 and one.ax_.get_title() == "x0 = 1"
    with pytest.raises(ValueError, match="transition_matrix must have shape"):
        AutomatonGraphDisplay(np.ones((2, 3, 2)), [0, 1, 2])


# ---------------------------------------------------------------- reliability
def test_reliability_bins_by_hand(tmp_path):
    y = np.array(["a", "b", "c", "a", "b", "c"])
    proba = np.array([[0.95, 0.03, 0.02],    # conf 0.95 right   -> bin (0.75, 1]
                      [0.10, 0.80, 0.10],    # conf 0.80 right   -> bin (0.75, 1]
                      [0.70, 0.20, 0.10],    # conf 0.70 wrong   -> bin (0.5, 0.75]
                      [0.40, 0.35, 0.25],    # conf 0.40 right   -> bin (0.25, 0.5]
                      [0.50, 0.45, 0.05],    # conf 0.50 wrong   -> bin (0.25, 0.5]
                      [0.20, 0.20, 0.60]])   # conf 0.60 right   -> bin (0.5, 0.75]
    disp = ReliabilityDisplay.from_predictions(y, proba, ["a", "b", "c"], n_bins=4,
                                               name="observer")
    np.testing.assert_array_equal(disp.bin_edges, [0, 0.25, 0.5, 0.75, 1])
    np.testing.assert_array_equal(disp.counts, [[0, 2, 2, 2]])
    np.testing.assert_allclose(disp.accuracy, [[np.nan, 0.5, 0.5, 1.0]])
    np.testing.assert_allclose(disp.confidence, [[np.nan, 0.45, 0.65, 0.875]])
    by_hand = (2 * abs(0.5 - 0.45) + 2 * abs(0.5 - 0.65) + 2 * abs(1 - 0.875)) / 6
    assert disp.ece[0] == pytest.approx(by_hand)
    assert disp.ece[0] == pytest.approx(expected_calibration_error(y, proba, ["a", "b", "c"],
                                                                   n_bins=4))
    (line,) = disp.lines_
    np.testing.assert_allclose(line.get_xdata(), [0.45, 0.65, 0.875])
    np.testing.assert_allclose(line.get_ydata(), [0.5, 0.5, 1.0])
    assert line.get_label() == f"observer (ECE {by_hand:.3f})"
    np.testing.assert_array_equal(disp.count_lines_[0].get_data().values, [0, 2, 2, 2])
    assert disp.count_ax_ is not None and disp.figure_ is disp.ax_.figure
    saved(disp.figure_, tmp_path, "reliability")


def test_reliability_compares_models(demo, tmp_path):
    X, y, q = demo
    X_test, y_test = make_quantisation_demo(600, random_state=5)
    automaton = make_pipeline(q, StochasticAutomatonClassifier()).fit(X, y)
    frame = make_pipeline(OptimisedQuantiser(encode="posterior"), LogisticRegression()).fit(X, y)
    disp = ReliabilityDisplay.from_predictions(
        y_test, {"automaton": automaton.predict_proba(X_test),
                 "frame by frame": frame.predict_proba(X_test)}, automaton.classes_)
    assert disp.names == ["automaton", "frame by frame"] and len(disp.lines_) == 2
    assert disp.counts.sum(axis=1).tolist() == [600, 600]
    assert [c.get_edgecolor() for c in disp.count_lines_] == \
        [to_rgba(line.get_color()) for line in disp.lines_]
    saved(disp.figure_, tmp_path, "reliability_two")
    # from_estimator, with sequence ids, drawn onto given axes (no count panel)
    fig, ax = plt.subplots()
    ids = np.repeat([0, 1], 300)
    one = ReliabilityDisplay.from_estimator(automaton, X_test, y_test, sequence_ids=ids, ax=ax)
    assert one.ax_ is ax and one.count_ax_ is None
    assert one.names == ["StochasticAutomatonClassifier"]
    expected = ReliabilityDisplay.from_predictions(
        y_test, automaton.predict_proba(X_test, sequence_ids=ids), automaton.classes_)
    np.testing.assert_allclose(one.accuracy, expected.accuracy)
    with pytest.raises(ValueError, match="must have shape"):
        ReliabilityDisplay.from_predictions(y_test, np.ones((3, 3)), [0, 1, 2])


# ---------------------------------------------------------------- signal densities
def test_signal_density_from_orchard_table(orchard, tmp_path):
    data = orchard
    disp = SignalDensityDisplay.from_data(data.data, data.target, class_names=data.target_names)
    assert disp.signals == list(data.feature_names) and len(disp.axes_) == 5
    share = data.data.isna().groupby(data.target).mean().T.to_numpy()
    np.testing.assert_allclose(disp.nan_share, share)
    np.testing.assert_allclose(disp.nan_overall, data.data.isna().mean().to_numpy())
    assert disp.axes_[4].get_title() == \
        f"y_vp ({100 * data.data['y_vp'].isna().mean():.0f} % NaN)"
    assert disp.axes_[0].get_title() == "y_gp"
    legend = [t.get_text() for t in disp.axes_[4].get_legend().get_texts()]
    assert legend[0] == f"1 open field ({100 * share[4, 0]:.0f} % NaN)"
    for name in disp.signals:
        assert len(disp.lines_[name]) == 4
        for zone, line in zip([1, 2, 3, 4], disp.lines_[name]):   # scipy's KDE of the zone
            values = data.data.loc[data.target == zone, name].dropna().to_numpy()
            np.testing.assert_allclose(line.get_ydata(), gaussian_kde(values)(line.get_xdata()))
    assert disp.edge_lines_ == {name: [] for name in disp.signals}
    saved(disp.figure_, tmp_path, "signals")


def test_signal_density_with_quantiser_levels(orchard, tmp_path):
    data = orchard
    train = data.sequence_id != 0
    q = OptimisedQuantiser().fit(data.data[train], data.target[train])
    fig, axes = plt.subplots(1, 5, figsize=(20, 3))
    disp = SignalDensityDisplay.from_estimator(q, data.data[~train], data.target[~train],
                                               axes=axes)
    assert disp.figure_ is fig and list(disp.axes_) == list(axes)
    for j, name in enumerate(q.feature_names_in_):
        drawn = [line.get_xdata()[0] for line in disp.edge_lines_[name]]
        np.testing.assert_array_equal(drawn, q.bin_edges_[j][1:-1])
    saved(fig, tmp_path, "signals_levels")
    plain = SignalDensityDisplay.from_data(np.column_stack([np.arange(10.0), np.ones(10)]),
                                           np.repeat([0, 1], 5))
    assert plain.signals == ["x0", "x1"]                      # a constant column still draws
    assert np.isfinite(plain.densities["x1"]).all()
    with pytest.raises(ValueError, match="needs 5 axes"):
        SignalDensityDisplay.from_data(data.data, data.target, axes=axes[:2])


# ---------------------------------------------------------------- docstrings
@pytest.mark.parametrize("name", [
    "skautomata.plotting._quantisation", "skautomata.plotting._belief",
    "skautomata.plotting._graph",
    "skautomata.plotting._reliability", "skautomata.plotting._signals",
    "skautomata.quantisation.plotting", "skautomata.inference.plotting"])
def test_examples_run(name):
    import doctest
    import importlib

    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0 and result.failed == 0
