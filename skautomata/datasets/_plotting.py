"""Draw the orchard map with the tour coloured by zone (like the paper's Fig. 2)."""

from __future__ import annotations

import numpy as np

from ._world import ZONE_NAMES

ZONE_COLOURS = {1: "tab:orange", 2: "tab:blue", 3: "tab:green", 4: "tab:purple"}


def plot_orchard_tour(recording=None, *, world=None, ax=None, show_zones=True):
    """Plot the map and the tour, each frame's position coloured by its zone.

    Parameters
    ----------
    recording : SensorRecording, optional
        A simulated tour (its ``meta["world"]`` is drawn unless ``world`` is
        given) or any recording with ``pose``; frames are coloured by
        ``zone`` when present.
    world : OrchardWorld, optional
        The map to draw.
    ax : matplotlib Axes, optional
        Where to draw; a new figure is made otherwise.
    show_zones : bool, default=True
        Shade the zone rectangles and label them with the paper's numbers.

    Returns
    -------
    ax : matplotlib Axes

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from skautomata.datasets import plot_orchard_tour, simulate_orchard_tour
    >>> rec = simulate_orchard_tour(random_state=0, n_frames=50, n_cloud_points=100)
    >>> ax = plot_orchard_tour(rec)
    >>> ax.get_xlabel()
    'x (m)'
    """
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection, PatchCollection
    from matplotlib.patches import Circle, Rectangle

    if world is None and recording is not None:
        world = recording.meta.get("world")
    if world is None and recording is None:
        raise ValueError("give a recording, a world or both")
    if ax is None:
        _, ax = plt.subplots(figsize=(9, 6))
    if world is not None:
        if show_zones:
            for x0, y0, x1, y1, z in world.zones:
                ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fill=True, alpha=0.08,
                                       color=ZONE_COLOURS[int(z)], lw=0))
                ax.text(x0 + 1, y1 - 4, str(int(z)), fontsize=12, weight="bold",
                        color=ZONE_COLOURS[int(z)])
        crowns = [Circle((c[0], c[1]), c[3]) for c in world.crowns]
        ax.add_collection(PatchCollection(crowns, facecolor="darkgreen", alpha=0.35, lw=0))
        ax.add_collection(LineCollection(world.walls[:, :4].reshape(-1, 2, 2),
                                         colors="k", linewidths=1.5))
        if len(world.posts):
            ax.plot(world.posts[:, 0], world.posts[:, 1], "k.", ms=2)
        people = world.people_at(0.0)
        if len(people):
            ax.plot(people[:, 0], people[:, 1], "r^", ms=5, label="people")
    if recording is not None and recording.pose is not None:
        true = recording.meta.get("true_pose")
        # meta is not sliced with the frames: use the true pose only if it fits
        xy = (true if true is not None and len(true) == len(recording) else recording.pose)[:, :2]
        zone = recording.zone
        if zone is None:
            ax.plot(xy[:, 0], xy[:, 1], "-", color="tab:red", lw=1.5, label="tour")
        else:
            for z in np.unique(zone):
                m = zone == z
                ax.scatter(xy[m, 0], xy[m, 1], s=4, color=ZONE_COLOURS.get(int(z), "grey"),
                           label=f"{int(z)}. {ZONE_NAMES.get(int(z), z)}")
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.legend(loc="upper left", fontsize=8, markerscale=3)
    return ax
