"""The ladder in the imports: every rung stands on the ground floor and no rung reaches past it.

- ``theory`` imports no other package of needlebath (only the ground floor);
- ``dsmc`` and ``explicit_md`` import neither each other nor ``validation`` or the CLI
  (the DSMC's plan may ask the theory for its time scales);
- the ground floor (``needlebath/`` outside ``cli/`` and ``__main__``) imports no rung, but for
  one documented exception (:data:`EXCEPTIONS`): ``needlebath.predict``, a thin function that
  imports ``validation.predict`` inside the call, so that ``needlebath.predict(scene)`` works.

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


#: (file, function) -> the rung it may import inside that function, and nowhere else.
EXCEPTIONS = {("needlebath/__init__.py", "predict"): "validation"}


def _imports(path: Path, package: str) -> set[str]:
    """The needlebath subpackages a module imports (``needlebath.X...`` -> X; relative imports
    inside a rung resolve to the rung itself)."""
    tree = ast.parse(path.read_text(), filename=str(path))
    rel = path.resolve().relative_to(ROOT).as_posix() if path.resolve().is_relative_to(ROOT) else None
    allowed = {n for (f, fn), n in EXCEPTIONS.items() if f == rel}
    skip = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef) and (rel, node.name) in EXCEPTIONS and node in tree.body:
            for sub in ast.walk(node):
                if isinstance(sub, ast.ImportFrom) and not sub.level and \
                        (sub.module or "").split(".")[:2] == ["needlebath", EXCEPTIONS[(rel, node.name)]]:
                    skip.add(id(sub))
    names = set()
    for node in ast.walk(tree):
        if id(node) in skip:
            continue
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


def test_the_one_exception_is_the_thin_predict_function():
    """needlebath.predict may import validation.predict inside its body; the same import at the
    root's top level, or in another function, is still caught."""
    import textwrap
    path = ROOT / "needlebath" / "__init__.py"
    assert "validation" not in _imports(path, "needlebath")
    tree = ast.parse(path.read_text())
    fn = [n for n in tree.body if isinstance(n, ast.FunctionDef) and n.name == "predict"]
    assert len(fn) == 1 and len(fn[0].body) <= 3, "the exception is for a thin function only"
    probe = ROOT / "needlebath" / "_layout_probe.py"
    try:
        probe.write_text(textwrap.dedent("""
            def predict():
                from needlebath.validation.predict import predict
        """))
        assert _imports(probe, "needlebath") == {"validation"}
    finally:
        probe.unlink()


def test_the_check_reads_imports_inside_functions(tmp_path):
    probe = tmp_path / "probe.py"
    probe.write_text("def f():\n    from needlebath.explicit_md import run\n    import needlebath.validation.x\n")
    assert _imports(probe, "dsmc") == {"explicit_md", "validation"}


# --- the repository stands alone, and its import names come from packaging alone ----------

#: References that lead out of the repository (spelled in pieces, so that this file does not
#: match itself): the steering folder beside the checkout, the machine's work folder, and the
#: physics notes by their old name (they are docs/physics.md).
OUTSIDE = ("../" + "shared", "shared" + "/bench", "/wo" + "rk/", "PHYSICS" + ".md")


def _tracked_text_files():
    """The files git tracks (or, outside a git checkout, every file below the root but the
    virtual environments and caches), read as text where they are text."""
    import subprocess
    try:
        out = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, check=True, timeout=60)
        paths = [ROOT / p for p in out.stdout.decode().split("\0") if p]
    except (OSError, subprocess.CalledProcessError):
        skip = {".git", ".venv", "venv", "__pycache__", "build"}
        paths = [p for p in ROOT.rglob("*") if p.is_file() and not skip & set(p.relative_to(ROOT).parts)]
    for path in paths:
        try:
            yield path, path.read_text()
        except (UnicodeDecodeError, OSError):
            continue


def test_no_reference_leads_outside_the_repository():
    bad = [f"{path.relative_to(ROOT)}:{n}: {line.strip()[:80]}"
           for path, text in _tracked_text_files() for n, line in enumerate(text.splitlines(), 1)
           if any(ref in line for ref in OUTSIDE)]
    assert not bad, "references outside the repository (the physics notes are docs/physics.md):\n" + "\n".join(bad)


