"""Fig. 12 on the simulated default tour, the built-in table, real CARMEN logs."""

import numpy as np
import pandas as pd
import pytest

from skautomata.datasets import get_data_home, load_carmen_log, load_orchard_signals
from skautomata.perception import FreeSpaceSignal, VegetationPermeabilitySignal
from skautomata.perception._signal_table import (TABLE_COLUMNS, TABLE_TOURS,
                                                 signal_rows, simulate_table_tour,
                                                 table_signals)

CARMEN = sorted((get_data_home() / "carmen").glob("*.log.gz"))


@pytest.fixture(scope="module")
def default_tour():
    """The paper-sized default tour, its fitted transformer and its signals."""
    tour = simulate_table_tour(TABLE_TOURS[0])
    signals = table_signals().fit(tour)
    frame = pd.DataFrame(signals.transform(tour),
                         columns=signals.get_feature_names_out())
    return tour, signals, frame


def _medians(frame, zone):
    return frame.groupby(np.asarray(zone)).median()     # NaN-skipping, per zone


def test_fig12_zones_separate_on_the_default_tour(default_tour):
    tour, _, frame = default_tour
    m = _medians(frame, tour.zone)
    fs, o, gp, ls, vp = (m[c] for c in ("y_fs", "y_o", "y_gp", "y_ls", "y_vp"))
    # free space: widest in the open field, narrowest between dense trees
    assert fs[1] > fs[2] > fs[3] and fs[4] > fs[3] and fs[1] > fs[4]
    # open field and sparse trees look alike (the paper's aliasing 1 vs 4):
    # sparse trees are nearer the open field than any other zone
    assert abs(fs[4] - fs[1]) < min(abs(fs[4] - fs[2]), abs(fs[4] - fs[3]))
    # obstacles: most in dense trees, then sparse trees, fewest in the open
    assert o[3] > o[4] > o[1] and o[2] > o[1]
    # crowns and branches hide the ground in the dense rows
    assert gp[3] < min(gp[1], gp[2], gp[4])
    # linear structures: the headland fence stands out
    assert ls[2] > max(ls[1], ls[4]) and ls[3] > ls[1]
    # permeability: foliage returns dominate in the dense rows
    assert vp[3] > max(vp[1], vp[2], vp[4])


def test_bad_values_are_rare_and_documented(default_tour):
    tour, _, frame = default_tour
    assert frame[["y_o", "y_ls", "y_fs"]].notna().all().all()
    assert frame["y_gp"].isna().mean() < 0.01
    # y_vp is NaN exactly when no laser return can be classified
    no_hits = (tour.scans >= tour.max_range).all(axis=1)
    assert frame["y_vp"][no_hits].isna().all()


def test_permeability_models_learnt_from_the_simulator_labels(default_tour):
    _, signals, _ = default_tour
    models = signals.class_models_
    assert models.source == "labels"
    assert np.all(models.means[1] > models.means[0])   # foliage scatters more


def test_shipped_table_equals_the_code(default_tour):
    tour, signals, frame = default_tour
    table = load_orchard_signals(as_frame=True).frame
    shipped = table[table.tour_id == 0].reset_index(drop=True)
    assert len(shipped) == len(tour)
    # the whole default tour's signals as computed now
    for name in frame.columns:
        np.testing.assert_allclose(shipped[name], frame[name], rtol=1e-9, atol=0,
                                   equal_nan=True, err_msg=name)
    # and the row builder on a prefix, motion input and zone included
    prefix = signal_rows(tour, signals, tour_id=0, season="summer", frames=range(60))
    head = shipped.iloc[:60]
    pd.testing.assert_frame_equal(prefix, head, check_dtype=False, rtol=1e-9)


def test_loader_shapes_and_contents():
    bunch = load_orchard_signals()
    n = bunch.data.shape[0]
    assert bunch.data.shape == (n, 5) and bunch.target.shape == (n,)
    assert bunch.feature_names == ["y_gp", "y_o", "y_ls", "y_fs", "y_vp"]
    assert set(bunch.target) == {1, 2, 3, 4} and len(bunch.target_names) == 4
    assert set(np.unique(bunch.moving)) == {0, 1}
    assert sorted(set(bunch.sequence_id)) == [t["tour_id"] for t in TABLE_TOURS]
    assert bunch.frame is None and "Heron" in bunch.DESCR
    nan = np.isnan(bunch.data).any(axis=0)
    assert not nan[[1, 2, 3]].any()                     # y_o, y_ls, y_fs always defined
    X, y = load_orchard_signals(return_X_y=True, as_frame=True)
    assert list(X.columns) == bunch.feature_names and y.name == "zone"
    frame = load_orchard_signals(as_frame=True).frame
    assert list(frame.columns) == list(TABLE_COLUMNS)
    for _, tour in frame.groupby("tour_id"):
        assert set(tour.zone) == {1, 2, 3, 4}
        assert np.all(np.diff(tour.frame) == 1) and np.all(np.diff(tour.time) > 0)


@pytest.mark.parametrize("tour_id", [t["tour_id"] for t in TABLE_TOURS])
def test_every_shipped_tour_separates_trees_from_open_field(tour_id):
    frame = load_orchard_signals(as_frame=True).frame
    tour = frame[frame.tour_id == tour_id]
    m = tour.groupby("zone")[["y_fs", "y_o", "y_vp"]].median()
    assert m.y_fs[1] > m.y_fs[3] and m.y_o[3] > m.y_o[1] and m.y_vp[3] > m.y_vp[2]


@pytest.mark.parametrize("path", CARMEN or [pytest.param(
    None, marks=pytest.mark.skip(reason="the shared CARMEN logs are not beside this checkout"))],
    ids=lambda p: getattr(p, "name", "none"))
def test_carmen_laser_signals_compute_for_every_scan(path):
    rec = load_carmen_log(path)
    fs = FreeSpaceSignal().fit_transform(rec)[:, 0]
    vp = VegetationPermeabilitySignal().fit_transform(rec)[:, 0]
    assert fs.shape == vp.shape == (len(rec),)
    assert np.isfinite(fs).all()
    assert np.nanmin(vp) >= 0 and np.nanmax(vp) <= 1
    # corridors and rooms differ: free space varies strongly along a log
    assert fs.std() > 0.2 * fs.mean()


@pytest.mark.skipif(not CARMEN, reason="CARMEN logs not available")
def test_carmen_without_stereo_gives_all_five_signals():
    from skautomata.perception import PerceptionSignals
    rec = load_carmen_log(CARMEN[0])[:40]
    out = PerceptionSignals().fit_transform(rec)
    assert out.shape == (40, 5)
    assert np.isnan(out[:, 0]).all()             # no cloud, no ground plane
    assert (out[:, 1] > 0).all()                 # laser returns above the nominal ground
