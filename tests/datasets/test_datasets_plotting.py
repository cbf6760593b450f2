"""The map of the tour, drawn with the Agg backend."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from skautomata.datasets import (SensorRecording, plot_orchard_tour,  # noqa: E402
                                 simulate_orchard_tour)


def test_tour_map_renders_to_png(tmp_path):
    rec = simulate_orchard_tour(random_state=0, n_frames=300, n_cloud_points=50)
    ax = plot_orchard_tour(rec)
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert {"1. open field", "2. headland", "3. dense trees", "4. sparse trees"} <= set(labels)
    out = tmp_path / "tour.png"
    ax.figure.savefig(out, dpi=80)
    plt.close(ax.figure)
    assert out.stat().st_size > 10_000
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_recording_without_zones_or_world(tmp_path):
    n = 20
    rec = SensorRecording(time=np.arange(n, dtype=float), scans=np.full((n, 5), 8.0),
                          scan_angles=np.linspace(-1, 1, 5), max_range=8.0,
                          clouds=[np.zeros((0, 3))] * n,
                          pose=np.column_stack([np.arange(n), np.zeros(n), np.zeros(n)]))
    fig, ax = plt.subplots()
    assert plot_orchard_tour(rec, ax=ax) is ax
    fig.savefig(tmp_path / "log.png")
    plt.close(fig)
    assert (tmp_path / "log.png").stat().st_size > 0
    with pytest.raises(ValueError, match="recording"):
        plot_orchard_tour()


def test_sliced_tour_plots_its_own_frames(tmp_path):
    rec = simulate_orchard_tour(random_state=0, n_frames=100, n_cloud_points=20)[10:40]
    ax = plot_orchard_tour(rec)
    ax.figure.savefig(tmp_path / "part.png")
    plt.close(ax.figure)
    assert (tmp_path / "part.png").stat().st_size > 0
