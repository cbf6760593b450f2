"""The repository's own files that some tests read (docs, examples, notebooks, benchmark
scripts, the README, pyproject): beside the tests in a checkout or an extracted sdist, absent
when the tests run against an installed wheel, where those tests skip and say why."""

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def require(*relpaths):
    """Skip the calling test module (called at import) or test unless every path exists.

    Returns the first path, resolved against the repository root.
    """
    missing = [p for p in relpaths if not (ROOT / p).exists()]
    if missing:
        pytest.skip(f"needs the repository's {', '.join(missing)}, not beside these tests "
                    "(run them from a checkout or an extracted sdist)", allow_module_level=True)
    return ROOT / relpaths[0]
