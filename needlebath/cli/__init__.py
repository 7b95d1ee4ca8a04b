"""The ``needlebath`` command: parses arguments and calls the packages, nothing more.

Each subcommand lives in its own module ``needlebath/cli/<name>.py`` that defines
``add_parser(subparsers)`` (registering its arguments and ``set_defaults(run=...)``) and a
``run(args) -> int``. Bad input anywhere ends in one line on stderr and exit status 2.

Ctrl-C (SIGINT) and SIGTERM end a command with one line on stderr and exit status 130 or
143 (128 + the signal); a module may define ``resume_hint(args) -> str`` to say in that
line how to pick up where the run stopped. The clean-up is bounded: a command that has not
ended :data:`STOP_GRACE` seconds after the signal kills its pool's workers and ends with
the same line and status (the points already finished are on disk as they finish).
"""

from __future__ import annotations

import argparse
import importlib
import os
import signal
import sys
import threading
import time

from needlebath.scene import InputError

#: Subcommands in the order ``--help`` lists them.
SUBCOMMANDS = ("theory", "dsmc", "md", "sweep", "validate", "atlas", "predict", "baseline", "regress", "plot")


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised in the main thread like Ctrl-C, so that the same clean-up runs."""

    signum = signal.SIGTERM


#: Seconds an interrupted command may take to end cleanly before it is ended outright.
STOP_GRACE = 10.0
#: The arguments of the command now running (for the interruption's message).
_RUNNING: list = []
_STOPPING = threading.Event()
_SAID = threading.Lock()  # held by whoever prints the interruption's line (printed once)


def _interrupt_line(args, signum) -> str:
    hint = ""
    module = sys.modules.get(getattr(args.run, "__module__", ""), None)
    if hasattr(module, "resume_hint"):
        hint = "; " + module.resume_hint(args)
    return f"needlebath {args.command}: interrupted by {signal.Signals(signum).name}{hint}"


def _end_after_grace(signum) -> None:
    """Started by the first signal: if the command is still running after STOP_GRACE seconds
    (its main thread held up in the clean-up), kill the pool's workers and end now."""
    if _STOPPING.is_set():
        return
    _STOPPING.set()

    def end():
        time.sleep(STOP_GRACE)
        executors = sys.modules.get("needlebath.validation.executors")
        if executors is not None:
            executors.kill_live_pools()
        if _RUNNING and _SAID.acquire(blocking=False):
            print(_interrupt_line(_RUNNING[-1], signum), file=sys.stderr)
        sys.stderr.flush()
        os._exit(128 + int(signum))

    threading.Thread(target=end, name="needlebath-stop", daemon=True).start()


def _on_sigterm(signum, frame):
    signal.signal(signal.SIGTERM, signal.SIG_IGN)  # a second SIGTERM must not cut the clean-up short
    _end_after_grace(signum)
    raise Terminated()


def _on_sigint(signum, frame):
    _end_after_grace(signum)
    raise KeyboardInterrupt


class OneLineParser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are a single line, not usage plus message."""

    def error(self, message):  # noqa: D401 - argparse API
        """Print ``needlebath: error: MESSAGE`` on stderr and exit with status 2.

        Parameters
        ----------
        message : str
            What is wrong with the command line.
        """
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The ``needlebath`` parser with every subcommand, or with the one named.

    Parameters
    ----------
    command : str, optional
        A subcommand: only its module is imported and only its parser built (a run of one
        command does not import the solvers of the others, about 0.8 s). None, or a name that is
        not a subcommand, builds them all (the top-level help, the one-line error).

    Returns
    -------
    argparse.ArgumentParser
        Each subcommand sets ``args.run`` to its module's ``run`` function.
    """
    parser = OneLineParser(
        prog="needlebath",
        description="Temperatures of an inelastic needle in a thermal point bath: "
                    "a ladder of Gaussian-ansatz theory, exact DSMC of the paper's Boltzmann equation, "
                    "its exact dilute limit (the encounter operator) and event-driven MD.",
    )
    from needlebath.result import VERSION
    parser.add_argument("--version", action="version", version=f"needlebath {VERSION}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=OneLineParser)
    for name in (command,) if command in SUBCOMMANDS else SUBCOMMANDS:
        module = importlib.import_module(f"needlebath.cli.{name}")
        module.add_parser(sub)
    return parser


def main(argv=None) -> int:
    """The ``needlebath`` command: parse ``argv`` and run the subcommand.

    Bad input ends with one line on stderr and status 2; an interrupted run (SIGINT,
    SIGTERM) with one line saying how to resume and status 130 or 143.

    Parameters
    ----------
    argv : list of str, optional
        The arguments (default ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit status.
    """
    argv = sys.argv[1:] if argv is None else list(argv)
    # the top-level parser has no option that takes a value: its first other word is the command
    command = next((a for a in argv if not a.startswith("-")), None)
    parser = build_parser(command)
    args = parser.parse_args(argv)
    if not getattr(args, "run", None):
        parser.print_help(sys.stderr)
        return 2
    previous = signal.getsignal(signal.SIGTERM)
    previous_int = signal.getsignal(signal.SIGINT)
    try:
        signal.signal(signal.SIGTERM, _on_sigterm)
        if previous_int is signal.default_int_handler:  # an ignored SIGINT stays ignored
            signal.signal(signal.SIGINT, _on_sigint)
    except ValueError:  # not the main thread (e.g. main() called from a thread): leave it be
        previous = None
    _RUNNING.append(args)
    try:
        status = args.run(args)
    except InputError as exc:
        print(f"needlebath {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as exc:
        signum = getattr(exc, "signum", signal.SIGINT)
        if _SAID.acquire(blocking=False):
            print(_interrupt_line(args, signum), file=sys.stderr)
        return 128 + int(signum)
    except BrokenPipeError:  # e.g. `needlebath theory ... | head`
        return 0
    finally:
        _RUNNING.pop()
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
            if signal.getsignal(signal.SIGINT) is _on_sigint:
                signal.signal(signal.SIGINT, previous_int)
    return int(status or 0)
