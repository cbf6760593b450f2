"""The scaling study planned before it starts: what it measures fits its budget, and it
measures exactly what it planned."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from skautomata.benchmark import make_methods, plan_scaling, run_scaling
from skautomata.benchmark._scaling import predict_time
from skautomata.datasets import make_quantisation_demo

SIZES = (300, 1000, 3000, 10000)
FEATURES = (5, 10, 15)


@settings(max_examples=200, deadline=None)
@given(times=st.dictionaries(st.sampled_from("abcdef"), st.floats(1e-3, 100.0), min_size=1),
       budget=st.floats(0.5, 60.0), total=st.one_of(st.none(), st.floats(1.0, 300.0)))
def test_every_planned_measurement_is_predicted_within_the_budgets(times, budget, total):
    refs = {m: (1141, t) for m, t in times.items()}
    plan = plan_scaling(refs, 5, feature_counts=FEATURES, sample_sizes=SIZES, base_size=1141,
                        time_budget=budget, total_budget=total)
    predicted = []
    for m, sizes in plan["samples"].items():
        assert len(sizes) >= 2 and list(sizes) == [s for s in SIZES if s <= sizes[-1]]
        for s in sizes:
            predicted.append(predict_time([refs[m]], s))
    for m in plan["features"]:
        predicted += [predict_time([refs[m]], 1141) * k / 5 for k in FEATURES]
    assert max(predicted, default=0.0) <= budget * (1 + 1e-12)
    if total is not None and plan["samples"]:
        assert sum(predicted) <= total * (1 + 1e-12)
    # a method measured at fewer sizes than there are, or not at all, is said why
    for m in refs:
        if len(plan["samples"].get(m, ())) < len(SIZES):
            assert plan["left_out"][m]


def test_the_study_measures_exactly_the_plan_and_skips_nothing():
    X, y = make_quantisation_demo(400, random_state=0)
    methods = make_methods(["adaboost", "automaton"], quick=True)
    plan = {"samples": {"adaboost": [100, 200], "automaton": [100, 200, 400]},
            "features": ["automaton"], "left_out": {"adaboost": "why"}}
    df = run_scaling(methods, X, y, feature_counts=(2, 4), sample_sizes=(100, 200, 400),
                     time_budget=60.0, verbose=False, plan=plan)
    got = sorted(map(tuple, df[["study", "method", "n_features", "n_samples"]]
                     .astype(str).values.tolist()))
    expected = sorted([("features", "automaton", "2", "200"), ("features", "automaton", "4", "200"),
                       ("samples", "adaboost", "2", "100"), ("samples", "adaboost", "2", "200"),
                       ("samples", "automaton", "2", "100"), ("samples", "automaton", "2", "200"),
                       ("samples", "automaton", "2", "400")])
    assert got == expected
    assert (df["status"] == "ok").all() and np.isfinite(df["fit_time"]).all()


def test_a_method_too_slow_for_two_sizes_is_left_out_of_the_samples_study():
    plan = plan_scaling({"fast": (1000, 0.01), "slow": (1000, 50.0)}, 5, feature_counts=(5,),
                        sample_sizes=SIZES, base_size=1000, time_budget=10.0)
    assert "slow" not in plan["samples"] and "slow" not in plan["features"]
    # 50 s at 1,000 rows, shrunk linearly (predict_time's over-estimate): 15 s at 300 rows
    assert plan["left_out"]["slow"] == ("predicted 15.0 s at 300 rows, over the 10 s of one "
                                        "measurement")
    assert plan["samples"]["fast"] == list(SIZES)
