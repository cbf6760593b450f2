"""
==========================================================
Where is the robot in the orchard, and how sure is it?
==========================================================

The paper's application: a tractor tours an orchard (Fig. 2) and must know in
which zone it is -- open field (1), headland (2), dense trees (3) or sparse
trees (4) -- from a laser scanner and a stereo camera. This example

1. simulates a tour the model has never seen, with raw laser scans and stereo
   point clouds (:func:`~skautomata.datasets.simulate_orchard_tour`);
2. turns every frame into the paper's five perception signals
   (:class:`~skautomata.perception.PerceptionSignals`);
3. fits the paper's pipeline (:func:`~skautomata.orchard.make_orchard_pipeline`:
   optimised quantiser, then a stochastic automaton driven by the tractor's
   motion) on the six simulated tours that ship with the package;
4. runs the causal observer over the new tour and draws its belief over time
   and on the map.
"""

# %%
# A simulated tour
# ----------------
# The route of Fig. 2: garage, road, headland, a lane of the dense apple
# block, along the back fence, a lane of the sparse pear block, headland and
# the back road home, at 1-2 m/s with stops and people about, in 2,281 frames
# like the paper's data set. ``random_state=0`` gives tour 0 of the built-in
# signal table (:func:`~skautomata.datasets.load_orchard_signals`), which the
# model below is not trained on.
#
# The table already holds this tour's perception signals, computed from its
# full simulation. So that the example runs in seconds, it simulates the tour
# with almost empty stereo clouds (for the map and the poses only) and reads
# the signals from the table; set ``from_raw_sensors = True`` to simulate the
# full stereo clouds and compute the signals from the raw laser scans and
# clouds here (a few minutes). The number of frames is the same either way:
# the automaton's transition probabilities are per frame, so a tour must be
# recorded at the frame rate of the training tours.
import matplotlib.pyplot as plt
import numpy as np

from skautomata.datasets import load_orchard_signals, plot_orchard_tour, simulate_orchard_tour
from skautomata.inference import plot_belief
from skautomata.orchard import make_orchard_pipeline
from skautomata.perception import PerceptionSignals
from skautomata.plotting import BeliefDisplay

from_raw_sensors = False

data = load_orchard_signals(as_frame=True)
tours = np.asarray(data.sequence_id)
tour = simulate_orchard_tour(random_state=0, n_cloud_points=5000 if from_raw_sensors else 50)
print(f"{len(tour)} frames over {tour.time[-1]:.0f} s; laser scans {tour.scans.shape}; "
      f"same zones as tour 0 of the table: {bool((tour.zone == data.target[tours == 0]).all())}")
ax = plot_orchard_tour(tour)
ax.set_title("the simulated tour, coloured by the true zone")

# %%
# The five perception signals
# ---------------------------
# Visible ground ``y_gp`` and obstacles ``y_o`` from the stereo cloud (and the
# laser), linear structures ``y_ls`` such as fences, laser free space ``y_fs``
# and vegetation permeability ``y_vp`` (NaN where the laser sees nothing to
# judge), by :class:`~skautomata.perception.PerceptionSignals`.
shipped = data.data[tours == 0].reset_index(drop=True)
if not from_raw_sensors:
    signals = shipped
else:
    print(f"median stereo cloud: {int(np.median([len(c) for c in tour.clouds]))} points")
    signals = PerceptionSignals().set_output(transform="pandas").fit_transform(tour)
    same = np.isclose(signals.to_numpy(), shipped.to_numpy(), equal_nan=True)
    print(f"signals computed from the raw sensors equal the table's in {same.mean():.1%} "
          f"of the values")

# %%
# The median of each signal per zone:
print(signals.groupby(tour.zone).median().round(1).to_string())

# %%
# The paper's pipeline
# --------------------
# :func:`~skautomata.orchard.make_orchard_pipeline` quantises the five signals
# with :class:`~skautomata.OptimisedQuantiser` and passes the motion input
# ``moving`` (1 moving, 0 standing still) to the automaton, where standing
# still forbids a change of zone and moving allows only the changes the map's
# borders allow. It is trained on the other five tours of the table (summer,
# spring, autumn, winter, and a crowded summer tour with a degraded camera),
# each tour one sequence (``sequence_ids``), so no transition is counted
# across two tours.
train = tours != 0
model = make_orchard_pipeline()
model.fit(data.data[train].assign(moving=data.moving[train]), data.target[train],
          stochasticautomatonclassifier__sequence_ids=tours[train])
