"""Every public function and class of the packages has a numpydoc docstring: a Parameters
section that lists every parameter (self and cls aside) and a Returns (or Yields) section
where it returns something.

Public means: a name not starting with ``_`` defined in a module whose dotted name has no
part starting with ``_``, plus every name such a module lists in ``__all__``; for a public
class, its public methods too (a property needs a docstring, not sections). A class lists
the parameters of its constructor (a dataclass's or NamedTuple's fields) under Parameters
or Attributes, as numpydoc allows both, or documents a field where it is declared, by a
docstring under it or a ``#:`` comment (as autodoc reads them).

The sections are read by the small parser below, not by numpydoc: numpydoc is in the
``docs`` extra only, and this test belongs to the ``test`` extra that CI and every developer
install, so it must run (never skip) without Sphinx or numpydoc. The Sphinx build, with
numpydoc's own validation, is CI's step after the tests (``.ci/run``).
"""

from __future__ import annotations

import ast
import dataclasses
import importlib
import inspect
import os
import textwrap

import pytest

PACKAGES = ["needlebath", "needlebath.theory", "needlebath.dsmc", "needlebath.explicit_md",
            "needlebath.validation"]

SECTIONS = {"Parameters", "Other Parameters", "Returns", "Yields", "Receives", "Raises", "Warns",
            "Warnings", "See Also", "Notes", "References", "Examples", "Attributes", "Methods"}

#: Public objects still without a complete numpydoc docstring. It only shrinks: an entry
#: that has become complete fails ``test_allowlist_only_shrinks``.
ALLOWLIST: set[str] = set()


def public_modules() -> list[str]:
    """Dotted names of the packages' public modules, found on disk (the method folders are
    mapped under needlebath by package-dir, so the walk starts from each package's folder)."""
    names = []
    for package in PACKAGES:
        root = os.path.dirname(importlib.import_module(package).__file__)
        for folder, subfolders, files in os.walk(root):
            subfolders[:] = sorted(d for d in subfolders if not d.startswith(("_", "."))
                                   and os.path.isfile(os.path.join(folder, d, "__init__.py")))
            rel = os.path.relpath(folder, root)
            prefix = package if rel == "." else package + "." + rel.replace(os.sep, ".")
            for f in sorted(files):
                if f == "__init__.py":
                    names.append(prefix)
                elif f.endswith(".py") and not f.startswith("_"):
                    names.append(prefix + "." + f[:-3])
    return names


def _documentable(obj) -> bool:
    return inspect.isfunction(obj) or inspect.isclass(obj) or hasattr(obj, "py_func")


def public_objects() -> dict[str, object]:
    """Qualified name -> object for every public function, class and public method."""
    found = {}
    for modname in public_modules():
        module = importlib.import_module(modname)
        names = set(getattr(module, "__all__", ()))
        names |= {n for n, o in vars(module).items() if not n.startswith("_") and _documentable(o)
                  and getattr(o, "__module__", None) == modname}
        for name in sorted(names):
            obj = getattr(module, name)
            if not _documentable(obj):
                continue
            home = f"{obj.__module__}.{obj.__qualname__}" if inspect.isclass(obj) or inspect.isfunction(obj) \
                else f"{modname}.{name}"
            found.setdefault(home, obj)
            if inspect.isclass(obj):
                for attr, member in vars(obj).items():
                    if attr.startswith("_"):
                        continue
                    if isinstance(member, (staticmethod, classmethod)):
                        member = member.__func__
                    if inspect.isfunction(member) or isinstance(member, property):
                        found.setdefault(f"{home}.{attr}", member)
    return found


def sections(doc: str) -> dict[str, list[str]]:
    """The numpydoc sections of a cleaned docstring: header -> its lines."""
    lines = doc.splitlines()
    out, current = {}, None
    i = 0
    while i < len(lines):
        line = lines[i].strip()
        if (line in SECTIONS and i + 1 < len(lines) and set(lines[i + 1].strip()) == {"-"}
                and len(lines[i + 1].strip()) >= 3):
            current = line
            out[current] = []
            i += 2
            continue
        if current is not None:
            out[current].append(lines[i])
        i += 1
    return out


def listed_names(lines: list[str]) -> set[str]:
    """The names a Parameters-like section lists: its unindented ``name : type`` lines."""
    names = set()
    for line in lines:
        if not line.strip() or line[0].isspace():
            continue
        head = line.split(" : ")[0] if " : " in line else line
        for name in head.split(","):
            names.add(name.strip().lstrip("*"))
    return names


