"""Test sessions for every claimed version: ``nox -l`` lists them, ``nox -s <name>`` runs one.

* ``tests-3.10`` and ``tests-3.13``: the suite on the oldest and newest supported Python with
  the newest dependencies that install there;
* ``minimum``: the suite on the oldest Python with every dependency at its declared floor
  (read from ``pyproject.toml``, so the floors cannot drift from what is tested);
* ``docs``: the documentation built with warnings as errors.
"""

import re
import tomllib
from pathlib import Path

import nox

PYPROJECT = tomllib.loads(Path(__file__).with_name("pyproject.toml").read_text())
OLDEST, NEWEST = "3.10", "3.13"


def floors() -> list:
    """``name==version`` for every dependency declared as ``name>=version``."""
    pins = []
    for requirement in PYPROJECT["project"]["dependencies"]:
        match = re.fullmatch(r"\s*([A-Za-z0-9_.\-\[\]]+)\s*>=\s*([0-9][^,;\s]*)\s*", requirement)
        if match:
            pins.append(f"{match.group(1)}=={match.group(2)}")
    return pins


@nox.session(python=[OLDEST, NEWEST])
def tests(session):
    session.install("-e", ".[test]")
    session.run("pytest", "-q", *session.posargs)


@nox.session(python=OLDEST)
def minimum(session):
    session.install(*floors())
    session.install("-e", ".[test]", *floors())
    session.run("pytest", "-q", *session.posargs)


@nox.session(python="3.11")
def docs(session):
    session.install("-e", ".[test,docs]")
    session.run("python", "-m", "sphinx", "-W", "-b", "html", "docs", "docs/_build/html")
