"""The robot page's list of the estimators a model file reads is TRUSTED_TYPES itself."""

import sys

import pytest

pytest.importorskip("sphinx")  # the docs extra

from checkout import require  # noqa: E402

DOCS = require("docs/_ext").parent
sys.path.insert(0, str(DOCS / "_ext"))

from docutils import nodes  # noqa: E402
from docutils.core import publish_doctree  # noqa: E402
from docutils.utils import Reporter  # noqa: E402
from trusted_types import trusted_lines  # noqa: E402

from skautomata.inference import TRUSTED_TYPES  # noqa: E402


def _listed(types=None):
    tree = publish_doctree("\n".join(trusted_lines(types)), settings_overrides={
        "report_level": Reporter.INFO_LEVEL + 1, "halt_level": Reporter.WARNING_LEVEL})
    return [n.astext() for n in tree.findall(nodes.literal)]


def test_the_page_lists_the_estimators_on_the_list_and_no_other():
    listed = _listed()
    assert {"GaussianNB", "LogisticRegression", "GaussianMixture", "StandardScaler"} <= set(listed)
    # every listed name is the last part of an entry of TRUSTED_TYPES, once
    assert len(listed) == len(set(listed))
    assert set(listed) <= {t.rpartition(".")[2] for t in TRUSTED_TYPES}
    # the internals and containers are not estimators to list
    assert not {"Tree", "ndarray", "dict", "HalfBinomialLoss", "KDTree"} & set(listed)


def test_the_page_follows_the_list():
    without = tuple(t for t in TRUSTED_TYPES if t != "sklearn.naive_bayes.GaussianNB")
    assert "GaussianNB" not in _listed(without)
    assert _listed(("sklearn.svm._classes.LinearSVC",)) == ["LinearSVC"]
