"""Diagnosis and alarms on the orchard: decisions, fault detection, false alarms.

Leave one tour out over the six tours of the built-in signal table: the
user guide's pipeline (quantiser on the five signals, motion input, stand-still
mask) is fitted on five tours and diagnoses the sixth. Every threshold is set
on the five training tours only, out of fold (each training tour scored by a
model fitted on the other four), never on the tour it is tested on.

1. Confident decisions: the threshold for a target false-alarm rate (a wrong
   zone reported on at most 1% of the steps), its rates on the held-out tour,
   and the rates of fixed thresholds pooled over the six held-out tours.
2. Consistency monitor: false alarms on the six healthy held-out tours, and
   the detection delay of signal-level faults (each signal stuck at its value
   at the onset), for the default automaton (output weight "auto") and the
   paper's (output weight 1).
3. Raw-sensor faults on tour 0 (simulated again, identical to the table):
   frozen laser, blinded camera (empty clouds; 20 points), signals computed
   by PerceptionSignals from the faulty recording. Skip with --no-raw.
4. Mission monitor on every tour: the true zone sequence as plan (should be
   quiet) and a wrong plan (dense and sparse rows swapped: alarm where the
   tour enters the first swapped zone).

    python benchmarks/bench_diagnosis.py [--no-raw] [--onset 1000]

Takes about 3 minutes on one core (raw faults included).
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np
import pandas as pd

from skautomata.datasets import load_orchard_signals
from skautomata.diagnosis import (ConfidentDecision, ConsistencyMonitor, MissionMonitor,
                                  decision_curve, decision_report, detection_delay,
                                  StuckSignalMonitor, fit_on_sequences, held_out_filter,
                                  run_filter, stick_signal, zone_plan)
from skautomata.orchard import make_orchard_pipeline

FALSE_ALARM_RATES = (0.01, 0.05)   # decisions: share of steps with a wrong zone reported
STEP_RATE = 0.001            # monitor: at most 0.1% of healthy steps flagged unlikely
WINDOW = 10
THRESHOLDS = (0.5, 0.6, 0.7, 0.8, 0.9, 0.95, 0.99)


def orchard_pipeline(output_weight="auto"):
    """The user guide's orchard pipeline: every zone change allowed while moving."""
    return make_orchard_pipeline(adjacency=None, output_weight=output_weight)