automaton = model[-1]
print(f"trained on {int(train.sum())} frames of tours {sorted(set(tours[train].tolist()))}; "
      f"chosen output weight {automaton.output_weight_:g}")

# %%
# The belief over the new tour
# ----------------------------
# ``filter`` runs the causal observer (no look-ahead: every belief uses only
# the frames seen so far) and returns the belief, its confidence (the largest
# probability), the estimated zone and the frames where the observer had to
# recover from an observation no zone could produce.
X_tour = signals.assign(moving=tour.moving)
result = automaton.filter(model[0].transform(X_tour))
truth = tour.zone
right = result.state == truth
sure = result.confidence >= 0.6
print(f"accuracy {right.mean():.3f}, mean confidence {result.confidence.mean():.3f}")
print(f"{sure.mean():.1%} of the frames with confidence >= 0.6: accuracy {right[sure].mean():.3f}")
if (~sure).any():
    print(f"{(~sure).mean():.1%} below 0.6: accuracy {right[~sure].mean():.3f}")
print(f"recoveries from an impossible observation: {int(result.recovered.sum())}")

# %%
# The belief per zone over time (stacked), the true zone in the band on top,
# low-confidence stretches (below 0.6) in grey at the bottom and, on the
# right, the recorded (GPS-like) positions on the map coloured by the
# estimated zone.
display = BeliefDisplay.from_predictions(
    result.proba, automaton.classes_, y_true=truth, time=tour.time,
    recovered=result.recovered, xy=tour.pose[:, :2], world=tour.meta["world"])
display.ax_.set(xlabel="time (s)", title="causal belief per zone")
display.figure_.set_size_inches(13, 4.5)
display.figure_.tight_layout()

# %%
# How sure, where
# ---------------
# The same positions coloured by the confidence of the belief. Where does the
# observer doubt? The share of the low-confidence frames that lie within 5 s
# of a true zone change, where the signals of two zones mix:
changes = np.flatnonzero(np.diff(truth)) + 1
near_change = np.min(np.abs(tour.time[:, None] - tour.time[changes][None, :]), axis=1) <= 5
print(f"{near_change.mean():.1%} of all frames are within 5 s of a zone change; "
      f"of the frames below 0.6 confidence, {near_change[~sure].mean():.1%}")
fig, ax = plt.subplots(figsize=(7, 6))
plot_orchard_tour(world=tour.meta["world"], ax=ax)
points = ax.scatter(tour.pose[:, 0], tour.pose[:, 1], c=result.confidence, cmap="viridis",
                    vmin=0.25, vmax=1, s=6, zorder=5)
fig.colorbar(points, ax=ax, label="confidence (largest zone probability)")
ax.set_title("confidence of the zone estimate along the tour")

# %%
# A causal observer follows a change of zone with a delay: it needs evidence
# from the new zone before that zone outweighs the old one. The delay from
# each true change to the first frame where the estimate is right again:
for k in changes:
    caught = np.flatnonzero(right[k:])
    delay = "never" if caught.size == 0 else f"{tour.time[k + caught[0]] - tour.time[k]:.1f} s"
    print(f"zone {truth[k - 1]} -> {truth[k]} at {tour.time[k]:6.1f} s: "
          f"estimate right after {delay}")

# %%
# A closer look at the first two zone changes (road to headland, headland to
# dense rows) with :func:`~skautomata.inference.plot_belief`.
start = max(int(changes[0]) - 60, 0)
stop = min(int(changes[1]) + 60, len(truth))
window = slice(start, stop)
fig, ax = plt.subplots(figsize=(9, 3))
plot_belief(result.proba[window], automaton.classes_, y_true=truth[window],
            time=tour.time[window], ax=ax)
ax.set(xlabel="time (s)", title="belief around the first two zone changes")
fig.tight_layout()
plt.show()
