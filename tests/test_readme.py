"""Every Python example of the README runs on its own, in a fresh namespace, as pasted."""

import re
from pathlib import Path

import matplotlib
import pytest

matplotlib.use("Agg")

README = Path(__file__).resolve().parents[1] / "README.md"
BLOCKS = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)


def run_block(i):
    namespace = {"__name__": "__readme__"}
    exec(compile(BLOCKS[i], f"README.md python block {i}", "exec"), namespace)
    return namespace


def block_with(text):
    hits = [i for i, block in enumerate(BLOCKS) if text in block]
    assert len(hits) == 1, f"expected one README block with {text!r}, found {len(hits)}"
    return run_block(hits[0])


def test_there_are_examples():
    assert len(BLOCKS) >= 5


@pytest.mark.parametrize("i", range(len(BLOCKS)), ids=[f"block{i}" for i in range(len(BLOCKS))])
def test_block_runs_alone(i):
    import matplotlib.pyplot as plt

    run_block(i)
    plt.close("all")


def test_claims_next_to_the_examples():
    import matplotlib.pyplot as plt

    ns = block_with("print(model[0].binning_table(0))")
    assert ns["proba"].shape == (1000, 3)
    ns = block_with("model[-1].filter(")
    held_out = ns["data"].target[~ns["train"]]
    assert (ns["result"].state == held_out).mean() > 0.85
    ns = block_with("cross_val_score(")
    # negative held-out log-loss per fold, scored per sequence
    assert ns["scores"].shape == (3,) and -0.6 < ns["scores"].mean() < 0
    assert ns["search"].best_params_["stochasticautomatonclassifier__output_model"] in (
        "joint", "independent")
    ns = block_with("SequenceModelSelector(input_features")
    selector = ns["selector"]
    assert selector.best_name_ in selector.cv_results_["candidate"]
    assert selector.score(ns["X"][~ns["train"]], ns["data"].target[~ns["train"]]) > 0.85
    ns = block_with("ReliabilityDisplay.from_estimator(")
    assert ns["reliability"].counts.sum() == 1000
    plt.close("all")
