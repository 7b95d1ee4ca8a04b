"""Every option's help states the default the code really uses.

The defaults are read from the real ``--help`` output (a subprocess, as a user sees it)
and compared with what a run records in its JSON (md, dsmc and theory on tiny runs,
where the default is resolved inside the package), and with the parser's own default for
every option of every subcommand.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from needlebath.cli import SUBCOMMANDS, build_parser
from needlebath.cli.args import number

#: The working directory of the commands run here: not the checkout's root, whose needlebath/
#: folder would shadow the installed package.
HERE = Path(__file__).resolve().parent
#: Options whose value is not a default to state (flags, or required).
FLAG_ACTIONS = (argparse._StoreTrueAction, argparse._StoreConstAction, argparse._HelpAction,
                argparse._VersionAction)
#: Options of --relax alone: a steady run does not record them (the relax tests check them).
RELAX_OPTIONS = {"--gamma-T0", "--gamma-R0", "--t-max", "--points"}


def _cli(*args, timeout=180):
    env = dict(os.environ, COLUMNS="100")
    return subprocess.run([sys.executable, "-m", "needlebath", *args], capture_output=True, text=True,
                          timeout=timeout, cwd=str(HERE), env=env)


def help_options(text: str) -> dict[str, str]:
    """``--option -> its help text`` from argparse's --help output (wrapped lines joined)."""
    out, current = {}, None
    for line in text.split("options:", 1)[1].splitlines():
        m = re.match(r"^  (?:-\w, )?(--[\w-]+)(?: \S+)?(?:  +(.*))?$", line)
        if m:
            current = m.group(1)
            out[current] = (m.group(2) or "").strip()
        elif current and line.startswith("    "):
            out[current] = (out[current] + " " + line.strip()).strip()
    return out


def stated_default(help_text: str):
    """The default a help text states: the text after 'default' (up to , ; or ')'), or the
    word before '(default)' / '(default;'; None when it states none."""
    m = re.search(r"(\S+) \(default[;)]", help_text)
    if m:
        return m.group(1)
    m = re.search(r"(?:\(|; )default:? (.+?)(?:, |[;)]|$)", help_text)
    return m.group(1).strip() if m else None


def _same(stated: str, actual) -> bool:
    first = re.split(r"[\s:]", stated)[0]
    if isinstance(actual, bool) or actual is None:
        return False
    if isinstance(actual, (int, float)):
        try:
            return math.isclose(number(first), float(actual), rel_tol=1e-12)
        except argparse.ArgumentTypeError:
            return False
    return first == str(actual)


def _record_value(rec: dict, option: str):
    name = {"alpha": "restitution"}.get(option.lstrip("-"), option.lstrip("-").replace("-", "_"))
    for where in (rec.get("scene") or {}, rec, rec.get("parameters") or {}):
        if name in where and not isinstance(where[name], (dict, list)):
            return where[name]
    raise KeyError(name)


def _check_run(command, help_text, rec, overridden, special=()):
    """Every option whose help states a default is found in the record with that value."""
    opts = help_options(help_text)
    parser = _subparser(command)
    checked = set()
    for action in parser._actions:
        opt = action.option_strings[-1] if action.option_strings else None
        if (opt is None or isinstance(action, FLAG_ACTIONS) or opt in overridden or opt in special
                or opt == "--quiet"):
            continue
        stated = stated_default(opts[opt])
        assert stated is not None, f"{command} {opt}: the help states no default: {opts[opt]!r}"
        try:
            actual = _record_value(rec, opt)
        except KeyError:
            pytest.fail(f"{command} {opt}: the run's JSON does not record it (add it to `special` with a reason)")
        assert _same(stated, actual), f"{command} {opt}: help says default {stated!r}, the run used {actual!r}"
        checked.add(opt)
    return checked


def _subparser(command):
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return sub.choices[command]


def test_md_help_defaults_are_what_a_run_uses():
    help_text = _cli("md", "--help").stdout
    run = _cli("md", "--collisions", "400", "--json")
    assert run.returncode == 0, run.stderr
    rec = json.loads(run.stdout)
    # md does not record --workers (threads; the result does not depend on them); the
    # burn-in's default depends on the scene (explicit_md.plan.default_burn_in)
    checked = _check_run("md", help_text, rec, overridden={"--collisions"},
                         special={"--workers", "--burn-in-collisions", "--burn-in-time"} | RELAX_OPTIONS)
    assert {"--alpha", "--box", "--far-bath", "--collapse-speed", "--walls", "--replicas"} <= checked
    assert stated_default(help_options(help_text)["--workers"]) == "1"
    assert stated_default(help_options(help_text)["--collisions"]) == "1e6"
    assert _subparser("md").get_default("collisions") == 10**6


