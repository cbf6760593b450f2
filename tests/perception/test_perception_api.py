import numpy as np
import pandas as pd
import pytest
from sklearn.base import clone
from sklearn.exceptions import NotFittedError
from sklearn.model_selection import GroupKFold, KFold, cross_val_score
from sklearn.pipeline import Pipeline
from sklearn.tree import DecisionTreeClassifier
from sklearn.utils._param_validation import InvalidParameterError

from skautomata.perception import (FreeSpaceSignal, GroundPlaneSignal,
                                   LinearStructureSignal, ObstacleSignal,
                                   PerceptionSignals, VegetationPermeabilitySignal)

from perception_frames import ANGLES, MAX_RANGE, flat_ground, make_recording

ALL = [PerceptionSignals, GroundPlaneSignal, ObstacleSignal, LinearStructureSignal,
       FreeSpaceSignal, VegetationPermeabilitySignal]


@pytest.mark.parametrize("cls", ALL)
def test_clone_params_and_feature_names(cls, scene):
    est = cls()
    params = est.get_params()
    assert clone(est).get_params() == params
    with pytest.raises(NotFittedError):
        est.get_feature_names_out()
    out = est.fit_transform(scene)
    names = est.get_feature_names_out()
    assert out.shape == (len(scene), len(names))
    frame = clone(est).set_output(transform="pandas").fit_transform(scene)
    assert isinstance(frame, pd.DataFrame)
    assert list(frame.columns) == list(names)
    np.testing.assert_array_equal(frame.to_numpy(), out)


def test_combined_equals_the_single_signals(scene):
    combined = PerceptionSignals().fit_transform(scene)
    singles = np.hstack([cls().fit_transform(scene) for cls in ALL[1:]])
    np.testing.assert_array_equal(combined, singles)


def test_signal_subset_and_order(scene):
    out = PerceptionSignals(signals=["y_fs", "y_gp"]).fit(scene)
    assert list(out.get_feature_names_out()) == ["y_fs", "y_gp"]
    full = PerceptionSignals().fit_transform(scene)
    np.testing.assert_array_equal(out.transform(scene), full[:, [3, 0]])
    with pytest.raises(ValueError, match="signals"):
        PerceptionSignals(signals=["y_xx"]).fit(scene)


def test_invalid_parameters_are_rejected(scene):
    with pytest.raises(InvalidParameterError):
        PerceptionSignals(d_max=-1).fit(scene)
    with pytest.raises(InvalidParameterError):
        FreeSpaceSignal(no_return="sometimes").fit(scene)
    with pytest.raises(ValueError, match="x_range"):
        PerceptionSignals(x_range=(5, 1)).fit(scene)


def test_deterministic_and_independent_of_n_jobs_and_position(scene):
    a = PerceptionSignals(random_state=3).fit_transform(scene)
    b = PerceptionSignals(random_state=3, n_jobs=2).fit_transform(scene)
    np.testing.assert_array_equal(a, b)
    part = PerceptionSignals(random_state=3).fit(scene).transform(scene[5:9])
    np.testing.assert_array_equal(part, a[5:9])


def test_list_of_recordings_is_concatenated(scene):
    full = PerceptionSignals().fit_transform(scene)
    parts = PerceptionSignals().fit_transform([scene[:10], scene[10:]])
    np.testing.assert_array_equal(parts, full)


def test_pipeline_and_cross_validation_from_raw_frames(scene):
    pipe = Pipeline([("signals", PerceptionSignals()),
                     ("clf", DecisionTreeClassifier(random_state=0))])
    pipe.fit(scene, scene.zone)
    assert pipe.score(scene, scene.zone) == 1.0
    scores = cross_val_score(pipe, scene, scene.zone, cv=KFold(3, shuffle=True,
                                                                random_state=0))
    assert scores.shape == (3,) and scores.min() > 0.8
    grouped = cross_val_score(pipe, scene, scene.zone, groups=scene.sequence_id,
                              cv=GroupKFold(2))
    assert grouped.min() > 0.8


