"""The minimum-versions constraints pin exactly the declared floors."""

import sys

from packaging.requirements import Requirement
from packaging.version import Version

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10: pytest's own TOML reader
    import tomli as tomllib

from checkout import require  # noqa: E402

ROOT = require("pyproject.toml", ".ci/minimum-versions.txt").parent
CONSTRAINTS = ROOT / ".ci" / "minimum-versions.txt"


def _declared():
    dependencies = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["dependencies"]
    return [Requirement(d) for d in dependencies]


def _pinned():
    lines = [line.split("#", 1)[0].strip() for line in CONSTRAINTS.read_text().splitlines()]
    return {(r := Requirement(line)).name.lower(): r for line in lines if line}


def test_the_constraints_pin_every_declared_floor_and_nothing_else():
    declared, pinned = _declared(), _pinned()
    assert sorted(r.name.lower() for r in declared) == sorted(pinned)
    for requirement in declared:
        (floor,) = [s for s in requirement.specifier if s.operator == ">="]
        (pin,) = pinned[requirement.name.lower()].specifier
        assert pin.operator == "==" and Version(pin.version) == Version(floor.version), (
            requirement, pin)