def test_dsmc_help_defaults_are_what_a_run_uses():
    help_text = _cli("dsmc", "--help").stdout
    run = _cli("dsmc", "--collisions", "4000", "--json")
    assert run.returncode == 0, run.stderr
    rec = json.loads(run.stdout)
    opts = help_options(help_text)
    # resolved inside the package, stated in words: checked against the record below
    special = {"--workers", "--burn-in-time", "--burn-in-collisions", "--collapse", "--collapse-speed", "--snap-speed", "--contact-budget"} | RELAX_OPTIONS
    checked = _check_run("dsmc", help_text, rec, overridden={"--collisions"}, special=special)
    assert {"--alpha", "--rate", "--replicas", "--seed"} <= checked
    assert stated_default(opts["--workers"]) == "all cores"
    assert rec["workers"] == len(os.sched_getaffinity(0))
    m = re.search(r"default: (\S+) slowest relaxation times .* at least (\d+) collisions", opts["--burn-in-time"])
    assert m, opts["--burn-in-time"]
    assert rec["burn_in_plan"]["rule"].startswith(f"{m.group(1)} x max(") and f"at least {m.group(2)} collisions" \
        in rec["burn_in_plan"]["rule"]
    assert stated_default(opts["--collisions"]) == "1e7" and _subparser("dsmc").get_default("collisions") == 10**7


def test_theory_relax_help_defaults_are_what_a_run_uses():
    help_text = _cli("theory", "--help").stdout
    run = _cli("theory", "--relax", "--points", "3", "--json")
    assert run.returncode == 0, run.stderr
    rec = json.loads(run.stdout)
    assert all(isinstance(rec.get(k), float) for k in ("gamma_T0", "gamma_R0")), sorted(rec)  # at the top level
    checked = _check_run("theory", help_text, rec, overridden={"--points"}, special={"--t-max"})
    assert {"--alpha", "--mass-ratio", "--inertia", "--density", "--gamma-T0", "--gamma-R0"} <= checked


@pytest.mark.parametrize("command,extra", [("dsmc", ["--density", "0.2"]), ("md", ["--density", "0.2"])])
def test_relax_help_defaults_are_what_a_relaxation_uses(command, extra):
    """dsmc --relax and md --relax: the initial state and the ensemble size the help states
    are those the relaxation records (its provenance parameters)."""
    help_text = _cli(command, "--help").stdout
    opts = help_options(help_text)
    run = _cli(command, "--relax", "--points", "3", "--t-max", "0.5", "--json", *extra)
    assert run.returncode == 0, run.stderr
    rec = json.loads(run.stdout)
    assert rec["task"] == "relax" and rec["method"] == command and len(rec["times"]) == 3
    for opt in ("--gamma-T0", "--gamma-R0"):
        assert _same(stated_default(opts[opt]), _record_value(rec, opt)), (opt, opts[opt])
    m = re.search(r"with --relax the ensemble, default (\d+)", opts["--replicas"])
    assert m and int(m.group(1)) == rec["replicas"] == rec["parameters"]["replicas"], opts["--replicas"]
    assert stated_default(opts["--points"]) == "101" and _subparser(command).get_default("points") == 101


@pytest.mark.parametrize("command", SUBCOMMANDS)
def test_every_option_states_its_default(command):
    """Each valued option is required or states a default; a stated default equals the parser's
    when the parser holds one (None: resolved by the package, covered by the run tests)."""
    parser = _subparser(command)
    opts = help_options(parser.format_help())
    for action in parser._actions:
        if not action.option_strings or isinstance(action, FLAG_ACTIONS) or action.required:
            continue
        opt = action.option_strings[-1]
        stated = stated_default(opts[opt])
        assert stated is not None, f"{command} {opt}: the help states no default: {opts[opt]!r}"
        default = action.default
        if default is None:
            continue
        if hasattr(default, "__len__") and not isinstance(default, str):
            assert len(default) == 1, (command, opt)
            default = float(default[0])
        assert _same(stated, default), f"{command} {opt}: help says {stated!r}, the parser's default is {default!r}"


def test_stated_default_parser():
    assert stated_default("side of the window (default 20, at least 5)") == "20"
    assert stated_default("contact (default; the paper's)") == "contact"
    assert stated_default("threads (default: all cores); results") == "all cores"
    assert stated_default("n L^2: sets the time scale (collision rate, --relax; default 1)") == "1"
    assert stated_default("no default here") is None
    assert stated_default("fields (default gamma_T,gamma_R)") == "gamma_T,gamma_R"