def test_the_physics_notes_are_in_the_repository_with_the_sections_the_code_names():
    import re
    notes = (ROOT / "docs" / "physics.md").read_text()
    headings = set(re.findall(r"^#+ (.+)$", notes, flags=re.M))
    named = set()
    for path, text in _tracked_text_files():
        named |= set(re.findall(r'docs/physics\.md,? \(?"([^"]+)"', " ".join(text.split())))
    assert named, "no reference to a section of docs/physics.md was found"
    assert named <= headings, f"sections named but not in docs/physics.md: {sorted(named - headings)}"


def _python(code, cwd, *args):
    import subprocess
    import sys
    import os
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    return subprocess.run([sys.executable, *args, "-c", code] if code else [sys.executable, *args], cwd=cwd,
                          env=env, capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize("name", ["needlebath.needlebath", "needlebath.tests", "needlebath.benchmarks"])
@pytest.mark.parametrize("where", ["outside", "root"])
def test_checkout_folders_are_no_subpackages(name, where, tmp_path):
    out = _python(f"import {name}", tmp_path if where == "outside" else ROOT)
    assert out.returncode != 0 and ("ModuleNotFoundError" in out.stderr or "source checkout" in out.stderr), (
        out.stdout, out.stderr[-500:])


def _installed_from_the_checkout() -> bool:
    """True for an editable install of this checkout: the method packages are its folders."""
    import needlebath.theory
    return Path(needlebath.theory.__file__).resolve().parent == ROOT / "theory"


def test_python_dash_m_needlebath_in_the_checkout_root():
    """From the checkout's root ``python -m needlebath`` finds the root's needlebath/ folder
    first. With an editable install of this checkout that folder is the package and the
    command works; with any other install it is half a package and must say so at once."""
    out = _python(None, ROOT, "-m", "needlebath", "--help")
    if _installed_from_the_checkout():
        assert out.returncode == 0 and "usage: needlebath" in out.stdout, out.stderr[-500:]
    else:
        assert out.returncode == 1 and "source checkout" in out.stderr and "pip install" in out.stderr, out.stderr
        assert "No module named 'needlebath." not in out.stderr  # not a later, obscure failure


def test_the_tests_import_the_installed_package():
    """Not the checkout's bare needlebath/ folder: its methods are there, mapped by packaging."""
    import importlib.metadata

    import needlebath
    import needlebath.dsmc
    import needlebath.theory
    dist = importlib.metadata.distribution("needlebath")
    assert dist.version == needlebath.__version__
    assert Path(needlebath.dsmc.__file__).resolve().parent.name == "dsmc"
    assert not hasattr(needlebath, "needlebath")


def _production_modules():
    for path in sorted(ROOT.rglob("*.py")):
        rel = path.relative_to(ROOT).parts
        if rel[0] in ("tests", "benchmarks", "build", "docs") or rel[0].startswith("."):
            continue
        yield path


def _knows_pytest(path: Path) -> list[str]:
    tree = ast.parse(path.read_text(), filename=str(path))
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [a.name for a in node.names if a.name.split(".")[0] in ("pytest", "_pytest")]
        elif isinstance(node, ast.ImportFrom) and (node.module or "").split(".")[0] in ("pytest", "_pytest"):
            found.append(node.module)
        elif isinstance(node, ast.Constant) and node.value in ("pytest", "_pytest"):
            found.append(repr(node.value))  # e.g. "pytest" in sys.modules
    return found


def test_production_code_does_not_know_its_tests():
    modules = list(_production_modules())
    assert any(p.parent.name == "cli" for p in modules) and any(p.parent.name == "dsmc" for p in modules)
    bad = [f"{p.relative_to(ROOT)}: {', '.join(found)}" for p in modules if (found := _knows_pytest(p))]
    assert not bad, "; ".join(bad)


def test_the_pytest_check_sees_a_test_runner_check(tmp_path):
    probe = tmp_path / "probe.py"
    probe.write_text("import sys\ndef f():\n    return 'pytest' in sys.modules\n")
    assert _knows_pytest(probe) == ["'pytest'"]
