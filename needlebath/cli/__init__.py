"""The ``needlebath`` command: parses arguments and calls the packages, nothing more.

Each subcommand lives in its own module ``needlebath/cli/<name>.py`` that defines
``add_parser(subparsers)`` (registering its arguments and ``set_defaults(run=...)``) and a
``run(args) -> int``. Bad input anywhere ends in one line on stderr and exit status 2.

Ctrl-C (SIGINT) and SIGTERM end a command with one line on stderr and exit status 130 or
143 (128 + the signal); a module may define ``resume_hint(args) -> str`` to say in that
line how to pick up where the run stopped.
"""

from __future__ import annotations

import argparse
import importlib
import os
import signal
import sys

from needlebath.scene import InputError

#: Subcommands in the order ``--help`` lists them.
SUBCOMMANDS = ("theory", "dsmc", "md", "sweep", "validate", "baseline", "regress", "plot")


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised in the main thread like Ctrl-C, so that the same clean-up runs."""

    signum = signal.SIGTERM


def _on_sigterm(signum, frame):
    signal.signal(signal.SIGTERM, signal.SIG_IGN)  # a second SIGTERM must not cut the clean-up short
    raise Terminated()


class OneLineParser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are a single line, not usage plus message."""

    def error(self, message):  # noqa: D401 - argparse API
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineParser(
        prog="needlebath",
        description="Temperatures of an inelastic needle in a thermal point bath: "
                    "a ladder of Gaussian-ansatz theory, exact DSMC of the paper's Boltzmann equation, "
                    "its exact dilute limit (the encounter operator) and event-driven MD.",
    )
    from needlebath.result import VERSION
    parser.add_argument("--version", action="version", version=f"needlebath {VERSION}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=OneLineParser)
    for name in SUBCOMMANDS:
        module = importlib.import_module(f"needlebath.cli.{name}")
        module.add_parser(sub)
    return parser


def _in_test_runner() -> bool:
    """main() called inside a test process (pytest), which must not be ended by os._exit."""
    return "pytest" in sys.modules


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "run", None):
        parser.print_help(sys.stderr)
        return 2
    previous = signal.getsignal(signal.SIGTERM)
    try:
        signal.signal(signal.SIGTERM, _on_sigterm)
    except ValueError:  # not the main thread (e.g. main() called from a thread): leave it be
        previous = None
    try:
        status = args.run(args)
    except InputError as exc:
        print(f"needlebath {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as exc:
        signum = getattr(exc, "signum", signal.SIGINT)
        hint = ""
        module = sys.modules.get(getattr(args.run, "__module__", ""), None)
        if hasattr(module, "resume_hint"):
            hint = "; " + module.resume_hint(args)
        print(f"needlebath {args.command}: interrupted by {signal.Signals(signum).name}{hint}", file=sys.stderr)
        executors = sys.modules.get("needlebath.validation.executors")
        if executors is not None and executors.POOL_KILLED and not _in_test_runner():
            # the points are written and the workers killed: end now, without joining the
            # killed pool's threads at interpreter exit
            sys.stdout.flush()
            sys.stderr.flush()
            os._exit(128 + int(signum))
        return 128 + int(signum)
    except BrokenPipeError:  # e.g. `needlebath theory ... | head`
        return 0
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
    return int(status or 0)