def table(rows, title):
    print(f"\n## {title}\n")
    print(pd.DataFrame(rows).to_string(index=False, float_format=lambda v: f"{v:.4g}"))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--no-raw", action="store_true", help="skip the raw-sensor faults")
    parser.add_argument("--onset", type=int, default=1000, help="fault onset frame")
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore")   # recoveries and unseen tuples are what we measure
    start = time.perf_counter()
    data = load_orchard_signals(as_frame=True)
    X = data.data.assign(moving=data.moving)
    y, ids = data.target.to_numpy(), data.sequence_id
    period = data.frame.groupby("tour_id")["time"].apply(lambda t: np.median(np.diff(t)))
    frame_period = float(period.mean())
    print(f"built-in table: {len(y)} frames, 6 tours, {frame_period:.3f} s per frame "
          f"({1 / frame_period:.2f} Hz)")

    decision_rows, pooled_proba, pooled_y = [], [], []
    healthy_rows, fault_rows = [], []
    models = {}
    for tour in range(6):
        train, test = ids != tour, ids == tour
        Xtr, ytr, idtr = X[train], y[train], ids[train]
        Xte, yte = X[test], y[test]
        for weight in ("auto", 1.0):
            model = fit_on_sequences(orchard_pipeline(weight), Xtr, ytr, idtr)
            models[tour, weight] = model
            result = run_filter(model, Xte)
            if weight == "auto":
                inner = held_out_filter(orchard_pipeline(weight), Xtr, ytr, idtr)
                for target in FALSE_ALARM_RATES:
                    rule = ConfidentDecision(false_alarm_rate=target).fit(
                        inner.proba, ytr, classes=inner.classes)
                    rep = rule.report(result.proba, yte, frame_period=frame_period)
                    decision_rows.append(dict(
                        target=target, tour=tour, threshold=rule.threshold_,
                        train_false_alarm=rule.false_alarm_rate_,
                        false_alarm=rep.false_alarm_rate, missed=rep.missed_detection_rate,
                        uncertain=rep.uncertain_rate, changes=rep.change_rows.size,
                        median_delay_steps=rep.median_delay,
                        median_delay_s=rep.median_delay * frame_period,
                        never=rep.never_detected))
                pooled_proba.append(result.proba)
                pooled_y.append(yte)
            # consistency monitor: threshold on out-of-fold scores of the training tours
            monitor = ConsistencyMonitor(model, window=WINDOW, false_alarm_rate=STEP_RATE,
                                         frame_period=frame_period, cv="sequence")
            monitor.fit(Xtr, ytr, idtr)
            stuck = StuckSignalMonitor(columns=list(data.feature_names)).fit(Xtr,
                                                                             sequence_ids=idtr)
            healthy = monitor.monitor(Xte)
            healthy_stuck = stuck.monitor(Xte).flag
            hours = test.sum() * frame_period / 3600
            healthy_rows.append(dict(
                tour=tour, output_weight=weight, threshold=monitor.threshold_,
                train_flag_rate=monitor.healthy_flag_rate_,
                flag_rate=healthy.flag.mean(), impossible=int(healthy.impossible.sum()),
                alarms=healthy.onsets.size, alarms_per_hour=healthy.onsets.size / hours,
                stuck_flag_rate=healthy_stuck.mean()))
            for column in data.feature_names:
                faulty = stick_signal(Xte, column, args.onset)
                flag = monitor.monitor(faulty).flag
                d = detection_delay(flag, args.onset, frame_period=frame_period)
                row = dict(tour=tour, output_weight=weight, fault=f"{column} stuck",
                           delay_steps=d.steps, delay_s=d.seconds,
                           flags_before=d.flags_before, flagged_after=d.share_after)
                e = detection_delay(stuck.monitor(faulty).flag, args.onset,
                                    frame_period=frame_period)
                row.update(stuck_monitor_delay_steps=e.steps, stuck_monitor_delay_s=e.seconds,
                           stuck_monitor_flags_before=e.flags_before)
                fault_rows.append(row)
            models[tour, weight, "monitor"] = monitor
            models[tour, "stuck"] = stuck

    table(decision_rows, "Confident decisions: threshold for a target false-alarm rate "
          "(chosen out of fold on the 5 training tours), on the held-out tour")
    proba, truth = np.vstack(pooled_proba), np.concatenate(pooled_y)
    curve = decision_curve(proba, truth, np.unique(truth), thresholds=THRESHOLDS)
    rows = []
    for k, t in enumerate(curve.thresholds):
        said = ConfidentDecision(threshold=t).fit(proba, truth).predict(proba)
        rep = decision_report(truth, said, sequence_ids=ids, frame_period=frame_period)
        rows.append(dict(threshold=t, false_alarm=curve.false_alarm_rate[k],
                         missed=curve.missed_detection_rate[k],
                         uncertain=curve.uncertain_rate[k],
                         median_delay_steps=rep.median_delay,
                         median_delay_s=rep.median_delay * frame_period,
                         never=rep.never_detected))
    table(rows, "Decision rates against the threshold (six held-out tours pooled)")

    table(healthy_rows, f"Consistency monitor on healthy held-out tours (window {WINDOW}, "
          f"threshold for {STEP_RATE:.1%} flagged steps out of fold on the training tours)")
    faults = pd.DataFrame(fault_rows)
    table(faults, f"Stuck signals (from frame {args.onset}): detection delay of the consistency "
          "monitor and of the stuck-signal monitor")
    summary = faults.groupby(["output_weight", "fault"]).agg(
        detected=("delay_steps", lambda s: int(s.notna().sum())),
        median_delay_steps=("delay_steps", "median"),
        median_delay_s=("delay_s", "median"),
        flags_before=("flags_before", "sum"),
        stuck_monitor_detected=("stuck_monitor_delay_steps", lambda s: int(s.notna().sum())),
        stuck_monitor_median_delay_s=("stuck_monitor_delay_s", "median")).reset_index()
    table(summary, "Stuck signals: summary over the six tours")

    if not args.no_raw:
        raw_faults(models, args.onset, frame_period)

    mission_rows = []
    for tour in range(6):
        model, test = models[tour, "auto"], ids == tour
        truth = y[test]
        plan = zone_plan(truth)
        swap = {3: 4, 4: 3}
        wrong = np.array([swap.get(int(z), int(z)) for z in plan])
        first_swapped = int(np.flatnonzero(np.isin(truth, [3, 4]))[0])
        for skip in (0, 1):
            kw = dict(threshold=0.9, persistence=5, max_skip=skip)
            quiet = MissionMonitor(plan, **kw).run_estimator(model, X[test])
            bad = MissionMonitor(wrong, **kw).run_estimator(model, X[test])
            mission_rows.append(dict(
                tour=tour, max_skip=skip, plan="-".join(map(str, plan.tolist())),
                true_plan_alarms=quiet.onsets.size, completed=bool(quiet.completed[0]),
                wrong_plan_first_alarm=int(bad.onsets[0]) if bad.onsets.size else None,
                enters_swapped_zone=first_swapped,
                alarm_delay_s=(bad.onsets[0] - first_swapped) * frame_period
                if bad.onsets.size else None))
    table(mission_rows, "Mission monitor (threshold 0.9, persistence 5): true plan vs a plan "
          "with dense and sparse rows swapped")
    print(f"\ntotal {time.perf_counter() - start:.0f} s")


