"""Every notebook runs top to bottom in a real Jupyter kernel (nbclient), with quick parameters.

The kernel gets ``SKAUTOMATA_QUICK=1`` (the notebooks' small sizes) and
``MPLBACKEND=Agg`` (headless: only the test runner needs this; the notebooks
themselves draw inline). A cell that raises fails the test with the cell's
traceback. After the last cell the test asks the kernel how many figures
were drawn and saves them as PNG into the test's temporary directory.
"""

import json
import os

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")
pytest.importorskip("ipykernel")

from checkout import require  # noqa: E402

NOTEBOOKS = sorted(require("notebooks").glob("*.ipynb"))

# appended to the executed copy only, never stored
SAVE_FIGURES = """
import json as _json, pathlib as _pathlib
import matplotlib.pyplot as _plt
_sizes = []
for _n in _plt.get_fignums():
    _path = _pathlib.Path("figure_%d.png" % _n)
    _plt.figure(_n).savefig(_path)
    _sizes.append(_path.stat().st_size)
print(_json.dumps({"backend": _plt.get_backend(), "sizes": _sizes,
                   "have_data": bool(globals().get("HAVE_DATA", True))}))
"""


def test_there_are_notebooks():
    assert len(NOTEBOOKS) >= 2


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.name for p in NOTEBOOKS])
def test_notebook_source(path):
    """Stored: valid, no forced backend, small outputs, saying what they show and how long."""
    nb = nbformat.read(path, as_version=4)
    nbformat.validate(nb)
    code = "\n".join(c.source for c in nb.cells if c.cell_type == "code")
    assert "matplotlib.use(" not in code, "notebooks draw inline; only the tests are headless"
    assert path.stat().st_size < 100_000, "store notebooks with small outputs or none"
    first = nb.cells[0]
    assert first.cell_type == "markdown"
    assert "What it shows" in first.source and "How long it takes" in first.source


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.name for p in NOTEBOOKS])
def test_notebook_runs(path, tmp_path):
    nb = nbformat.read(path, as_version=4)
    nb.cells.append(nbformat.v4.new_code_cell(SAVE_FIGURES))
    env = dict(os.environ, SKAUTOMATA_QUICK="1", MPLBACKEND="Agg")
    client = nbclient.NotebookClient(nb, timeout=600, kernel_name="python3",
                                     resources={"metadata": {"path": str(tmp_path)}})
    client.execute(env=env)          # raises CellExecutionError on the first failing cell
    last = [o for o in nb.cells[-1].outputs if o.get("name") == "stdout"]
    report = json.loads("".join(o["text"] for o in last).strip().splitlines()[-1])
    assert report["backend"].lower() == "agg"
    # a notebook on the shared real data skips its steps, figures included, without the folder
    assert report["sizes"] or not report["have_data"], f"{path.name} drew no figure"
    assert all(size > 5000 for size in report["sizes"])
