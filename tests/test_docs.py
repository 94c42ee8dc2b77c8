"""The documentation site (mkdocs.yml, docs/) and the README: every public module has an API page,
every relative link points at a file and heading that exist, and the site builds with warnings as
errors (``mkdocs build --strict``, ``pip install ".[docs]"``)."""

from __future__ import annotations

import os
import re
import subprocess
import sys
import unicodedata
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "python" / "telesar"
DOCS = ROOT / "docs"

DIRECTIVE = re.compile(r"^:::\s+(telesar[\w.]*)\s*$", re.MULTILINE)
LINK = re.compile(r"!?\[(?:[^\[\]]|\[[^\]]*\])*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
FENCE = re.compile(r"^(```|~~~).*?^\1[ \t]*$", re.MULTILINE | re.DOTALL)
INDENTED_CODE = re.compile(r"(?:^(?: {4}|\t).*\n?)+", re.MULTILINE)
INLINE_CODE = re.compile(r"(`+)(?:(?!\1).)+?\1", re.DOTALL)
HEADING = re.compile(r"^(#{1,6})[ \t]+(.+?)[ \t#]*$", re.MULTILINE)


def public_modules() -> set[str]:
    """Every module of the telesar package by its dotted name, read from the file tree (nothing
    imported): private ones (a part starting with "_") left out, but for the C++ core's stub."""
    names = set()
    for path in PACKAGE.rglob("*.py*"):
        if path.suffix not in (".py", ".pyi") or "__pycache__" in path.parts:
            continue
        parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        if any(part.startswith("_") and part != "_core" for part in parts):
            continue
        names.add(".".join(parts))
    return names


def site_pages() -> list[Path]:
    return sorted(DOCS.rglob("*.md"))


def documented_modules() -> dict[str, Path]:
    """Each ``::: telesar...`` directive of the site's pages: its object, on which page."""
    found = {}
    for page in site_pages():
        for name in DIRECTIVE.findall(page.read_text(encoding="utf-8")):
            found.setdefault(name, page)
    return found


def prose(text: str) -> str:
    """Markdown without its code: fenced and indented blocks, inline code spans."""
    text = FENCE.sub("", text)
    text = INDENTED_CODE.sub("", text)
    return INLINE_CODE.sub("", text)


def heading_text(raw: str) -> str:
    text = re.sub(r"!?\[([^\]]*)\]\([^)]*\)", r"\1", raw)  # a link: its text
    return text.replace("`", "").replace("*", "")


def mkdocs_slug(text: str) -> str:
    """Python-Markdown's toc slug (mkdocs' default): ASCII, word characters, '-' between words."""
    text = unicodedata.normalize("NFKD", text).encode("ascii", "ignore").decode("ascii")
    text = re.sub(r"[^\w\s-]", "", text).strip().lower()
    return re.sub(r"[-\s]+", "-", text)


def github_slug(text: str) -> str:
    """GitHub's heading anchor: lower case, punctuation dropped, each space a '-'."""
    return re.sub(r"[^\w\- ]", "", text.strip().lower()).replace(" ", "-")


def anchors(page: Path, slug) -> set[str]:
    text = FENCE.sub("", page.read_text(encoding="utf-8"))
    found = set()
    for _, raw in HEADING.findall(text):
        base = slug(heading_text(raw))
        anchor, n = base, 0
        while anchor in found:  # a repeated heading: -1, -2 on GitHub, _1, _2 in mkdocs
            n += 1
            anchor = f"{base}-{n}" if slug is github_slug else f"{base}_{n}"
        found.add(anchor)
    return found


def relative_links(page: Path) -> list[str]:
    links = LINK.findall(prose(page.read_text(encoding="utf-8")))
    return [link for link in links if not re.match(r"^[a-z][a-z0-9+.-]*:", link)]


def link_problems(page: Path) -> list[str]:
    """What is wrong with each relative link of ``page``: no such file, or no such anchor in it
    (GitHub's anchors for the README, the site's for its pages; an API page's anchors are the
    objects of its ``:::`` directives)."""
    slug = github_slug if page.parent == ROOT else mkdocs_slug
    problems = []
    documented = documented_modules()
    for link in relative_links(page):
        target, _, anchor = link.partition("#")
        path = (page.parent / target).resolve() if target else page
        where = f"{page.relative_to(ROOT)}: ({link})"
        if not path.exists():
            problems.append(f"{where}: no file {path}")
            continue
        if not anchor or path.suffix != ".md":
            continue
        if anchor.startswith("telesar"):  # an object rendered by mkdocstrings
            owner = [m for m in documented if anchor == m or anchor.startswith(m + ".")]
            if not any(documented[m] == path for m in owner):
                problems.append(f"{where}: {path.name} renders no {anchor}")
        elif anchor not in anchors(path, slug):
            problems.append(f"{where}: no heading #{anchor} in {path.name}")
    return problems


def test_every_public_module_has_an_api_page():
    modules = public_modules()
    assert {"telesar", "telesar._core", "telesar.sim", "telesar.hw.can_arm"} <= modules
    missing = sorted(modules - set(documented_modules()))
    assert not missing, (
        f"public modules without a '::: module' directive in docs/api/*.md: {missing} "
        "(add each to its package's page, docs/api/, and to docs/api/index.md)"
    )


def test_directives_name_modules_that_exist():
    modules = public_modules()
    unknown = sorted(
        (name, str(page.relative_to(ROOT)))
        for name, page in documented_modules().items()
        if not any(name == m or name.startswith(m + ".") for m in modules)
    )
    assert not unknown, f"'::: name' directives of no telesar module: {unknown}"


def test_slugs_are_the_sites_and_githubs():
    assert mkdocs_slug("Over a network: delay, jitter, loss; none, tdpa, wave") == (
        "over-a-network-delay-jitter-loss-none-tdpa-wave"
    )
    assert mkdocs_slug("On the real arm: telesar hw teleop --bilateral") == (
        "on-the-real-arm-telesar-hw-teleop-bilateral"
    )
    assert github_slug("On the real arm: telesar hw teleop --bilateral") == (
        "on-the-real-arm-telesar-hw-teleop---bilateral"
    )
    assert github_slug("The bilateral loop in C++") == "the-bilateral-loop-in-c"


def test_link_check_finds_broken_links(tmp_path, monkeypatch):
    monkeypatch.setattr(sys.modules[__name__], "ROOT", tmp_path)
    (tmp_path / "docs").mkdir()
    (tmp_path / "docs" / "a.md").write_text("# A\n\n## Two words\n", encoding="utf-8")
    readme = tmp_path / "README.md"
    readme.write_text(
        "[ok](docs/a.md) [ok](docs/a.md#two-words) [gone](docs/b.md) [no](docs/a.md#three)\n"
        "`[code](docs/c.md)` [web](https://example.org/x.md)\n\n    [indented](docs/d.md)\n",
        encoding="utf-8",
    )
    problems = link_problems(readme)
    assert len(problems) == 2, problems
    assert "no file" in problems[0] and "b.md" in problems[0]
    assert "no heading #three" in problems[1]


@pytest.mark.parametrize(
    "page",
    [ROOT / "README.md", *site_pages()],
    ids=lambda p: str(p.relative_to(ROOT)),
)
def test_relative_links_resolve(page):
    assert not link_problems(page)


@pytest.mark.slow
def test_site_builds_strict(tmp_path):
    pytest.importorskip("mkdocs", reason='the site needs the docs extra: pip install ".[docs]"')
    pytest.importorskip("mkdocstrings_handlers.python", reason='pip install ".[docs]"')
    pytest.importorskip("mkdocs_jupyter", reason='pip install ".[docs]"')
    site = tmp_path / "site"
    env = dict(os.environ, NO_MKDOCS_2_WARNING="1")
    env.pop("TELESAR_DOCS_EXECUTE", None)  # the notebooks as stored: the tests execute them
    result = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(site)],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    core = (site / "api" / "core" / "index.html").read_text(encoding="utf-8")
    assert "ImpedanceController" in core and "F_ext_WT" in core
    assert (site / "notebooks" / "01_step_response" / "index.html").exists()
    method = (site / "method" / "index.html").read_text(encoding="utf-8")
    assert "arithmatex" in method  # the equations, typeset by MathJax in the browser