def raw_faults(models, onset, frame_period):
    """Faults injected into the raw recording of tour 0, signals by PerceptionSignals."""
    from skautomata.datasets import simulate_orchard_tour
    from skautomata.diagnosis import blind_camera, freeze_laser
    from skautomata.perception import PerceptionSignals

    recording = simulate_orchard_tour(random_state=0)        # tour 0 of the table
    signals = PerceptionSignals(random_state=0, class_models="auto").set_output(
        transform="pandas")
    signals.fit(recording)
    variants = {"healthy": recording,
                "frozen laser": freeze_laser(recording, onset),
                "blinded camera (empty)": blind_camera(recording, onset, random_state=0),
                "blinded camera (20 points)": blind_camera(recording, onset, n_points=20,
                                                           random_state=0)}
    rows = []
    for name, rec in variants.items():
        Xf = signals.transform(rec).assign(moving=np.asarray(rec.moving))
        for weight in ("auto", 1.0):
            flag = models[0, weight, "monitor"].monitor(Xf).flag
            d = detection_delay(flag, onset, frame_period=frame_period)
            rows.append(dict(fault=name, output_weight=weight,
                             delay_steps=None if name == "healthy" else d.steps,
                             delay_s=None if name == "healthy" else d.seconds,
                             flags_before=d.flags_before, flagged_after=d.share_after))
        e = detection_delay(models[0, "stuck"].monitor(Xf).flag, onset, frame_period=frame_period)
        rows.append(dict(fault=name, output_weight="stuck monitor",
                         delay_steps=None if name == "healthy" else e.steps,
                         delay_s=None if name == "healthy" else e.seconds,
                         flags_before=e.flags_before, flagged_after=e.share_after))
    table(rows, f"Raw-sensor faults on tour 0 from frame {onset} (signals recomputed by "
          "PerceptionSignals; monitor fitted on tours 1-5)")


if __name__ == "__main__":
    main()
