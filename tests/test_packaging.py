"""The installed import names: everything lives under ``needlebath``; no top-level
``theory``, ``dsmc``, ``explicit_md`` or ``validation`` that another distribution could
shadow (or be shadowed by). Run in a directory outside the repository, so that only the
installed package can be found."""

import os
import subprocess
import sys

import pytest


def _python(code, cwd):
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    return subprocess.run([sys.executable, "-c", code], cwd=cwd, env=env, capture_output=True, text=True,
                          timeout=120)


@pytest.mark.parametrize("name", ["theory", "dsmc", "explicit_md", "validation"])
def test_no_top_level_method_package(name, tmp_path):
    out = _python(f"import {name}", tmp_path)
    assert out.returncode != 0 and "ModuleNotFoundError" in out.stderr, (name, out.stdout, out.stderr)


def test_methods_under_needlebath_and_data_model_at_root(tmp_path):
    code = ("import needlebath, needlebath.theory, needlebath.dsmc, needlebath.explicit_md, "
            "needlebath.cli\n"
            "from needlebath import Scene, InputError, Estimate, VERSION\n"
            "from needlebath.scene import Scene as S2\n"
            "from needlebath.result import Estimate as E2\n"
            "assert Scene is S2 and Estimate is E2\n"
            "assert not hasattr(needlebath.theory, 'Scene')  # the theory holds the theory alone\n"
            "import needlebath.validation.studies as studies\n"
            "assert len(studies.registry()) == 11  # every study module is installed and found\n"
            "print(needlebath.theory.solve(Scene(0.5)).gamma_T)")
    out = _python(code, tmp_path)
    assert out.returncode == 0, out.stderr
    assert abs(float(out.stdout) - 0.5189536) < 1e-6   # the paper's eq 15 at alpha = 0.5, M = m


def test_python_dash_m_needlebath_runs_the_cli(tmp_path):
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    out = subprocess.run([sys.executable, "-m", "needlebath", "--help"], cwd=tmp_path, env=env,
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0 and "usage: needlebath" in out.stdout, out.stderr
    for command in ("theory", "dsmc", "md", "sweep", "validate", "baseline", "regress"):
        assert command in out.stdout


def test_every_package_folder_is_listed_for_installation():
    """A non-editable install (README's `pip install .`) ships only the packages pyproject lists;
    a sub-package left out imports in a development checkout and fails in a user's."""
    import re
    from pathlib import Path
    root = Path(__file__).resolve().parents[1]
    text = (root / "pyproject.toml").read_text()
    listed = set(re.findall(r'"(needlebath(?:\.\w+)*)"', text.split("[tool.setuptools]", 1)[1]
                            .split("[tool.setuptools.package-dir]", 1)[0]))
    folders = {"needlebath": "needlebath", "theory": "needlebath.theory", "dsmc": "needlebath.dsmc",
               "explicit_md": "needlebath.explicit_md", "validation": "needlebath.validation"}
    found = set()
    for folder, name in folders.items():
        for init in (root / folder).rglob("__init__.py"):
            rel = init.parent.relative_to(root / folder).parts
            found.add(".".join((name,) + rel))
    assert found - listed == set(), f"package folders not in pyproject's packages: {sorted(found - listed)}"
