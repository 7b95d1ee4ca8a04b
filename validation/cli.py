"""The ``needlebath`` command: parses arguments and calls the packages, nothing more.

Each subcommand lives in its own module ``validation/cli_<name>.py`` that defines
``add_parser(subparsers)`` (registering its arguments and ``set_defaults(run=...)``) and a
``run(args) -> int``. Bad input anywhere ends in one line on stderr and exit status 2.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from needlebath.scene import InputError

#: Subcommands in the order ``--help`` lists them.
SUBCOMMANDS = ("theory", "dsmc", "md", "sweep", "validate", "baseline", "regress")


class OneLineParser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are a single line, not usage plus message."""

    def error(self, message):  # noqa: D401 - argparse API
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineParser(
        prog="needlebath",
        description="Temperatures of an inelastic needle in a thermal point bath: "
                    "Gaussian-ansatz theory, exact DSMC and event-driven MD, cross-checked.",
    )
    from needlebath.result import VERSION
    parser.add_argument("--version", action="version", version=f"needlebath {VERSION}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=OneLineParser)
    for name in SUBCOMMANDS:
        module = importlib.import_module(f"needlebath.validation.cli_{name}")
        module.add_parser(sub)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "run", None):
        parser.print_help(sys.stderr)
        return 2
    try:
        status = args.run(args)
    except InputError as exc:
        print(f"needlebath {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"needlebath {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # e.g. `needlebath theory ... | head`
        return 0
    return int(status or 0)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
