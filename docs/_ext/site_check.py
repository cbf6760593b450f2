"""A check of the built HTML site: internal links resolve, and every public name has a page.

:func:`check_site` lists the problems; as a Sphinx extension, each problem of the finished
HTML build is a warning, so that ``sphinx -W`` fails on it.
"""

from __future__ import annotations

import functools
import os
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urlsplit

#: (tag, attribute) pairs that point at another file of the site.
LINK_ATTRIBUTES = {("a", "href"), ("link", "href"), ("area", "href"), ("img", "src"),
                   ("script", "src"), ("source", "src"), ("iframe", "src"), ("embed", "src"),
                   ("video", "src"), ("audio", "src"), ("image", "href"), ("object", "data")}

#: What a missing target of each tag is called in a problem.
_WHAT = {"img": "image", "image": "image", "script": "script", "link": "stylesheet or link",
         "source": "media", "video": "media", "audio": "media"}


class _Page(HTMLParser):
    """The ids of one HTML page and the links it holds."""

    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.ids = set()
        self.links = []  # (tag, url, line)

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        for key in ("id",) + (("name",) if tag == "a" else ()):
            if attrs.get(key):
                self.ids.add(attrs[key])
        for t, attr in LINK_ATTRIBUTES:
            if tag == t and attrs.get(attr) is not None:
                self.links.append((tag, attrs[attr], self.getpos()[0]))

    handle_startendtag = handle_starttag


def _parse(path):
    page = _Page()
    page.feed(path.read_text(encoding="utf-8", errors="replace"))
    page.close()
    return page


def _is_external(url):
    parts = urlsplit(url)
    return bool(parts.scheme) or url.startswith("//")


def check_links(html_dir):
    """Every internal ``href``/``src`` of every HTML page resolves to a file (and anchor).

    Parameters
    ----------
    html_dir : str or Path
        The HTML output folder.

    Returns
    -------
    problems : list of str
        One line per broken link, missing file or missing anchor, naming the page.
    """
    root = os.path.realpath(html_dir)
    # _static holds the theme's assets, its HTML templates among them: not pages of the site
    pages = {os.path.normpath(str(p)): _parse(p) for p in sorted(Path(root).rglob("*.html"))
             if p.relative_to(root).parts[0] != "_static"}
    is_file = functools.lru_cache(maxsize=None)(os.path.isfile)
    problems = []
    for page_path, page in pages.items():
        where = os.path.relpath(page_path, root)
        for tag, url, line in page.links:
            url = url.strip()
            if not url or _is_external(url):
                continue
            parts = urlsplit(url)
            target = page_path if not parts.path else os.path.normpath(
                os.path.join(os.path.dirname(page_path), unquote(parts.path)))
            if parts.path and os.path.isdir(target):
                target = os.path.join(target, "index.html")
            what = _WHAT.get(tag, "link")
            if os.path.commonpath([root, target]) != root:
                problems.append(f"{where}:{line}: {what} {url!r} points outside the site")
                continue
            if not is_file(target):
                problems.append(f"{where}:{line}: broken {what} {url!r}: "
                                f"{os.path.relpath(target, root)} does not exist")
                continue
            anchor = unquote(parts.fragment)
            if anchor and target.endswith(".html"):
                if target not in pages:
                    pages[target] = _parse(Path(target))
                if anchor not in pages[target].ids:
                    problems.append(f"{where}:{line}: missing anchor {url!r}: no id "
                                    f"{anchor!r} in {os.path.relpath(target, root)}")
    return problems


def check_api_pages(html_dir, pages):
    """Every public name has its API page, holding the object's description.

    Parameters
    ----------
    html_dir : str or Path
        The HTML output folder.
    pages : dict
        Public full name -> full name of the page documenting it
        (``api/generated/<page>.html`` with an element of that id).

    Returns
    -------
    problems : list of str
    """
    root = Path(html_dir)
    problems = []
    for public, page in pages.items():
        path = root / "api" / "generated" / f"{page}.html"
        also = "" if public == page else f" (documented as {page})"
        if not path.is_file():
            problems.append(f"missing API page for {public}{also}: "
                            f"api/generated/{page}.html does not exist")
        elif page not in _parse(path).ids:
            problems.append(f"API page api/generated/{page}.html does not describe {public}"
                            f"{also}: no element with id {page!r}")
    return problems


def check_site(html_dir, pages=None):
    """Every problem of the built site: broken internal links and missing API pages.

    Parameters
    ----------
    html_dir : str or Path
        The HTML output folder.
    pages : dict, default=None
        Public full name -> full name of its page; ``None``: every name of the
        ``__all__`` lists of :data:`public_api.PUBLIC_MODULES`.

    Returns
    -------
    problems : list of str
        Empty for a good site.
    """
    if pages is None:
        from public_api import api_pages

        pages = {f"{m}.{n}": page for (m, n), page in api_pages().items()}
    return check_links(html_dir) + check_api_pages(html_dir, pages)


def _on_build_finished(app, exception):
    if exception is not None or app.builder.format != "html":
        return
    from sphinx.util import logging

    logger = logging.getLogger(__name__)
    for problem in check_site(app.outdir):
        logger.warning(f"site check: {problem}", type="site_check")


def setup(app):
    app.connect("build-finished", _on_build_finished)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