def test_bad_frames_give_documented_values():
    rng = np.random.default_rng(0)
    nan_cloud = flat_ground(2000, rng)
    nan_cloud[::3] = np.nan
    clouds = [np.zeros((0, 3)), flat_ground(5, rng), nan_cloud,
              np.full((100, 3), np.nan), flat_ground(2000, rng)]
    scans = np.full((5, ANGLES.size), MAX_RANGE)
    scans[2, 10:20] = np.nan
    scans[4] = np.nan
    out = PerceptionSignals().fit_transform(make_recording(scans, clouds))
    y_gp, y_o, y_ls, y_fs, y_vp = out.T
    np.testing.assert_array_equal(np.isnan(y_gp), [True, True, False, True, False])
    assert y_gp[2] > 700   # 1333 finite points over 1600 cells
    np.testing.assert_array_equal(y_o, 0)          # nothing stands above the ground
    np.testing.assert_array_equal(y_ls, 0)
    full_sector = 0.5 * MAX_RANGE**2 * 360 * np.sin(np.pi / 360)
    assert np.allclose(y_fs[[0, 1, 3]], full_sector)
    assert full_sector * 0.9 < y_fs[2] < full_sector
    assert np.isnan(y_fs[4])
    assert np.isnan(y_vp).all()                    # no returns to classify


def test_malformed_container_names_the_frame(scene):
    with pytest.raises(TypeError, match="SensorRecording"):
        PerceptionSignals().fit(scene.scans)
    with pytest.raises(TypeError, match="SensorRecording"):
        PerceptionSignals().fit([scene, "frame"])
    fitted = PerceptionSignals().fit(scene)
    broken = scene[:6]
    broken.clouds[4] = np.zeros((10, 2))
    with pytest.raises(ValueError, match="frame 4"):
        fitted.transform(broken)
    with pytest.raises(ValueError, match="frame 10"):   # counted over the list
        fitted.transform([scene[:6], broken])
    text = scene[:3]
    text.clouds[1] = np.array([["a", "b", "c"]])
    with pytest.raises(ValueError, match="frame 1"):
        fitted.transform(text)
    ragged = scene[:3]
    ragged.clouds[2] = [[1.0, 2.0, 3.0], [1.0, 2.0]]
    with pytest.raises(ValueError, match="frame 2"):
        fitted.transform(ragged)


def test_tags_describe_a_recording_input():
    tags = PerceptionSignals().__sklearn_tags__()
    assert not tags.input_tags.two_d_array
    assert tags.input_tags.allow_nan and tags.requires_fit


def test_add_moving_appends_the_motion_input(scene):
    est = PerceptionSignals(add_moving=True).set_output(transform="pandas")
    frame = est.fit_transform(scene)
    assert list(frame.columns) == ["y_gp", "y_o", "y_ls", "y_fs", "y_vp", "moving"]
    np.testing.assert_array_equal(frame["moving"], scene.moving)
    no_input = make_recording(scene.scans, scene.clouds)
    with pytest.raises(ValueError, match="moving"):
        est.transform(no_input)


def test_raw_frames_to_automaton_pipeline():
    """Raw sensors -> signals -> optimised quantiser -> stochastic automaton."""
    from sklearn.compose import ColumnTransformer

    from skautomata.automaton import StochasticAutomatonClassifier
    from skautomata.datasets import simulate_orchard_tour
    from skautomata.perception import SIGNAL_NAMES
    from skautomata.quantisation import OptimisedQuantiser

    train = simulate_orchard_tour(random_state=1, n_frames=300, n_cloud_points=1200)
    test = simulate_orchard_tour(random_state=2, n_frames=300, n_cloud_points=1200)
    quantise = ColumnTransformer([("q", OptimisedQuantiser(), list(SIGNAL_NAMES))],
                                 remainder="passthrough", verbose_feature_names_out=False)
    pipe = Pipeline([
        ("signals", PerceptionSignals(add_moving=True).set_output(transform="pandas")),
        ("quantise", quantise.set_output(transform="pandas")),
        ("automaton", StochasticAutomatonClassifier(input_features=["moving"])),
    ])
    pipe.fit(train, train.zone)
    chance = np.bincount(test.zone).max() / len(test)
    assert pipe.score(test, test.zone) > chance


def test_grid_search_over_a_perception_parameter(scene):
    from sklearn.model_selection import GridSearchCV
    pipe = Pipeline([("signals", PerceptionSignals(signals=["y_o", "y_fs"])),
                     ("clf", DecisionTreeClassifier(random_state=0))])
    search = GridSearchCV(pipe, {"signals__d_max": [0.15, 0.3]}, cv=KFold(2))
    search.fit(scene, scene.zone)
    assert search.best_estimator_.named_steps["signals"].d_max in (0.15, 0.3)
    assert search.best_score_ > 0.8
