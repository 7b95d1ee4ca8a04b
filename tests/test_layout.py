"""The ladder in the imports: every rung stands on the ground floor and no rung reaches past it.

- ``theory`` imports no other package of needlebath (only the ground floor);
- ``dsmc`` and ``explicit_md`` import neither each other nor ``validation`` or the CLI
  (the DSMC's plan may ask the theory for its time scales);
- the ground floor (``needlebath/`` outside ``cli/`` and ``__main__``) imports no rung.

Read from the source with :mod:`ast`, so imports inside functions count too.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
RUNGS = ("theory", "dsmc", "explicit_md", "validation")

#: package folder -> the needlebath packages its modules must not import
FORBIDDEN = {
    "theory": {"dsmc", "explicit_md", "validation", "cli"},
    "dsmc": {"explicit_md", "validation", "cli"},
    "explicit_md": {"dsmc", "validation", "cli"},
    "needlebath": set(RUNGS) | {"cli"},
}


def _imports(path: Path, package: str) -> set[str]:
    """The needlebath subpackages a module imports (``needlebath.X...`` -> X; relative imports
    inside a rung resolve to the rung itself)."""
    tree = ast.parse(path.read_text(), filename=str(path))
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            mods = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                names.add(package)
                continue
            mods = [node.module or ""]
            mods += [f"{node.module}.{a.name}" for a in node.names]  # from needlebath import dsmc
        else:
            continue
        for mod in mods:
            parts = mod.split(".")
            if parts[0] == "needlebath" and len(parts) > 1:
                names.add(parts[1])
            elif parts[0] in RUNGS:  # a top-level name that only exists in a source checkout
                names.add(parts[0])
    return names


def _modules(folder: str):
    base = ROOT / folder
    for path in sorted(base.rglob("*.py")):
        rel = path.relative_to(base)
        if folder == "needlebath" and (rel.parts[0] == "cli" or rel.name == "__main__.py"):
            continue  # the command line stands above every rung
        yield path


@pytest.mark.parametrize("folder", sorted(FORBIDDEN))
def test_no_rung_reaches_past_the_ground_floor(folder):
    bad = []
    for path in _modules(folder):
        found = _imports(path, folder) & FORBIDDEN[folder]
        if found:
            bad.append(f"{path.relative_to(ROOT)} imports {', '.join(sorted(found))}")
    assert not bad, "; ".join(bad)


def test_the_check_reads_imports_inside_functions(tmp_path):
    probe = tmp_path / "probe.py"
    probe.write_text("def f():\n    from needlebath.explicit_md import run\n    import needlebath.validation.x\n")
    assert _imports(probe, "dsmc") == {"explicit_md", "validation"}
