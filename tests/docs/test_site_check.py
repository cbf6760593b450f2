"""The built-site check finds what a reader would hit, and the API reference lists every name.

No Sphinx build here (too slow): the checker runs on small HTML trees written by the tests,
and the API reference is read as reStructuredText.
"""

import importlib
import re
import sys

import pytest

from checkout import require  # noqa: E402

DOCS = require("docs/_ext").parent
sys.path.insert(0, str(DOCS / "_ext"))

from public_api import PUBLIC_MODULES, api_pages, canonical_name, public_names  # noqa: E402
from site_check import check_site  # noqa: E402

PAGE = """<!DOCTYPE html><html><head>
<link rel="stylesheet" href="{up}_static/theme.css">
<script src="{up}_static/theme.js"></script>
<link rel="stylesheet" href="https://example.org/remote.css">
</head><body>
{body}
</body></html>
"""

API = {"pkg.mod.Thing": "pkg.mod.Thing", "pkg.Thing": "pkg.mod.Thing"}


def write(root, rel, body="", up=""):
    path = root / rel
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(PAGE.format(up=up, body=body))


@pytest.fixture
def site(tmp_path):
    """A good site: index, a guide page with sections, an image, an API page."""
    (tmp_path / "_static").mkdir()
    (tmp_path / "_static" / "theme.css").write_text("body {}")
    (tmp_path / "_static" / "theme.js").write_text("")
    # the theme ships HTML templates among its assets: not pages
    (tmp_path / "_static" / "macros.html").write_text('<link href="{{ pathto(x) }}">')
    (tmp_path / "_images").mkdir()
    (tmp_path / "_images" / "fig.png").write_bytes(b"\x89PNG")
    write(tmp_path, "index.html", """
<a href="guide/intro.html#usage">usage</a> <a href="guide/">guide folder</a>
<a href="api/generated/pkg.mod.Thing.html#pkg.mod.Thing">Thing</a>
<a href="#top" id="top">top</a> <a href="mailto:someone@example.org">mail</a>
<a href="https://example.org/page.html#nowhere">elsewhere</a>
<a href="search.html?q=automaton">search</a> <a href="">empty</a>
""")
    write(tmp_path, "search.html")
    write(tmp_path, "guide/index.html", '<a href="intro.html">intro</a>', up="../")
    write(tmp_path, "guide/intro.html", """
<section id="usage"><h2>Usage</h2><img src="../_images/fig.png" alt="figure">
<a href="../index.html">home</a> <a name="legacy"></a> <a href="#legacy">legacy</a></section>
""", up="../")
    write(tmp_path, "api/generated/pkg.mod.Thing.html",
          '<dl><dt id="pkg.mod.Thing">class Thing</dt></dl>', up="../../")
    return tmp_path


def test_a_good_site_passes(site):
    assert check_site(site, API) == []


def test_a_broken_link_is_found(site):
    write(site, "guide/more.html", '<a href="../guide/missing.html">gone</a>', up="../")
    problems = check_site(site, API)
    assert len(problems) == 1
    assert "guide/more.html" in problems[0] and "broken link" in problems[0]
    assert "guide/missing.html does not exist" in problems[0]


def test_a_missing_image_is_found(site):
    write(site, "guide/figures.html", '<img src="../_images/other.png">', up="../")
    problems = check_site(site, API)
    assert problems == [f"guide/figures.html:{problems[0].split(':')[1]}: broken image "
                        "'../_images/other.png': _images/other.png does not exist"]


def test_missing_scripts_and_stylesheets_are_found(site):
    (site / "_static" / "theme.js").unlink()
    problems = check_site(site, API)
    # every page loads the script
    assert len(problems) == len(list(site.rglob("*.html"))) - 1
    assert all("broken script" in p and "_static/theme.js" in p for p in problems)


def test_a_missing_anchor_is_found(site):
    write(site, "guide/links.html", '<a href="intro.html#install">install</a> '
          '<a href="#here">here</a>', up="../")
    problems = check_site(site, API)
    assert len(problems) == 2
    assert "no id 'install' in guide/intro.html" in problems[0]
    assert "no id 'here' in guide/links.html" in problems[1]


