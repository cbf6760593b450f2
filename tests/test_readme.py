"""The README's Python examples run, in order, as a user would paste them."""

import re
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_python_blocks_run():
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)
    assert len(blocks) >= 3
    namespace = {"__name__": "__readme__"}
    for i, block in enumerate(blocks):
        exec(compile(block, f"README.md python block {i}", "exec"), namespace)
    # the claims next to the examples hold
    ns = namespace
    assert ns["proba"].shape == (1000, 3)
    held_out = ns["data"].target[~ns["train"]]
    assert (ns["result"].state == held_out).mean() > 0.85
    assert ns["scores"].shape == (3,) and ns["scores"].mean() > 0.75
