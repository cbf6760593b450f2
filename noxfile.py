"""Test sessions for every claimed version: ``nox -l`` lists them, ``nox -s <name>`` runs one.

* ``tests-3.10`` and ``tests-3.13``: the suite on the oldest and newest supported Python with
  the newest dependencies that install there;
* ``minimum``: the suite on the oldest Python with every dependency at its declared floor,
  installed with ``-c .ci/minimum-versions.txt`` (which must pin exactly the floors of
  ``pyproject.toml``: the session refuses to run otherwise);
* ``docs``: the documentation built with warnings as errors, on the newest Python.

The suite runs on every core (``-n logical`` in pyproject's pytest options); ``nox -s
minimum -- -n 0`` runs it in one process.
"""

import re
import tomllib
from pathlib import Path

import nox

ROOT = Path(__file__).parent
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())
MINIMUM = ROOT / ".ci" / "minimum-versions.txt"
OLDEST, NEWEST = "3.10", "3.13"

nox.options.sessions = ["tests", "minimum", "docs"]


def _release(version: str) -> tuple:
    """``"1.24"`` and ``"1.24.0"`` alike: the release numbers without trailing zeros."""
    parts = [int(p) for p in version.split(".")]
    while parts and parts[-1] == 0:
        parts.pop()
    return tuple(parts)


def declared_floors() -> dict:
    """``{name: version}`` of every dependency declared as ``name>=version``."""
    floors = {}
    for requirement in PYPROJECT["project"]["dependencies"]:
        match = re.fullmatch(r"\s*([A-Za-z0-9_.\-]+)\s*>=\s*([0-9][0-9.]*)\s*", requirement)
        if match is None:
            raise ValueError(f"pyproject.toml: {requirement!r} is not 'name>=version'")
        floors[match.group(1).lower()] = match.group(2)
    return floors


def pinned_floors() -> dict:
    """``{name: version}`` of the ``name==version`` lines of the constraints file."""
    pins = {}
    for line in MINIMUM.read_text().splitlines():
        line = line.split("#", 1)[0].strip()
        if line:
            name, version = (part.strip() for part in line.split("=="))
            pins[name.lower()] = version
    return pins


def check_floors() -> None:
    """Raise if the constraints file does not pin exactly pyproject's floors."""
    declared, pinned = declared_floors(), pinned_floors()
    wrong = sorted(name for name in declared.keys() | pinned.keys()
                   if name not in declared or name not in pinned
                   or _release(declared[name]) != _release(pinned[name]))
    if wrong:
        raise ValueError(f"{MINIMUM.name} and pyproject.toml disagree on {wrong}: "
                         f"declared {declared}, pinned {pinned}")


@nox.session(python=[OLDEST, NEWEST])
def tests(session):
    session.install("-e", ".[test,docs]")
    session.run("python", "-m", "pytest", "-q", *session.posargs)


@nox.session(python=OLDEST)
def minimum(session):
    check_floors()
    session.install("-c", str(MINIMUM), "-e", ".[test,docs]")
    # what was tested, in the log
    session.run("python", "-c", "import numpy, scipy, sklearn, pandas, matplotlib, numba; "
                "print(*(f'{m.__name__} {m.__version__}' for m in "
                "(numpy, scipy, sklearn, pandas, matplotlib, numba)), sep=', ')")
    session.run("python", "-m", "pytest", "-q", *session.posargs)


@nox.session(python=NEWEST)
def docs(session):
    session.install("-e", ".[test,docs]")
    session.run("python", "-m", "sphinx", "-W", "-b", "html", "docs", "docs/_build/html")
