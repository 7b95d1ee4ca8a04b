"""The documentation's sources hold together without Sphinx: every name an API page lists
imports, every gallery script parses and has a title, every README section the user guide
includes is in README.md, and the physics notes are where the toctree expects them. The
Sphinx build itself (warnings as errors) is CI's step after the tests (``.ci/run``)."""

import ast
import importlib
import re
from pathlib import Path

import pytest

DOCS = Path(__file__).resolve().parent.parent / "docs"
README = DOCS.parent / "README.md"


def api_names():
    """(page, dotted name) of every entry of the API pages' autosummary lists."""
    out = []
    for page in sorted((DOCS / "api").glob("*.rst")):
        module = None
        in_list = False
        for line in page.read_text().splitlines():
            m = re.match(r"\.\. (?:currentmodule|automodule):: (\S+)", line)
            if m:
                module = m.group(1)
            if line.startswith(".. autosummary::"):
                in_list = True
                continue
            if in_list:
                if line.startswith("   ") and line.strip() and not line.strip().startswith(":"):
                    out.append((page.name, f"{module}.{line.strip()}"))
                elif line.strip() and not line.startswith("   "):
                    in_list = False
    return out


def test_api_pages_list_the_packages():
    names = {n for _, n in api_names()}
    for name in ("needlebath.scene", "needlebath.result", "needlebath.stats", "needlebath.parallel",
                 "needlebath.limits", "needlebath.theory.solve", "needlebath.dsmc.run", "needlebath.explicit_md.run",
                 "needlebath.validation.regress"):
        assert name in names, name


@pytest.mark.parametrize("page,name", api_names())
def test_every_api_entry_imports(page, name):
    try:
        importlib.import_module(name)
        return
    except ModuleNotFoundError:
        pass
    module, attr = name.rsplit(".", 1)
    assert hasattr(importlib.import_module(module), attr), (page, name)


GALLERY = sorted((DOCS / "examples").glob("plot_*.py"))


def test_the_gallery_has_its_four_examples():
    assert len(GALLERY) >= 4
    assert (DOCS / "examples" / "README.txt").is_file()


@pytest.mark.parametrize("script", GALLERY, ids=lambda p: p.name)
def test_gallery_script_parses_and_says_its_budget_is_small(script):
    tree = ast.parse(script.read_text())
    doc = ast.get_docstring(tree)
    assert doc and re.match(r"\S.*\n=+\n", doc), "a sphinx-gallery title"
    assert "small" in doc, "the text says the budget is small"


def test_guide_includes_sections_that_readme_has():
    readme = README.read_text()
    pages = sorted((DOCS / "guide").glob("*.md")) + [DOCS / "index.md"]
    markers = [m for p in pages for m in re.findall(r':(?:start-after|end-before): "(.+)"', p.read_text())]
    assert len(markers) > 20
    for marker in markers:
        assert readme.count(marker) == 1, marker


def test_physics_notes_are_a_markdown_page():
    text = (DOCS / "physics.md").read_text()
    assert text.startswith("# ")
    assert "physics" in (DOCS / "index.md").read_text()
