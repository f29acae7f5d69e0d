"""mkdocs hooks: the site's home page is the README (one text, no copy to keep in step), with
its links into docs/ made relative to the docs directory."""

from __future__ import annotations

import pathlib
import re

ROOT = pathlib.Path(__file__).resolve().parents[1]


def readme_as_home() -> str:
    """README.md with ``[text](docs/x)`` links turned into ``[text](x)`` (the site's docs_dir is
    docs/); a link to a docs page not written yet (another area's page still to come) becomes
    plain text naming its file, so the strict build does not fail on it."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")

    def relink(match: re.Match) -> str:
        label, target = match.group(1), match.group(2)
        page = target.split("#", 1)[0]
        if (ROOT / "docs" / page).exists():
            return f"[{label}]({target})"
        return f"{label} (`docs/{page}`)"

    return re.sub(r"\[([^\]]+)\]\(docs/([^)]+)\)", relink, text)


def on_page_markdown(markdown, page, config, files):  # noqa: ARG001 - the mkdocs hook signature
    if page.file.src_uri == "index.md":
        return readme_as_home()
    return markdown
