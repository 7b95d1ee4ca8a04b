"""Fixtures shared by the tests. Plain shared helpers are in ``helpers.py`` beside this file."""

from __future__ import annotations

import pytest

import helpers
from needlebath.validation import points as runner


@pytest.fixture
def fakes():
    """The four methods replaced by the closed-form stand-ins of ``helpers`` for one test."""
    saved = dict(runner._ADAPTERS)
    for name, fn, task in (("theory", helpers.fake_theory, "steady"), ("dsmc", helpers.fake_dsmc, "steady"),
                           ("md", helpers.fake_md, "steady"), ("theory", helpers.fake_theory_relax, "relax"),
                           ("dsmc", helpers.fake_dsmc_relax, "relax")):
        runner.register_method(name, fn, task)
    yield
    runner._ADAPTERS.clear()
    runner._ADAPTERS.update(saved)
