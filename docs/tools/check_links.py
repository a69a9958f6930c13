"""Check the links inside the built documentation: every relative ``href`` and ``src`` of
every page must name a file of the site, and every ``#fragment`` an element id of its
target page. External links are not followed (the site must build without a network).

Run: ``python docs/tools/check_links.py docs/_build/html``; prints the broken links and
exits with 1 when there is one.
"""

from __future__ import annotations

import sys
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urlsplit

#: attributes that hold a link, by tag
LINK_ATTRIBUTES = {
    "a": "href",
    "link": "href",
    "img": "src",
    "script": "src",
    "source": "src",
    "iframe": "src",
}


class _Page(HTMLParser):
    """The links and the element ids of one page."""

    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.links, self.ids = [], set()

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        for key in ("id", "name"):
            if attrs.get(key):
                self.ids.add(attrs[key])
        target = attrs.get(LINK_ATTRIBUTES.get(tag, ""))
        if target:
            self.links.append(target)


def parse(path: Path) -> _Page:
    page = _Page()
    page.feed(path.read_text(encoding="utf-8", errors="replace"))
    return page


def internal(link: str) -> bool:
    parts = urlsplit(link)
    return not (parts.scheme or parts.netloc or link.startswith(("data:", "javascript:")))


def site_pages(root: Path) -> list[Path]:
    """The pages of the site (not the theme's templates copied under _static)."""
    return [p for p in sorted(root.rglob("*.html")) if p.relative_to(root).parts[0] != "_static"]


def broken_links(root: Path) -> list[str]:
    """'page: link (why)' for every internal link of the site at ``root`` that is broken."""
    pages = {p.resolve(): parse(p) for p in site_pages(root)}
    broken = []
    for path, page in pages.items():
        for link in page.links:
            if not internal(link):
                continue
            parts = urlsplit(link)
            target = (path.parent / unquote(parts.path)).resolve() if parts.path else path
            if target.is_dir():
                target = target / "index.html"
            where = f"{path.relative_to(root.resolve())}: {link}"
            if not target.exists():
                broken.append(f"{where} (no such file)")
            elif parts.fragment and target.suffix == ".html":
                ids = pages[target].ids if target in pages else parse(target).ids
                if unquote(parts.fragment) not in ids:
                    broken.append(f"{where} (no element with that id)")
    return broken


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    root = Path(argv[0] if argv else "docs/_build/html")
    if not (root / "index.html").exists():
        print(f"{root} holds no built site", file=sys.stderr)
        return 1
    broken = broken_links(root)
    for line in broken:
        print(line)
    n_pages = len(site_pages(root))
    print(f"{len(broken)} broken internal links in {n_pages} pages")
    return 1 if broken else 0


if __name__ == "__main__":
    raise SystemExit(main())