def test_a_link_outside_the_site_is_found(site):
    write(site, "away.html", '<a href="../../elsewhere/index.html">up and away</a>')
    problems = check_site(site, API)
    assert len(problems) == 1 and "points outside the site" in problems[0]


def test_a_missing_api_page_is_found(site):
    pages = {**API, "pkg.mod.helper": "pkg.mod.helper", "pkg.helper": "pkg.mod.helper"}
    problems = check_site(site, pages)
    assert problems == [
        "missing API page for pkg.mod.helper: api/generated/pkg.mod.helper.html does not exist",
        "missing API page for pkg.helper (documented as pkg.mod.helper): "
        "api/generated/pkg.mod.helper.html does not exist"]


def test_an_api_page_without_the_object_is_found(site):
    write(site, "api/generated/pkg.mod.Thing.html", "<p>nothing described</p>", up="../../")
    problems = check_site(site, API)
    # the index's link to the object's anchor breaks too
    assert any("no element with id 'pkg.mod.Thing'" in p for p in problems)
    assert any("missing anchor" in p and p.startswith("index.html") for p in problems)


def test_by_default_every_public_name_is_checked(site):
    problems = check_site(site)
    missing = {p.split()[4].rstrip(":") for p in problems if p.startswith("missing API page")}
    assert missing == {f"{m}.{n}" for m, n in public_names()}


# -- the API reference is complete --------------------------------------------------------

def api_entries():
    """``{module: (autosummary entries, names of the roles)}`` of docs/api/index.rst."""
    text = (DOCS / "api" / "index.rst").read_text()
    entries, roles, module = {}, {}, None
    in_autosummary = False
    for line in text.splitlines():
        m = re.match(r"\.\. currentmodule:: (\S+)", line)
        if m:
            module = m.group(1)
            continue
        if line.startswith(".. autosummary::"):
            in_autosummary = True
            continue
        if in_autosummary:
            if line.startswith("   :") or not line.strip():
                continue
            if line.startswith("   "):
                entries.setdefault(module, []).append(line.strip())
                continue
            in_autosummary = False
        for name in re.findall(r":(?:class|func|exc|data):`~?([\w.]+)`", line):
            roles.setdefault(module, []).append(name)
    return entries, roles


def test_every_public_name_has_an_entry_in_the_api_reference():
    entries, roles = api_entries()
    documented = {f"{m}.{n}" for m, names in entries.items() for n in names}
    pages = api_pages()
    missing = sorted({page for page in pages.values()} - documented)
    assert not missing, f"public names without an API page in docs/api/index.rst: {missing}"
    stale = sorted(documented - set(pages.values()))
    assert not stale, f"docs/api/index.rst lists names that are not public: {stale}"
    # a name exported again by another subpackage is named in that subpackage's section
    for (module, name), page in pages.items():
        if page != f"{module}.{name}":
            assert page in roles.get(module, []), f"{module}.{name} not named under {module}"


def test_each_page_documents_the_object_its_names_export():
    for (module, name), page in api_pages().items():
        home, _, attr = page.rpartition(".")
        assert home in PUBLIC_MODULES and attr == name
        assert getattr(importlib.import_module(home), name) is getattr(
            importlib.import_module(module), name)


def test_a_reexport_is_documented_where_it_is_defined():
    assert canonical_name("skautomata", "StochasticAutomatonClassifier") == (
        "skautomata.automaton.StochasticAutomatonClassifier")
    assert canonical_name("skautomata.benchmark", "brier_score") == "skautomata.metrics.brier_score"
    assert canonical_name("skautomata.benchmark", "orchard_transition_mask") == (
        "skautomata.orchard.orchard_transition_mask")
    # defined in the private core, exported by the package and by skautomata.automaton
    assert canonical_name("skautomata.automaton", "RecoveryMode") == (
        "skautomata.automaton.RecoveryMode")
