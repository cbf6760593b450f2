import numpy as np
import pytest

from skautomata.datasets._recording import HIT_STRUCTURE
from skautomata.perception import (DEFAULT_MODELS, VegetationPermeabilitySignal,
                                   saliency_features)

from perception_frames import ANGLES, MAX_RANGE, foliage_scan, make_recording, wall_scan


def _features(scan):
    return saliency_features(scan, ANGLES, MAX_RANGE, radius=0.5,
                             min_neighbours=5)


def test_wall_saliency_is_linear():
    f = _features(wall_scan(4.0, noise=0.005))
    ok = ~np.isnan(f).any(axis=1)
    assert ok.sum() > 100
    # l2 / l1 is tiny and sqrt(l2) is at the laser noise
    assert np.median(f[ok, 0]) < -2 and np.median(f[ok, 1]) < -1.8


def test_foliage_scatter_classifies_as_permeable(rng):
    shares = []
    for _ in range(5):
        scan, _ = foliage_scan(rng)
        rec = make_recording(scan[None], [np.zeros((0, 3))])
        shares.append(VegetationPermeabilitySignal().fit_transform(rec)[0, 0])
    assert np.median(shares) > 0.7


def test_wall_classifies_as_solid(rng):
    rec = make_recording(np.stack([wall_scan(d, rng=rng) for d in (2.0, 4.0, 6.0)]),
                         [np.zeros((0, 3))] * 3)
    out = VegetationPermeabilitySignal().fit_transform(rec)[:, 0]
    assert np.all(out < 0.1)


def test_no_returns_give_nan_share_and_zero_count():
    rec = make_recording(np.full((1, ANGLES.size), MAX_RANGE), [np.zeros((0, 3))])
    assert np.isnan(VegetationPermeabilitySignal().fit_transform(rec)[0, 0])
    assert VegetationPermeabilitySignal(summary="count").fit_transform(rec)[0, 0] == 0


def test_class_models_are_fitted_from_labels(scene):
    est = VegetationPermeabilitySignal().fit(scene)
    assert est.class_models_.source == "labels"
    # foliage is more scattered than solid returns in both features
    assert np.all(est.class_models_.means[1] > est.class_models_.means[0])
    out = est.transform(scene)[:, 0]
    zone = scene.zone
    assert np.nanmedian(out[zone == 3]) > 0.5 > np.nanmedian(out[zone == 2])


def test_class_model_modes(scene):
    unlabelled = make_recording(scene.scans, scene.clouds)
    assert VegetationPermeabilitySignal().fit(unlabelled).class_models_ is DEFAULT_MODELS
    assert VegetationPermeabilitySignal(class_models="default").fit(
        scene).class_models_ is DEFAULT_MODELS
    with pytest.raises(ValueError, match="scan_labels"):
        VegetationPermeabilitySignal(class_models="labels").fit(unlabelled)


def test_too_few_labels_fall_back_with_a_warning(rng):
    scan = wall_scan(4.0)
    labels = np.where(scan < MAX_RANGE, HIT_STRUCTURE, 0)[None]
    rec = make_recording(scan[None], [np.zeros((0, 3))], scan_labels=labels)
    with pytest.warns(UserWarning, match="default"):
        est = VegetationPermeabilitySignal().fit(rec)
    assert est.class_models_ is DEFAULT_MODELS
