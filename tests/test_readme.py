"""The README is a landing page: its example runs as pasted and says what is true, its two
commands are those of the docs and of CI, and every file it points at exists."""

import re

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")

from checkout import require  # noqa: E402

ROOT = require("README.md", "docs/getting_started.rst").parent
README = (ROOT / "README.md").read_text()
BLOCKS = re.findall(r"```python\n(.*?)```", README, flags=re.S)
COMMANDS = [
    "pip install -e . && skautomata benchmark",
    'pip install -e ".[test,docs]" && ruff check && pytest && '
    "python -m sphinx -W -b html docs docs/_build/html",
]


def run_block(i):
    namespace = {"__name__": "__readme__"}
    exec(compile(BLOCKS[i], f"README.md python block {i}", "exec"), namespace)
    return namespace


def test_a_landing_page():
    assert len(README.splitlines()) <= 150
    assert len(BLOCKS) == 1
    assert "../shared" not in README


def test_the_two_commands_come_first():
    bash = re.findall(r"```bash\n(.*?)```", README, flags=re.S)[0]
    assert README.index("```bash") < README.index("```python")
    lines = [line.split("  #")[0].strip() for line in bash.splitlines()]
    assert lines == COMMANDS
    # the getting-started page gives the same two commands
    assert all(c in (ROOT / "docs" / "getting_started.rst").read_text() for c in COMMANDS)


def test_every_path_it_names_exists():
    paths = set(re.findall(r"`((?:docs|examples|notebooks|skautomata)/[^`\s]*|LICENSE|"
                           r"CHANGELOG\.md)`", README))
    assert any(p.startswith("docs/user_guide/") for p in paths)
    missing = sorted(p for p in paths if "_build" not in p and not (ROOT / p).exists())
    assert not missing, f"README points at files that do not exist: {missing}"


@pytest.mark.parametrize("i", range(len(BLOCKS)), ids=[f"block{i}" for i in range(len(BLOCKS))])
def test_block_runs_alone_and_its_claims_hold(i):
    import matplotlib.pyplot as plt

    ns = run_block(i)
    plt.close("all")
    if "model[0].n_levels_" in BLOCKS[i]:
        X, y, model = ns["X"], ns["y"], ns["model"]
        assert ns["proba"].shape == (1000, 3)
        np.testing.assert_allclose(ns["proba"].sum(axis=1), 1)
        assert round(model.score(X[2000:], y[2000:]), 2) == 0.97        # "about 0.97"
        assert [len(e) - 1 for e in model[0].initial_bin_edges_] == [28, 28]
        assert model[0].n_levels_.tolist() == [3, 3]