def parameters(obj) -> list[str]:
    """The names a caller passes: a function's parameters, a class's constructor's."""
    if inspect.isclass(obj):
        if dataclasses.is_dataclass(obj):
            return [f.name for f in dataclasses.fields(obj) if f.init]
        if hasattr(obj, "_fields"):
            return list(obj._fields)
        init = obj.__dict__.get("__init__") or next(
            (c.__dict__["__init__"] for c in obj.__mro__[1:-1] if "__init__" in c.__dict__
             and inspect.isfunction(c.__dict__["__init__"]) and c.__module__.startswith("needlebath")), None)
        if init is None or not inspect.isfunction(init):
            return []
        obj = init
    func = getattr(obj, "py_func", obj)
    return [p for p in inspect.signature(func).parameters if p not in ("self", "cls")]


def documented_fields(cls) -> set[str]:
    """The fields a class body documents where they are declared: a string under the
    declaration, or a ``#:`` comment on its line or the line before."""
    try:
        source = textwrap.dedent(inspect.getsource(cls))
    except (OSError, TypeError):
        return set()
    lines = source.splitlines()
    body = ast.parse(source).body[0].body
    out = set()
    for node, after in zip(body, body[1:] + [None]):
        if isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            name = node.target.id
        elif isinstance(node, ast.Assign) and len(node.targets) == 1 and isinstance(node.targets[0], ast.Name):
            name = node.targets[0].id
        else:
            continue
        has_string = (isinstance(after, ast.Expr) and isinstance(after.value, ast.Constant)
                      and isinstance(after.value.value, str))
        line = lines[node.lineno - 1]
        before = lines[node.lineno - 2].strip() if node.lineno >= 2 else ""
        if has_string or "#:" in line or before.startswith("#:"):
            out.add(name)
    return out


def returns_value(obj) -> bool:
    """Whether a function's own body returns a value or yields (nested defs aside)."""
    func = getattr(obj, "py_func", obj)
    try:
        source = textwrap.dedent(inspect.getsource(func))
    except (OSError, TypeError):
        return False
    tree = ast.parse(source).body[0]

    def walk(node):
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef, ast.Lambda)):
                continue
            if isinstance(child, (ast.Yield, ast.YieldFrom)):
                return True
            if isinstance(child, ast.Return) and child.value is not None and not (
                    isinstance(child.value, ast.Constant) and child.value.value is None):
                return True
            if walk(child):
                return True
        return False

    return walk(tree)


def problems(obj) -> list[str]:
    """What a public object's docstring lacks, in words; empty when it is complete."""
    doc = inspect.getdoc(obj) if not isinstance(obj, property) else (obj.__doc__ or "")
    if not (obj.__doc__ or "").strip():
        return ["no docstring"]
    if isinstance(obj, property):
        return []
    found = sections(doc)
    wanted = parameters(obj)
    listed = listed_names(found.get("Parameters", []) + found.get("Other Parameters", []))
    if inspect.isclass(obj):
        listed |= listed_names(found.get("Attributes", []))
        for base in obj.__mro__[:-1]:
            listed |= documented_fields(base)
    out = []
    missing = [p for p in wanted if p not in listed]
    if missing:
        out.append("parameters not listed: " + ", ".join(missing))
    if not inspect.isclass(obj) and returns_value(obj) and not ({"Returns", "Yields"} & set(found)):
        out.append("no Returns section")
    return out


OBJECTS = public_objects()


def test_the_walk_finds_the_public_api():
    for name in ("needlebath.scene.Scene", "needlebath.theory.gaussian.solve", "needlebath.dsmc.solver.run",
                 "needlebath.explicit_md.solver.run", "needlebath.validation.regress.regress",
                 "needlebath.stats.replica_estimate"):
        assert name in OBJECTS, name
    assert len(OBJECTS) > 250


def test_the_parser_reads_numpydoc():
    def f(scene, collisions, *, seed=None, **options):
        """Run.

        Parameters
        ----------
        scene : Scene
            The scene.
        collisions, seed : int
            Counts.
        **options
            More.

        Returns
        -------
        float
        """
        return 1.0

    assert problems(f) == []
    f.__doc__ = "Run.\n\nParameters\n----------\nscene : Scene\n    The scene.\n"
    assert problems(f) == ["parameters not listed: collisions, seed, options", "no Returns section"]


@pytest.mark.parametrize("name", sorted(set(OBJECTS) - ALLOWLIST))
def test_public_object_has_a_numpydoc_docstring(name):
    assert problems(OBJECTS[name]) == [], name


def test_allowlist_only_shrinks():
    stale = sorted(n for n in ALLOWLIST if n not in OBJECTS or not problems(OBJECTS[n]))
    assert not stale, f"complete or gone, remove from ALLOWLIST: {stale}"
