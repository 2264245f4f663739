"""The ``delta-sim`` command line.

Each subcommand lives in its own module of this package and exposes

* ``register(subparsers)`` adding its parser (every flag documents its unit), and
* ``run(args) -> int`` doing the work through the library's public functions.

This module only dispatches and turns user errors into one-line messages with exit
status 2 (no traceback). Nothing in the library imports the CLI.
"""

from __future__ import annotations

import argparse
import gc
import importlib
import sys

from delta_sim import __version__
from delta_sim.cli._args import join_negative_numbers
from delta_sim.errors import InputError

#: Subcommands in the order ``delta-sim --help`` lists them: name -> (module, one-line help).
#: Only the module of the subcommand being run is imported (the heavy libraries stay unloaded
#: for ``--help`` and for the other commands); tests/test_cli.py checks that each module's
#: own parser help equals the line here.
SUBCOMMANDS = {
    "tank": ("tank", "modal parameters of a tank: flat cylinder (paper Eqs 1-6, 28-29), domed or spherical (finite elements)"),
    "tank-sim": ("tank_sim", "base-excited tank simulation: regime (rotary/planar/chaotic/decayed) and tail metrics"),
    "response": ("response", "harmonic-balance frequency response (planar and rotary branches, stability)"),
    "figures": ("figures", "regenerate the paper's Figs 2-6 and a regime map (PNG, captions.md, figures.json)"),
    "fly": ("fly", "6-DoF first-stage flight of a vehicle file with slosh tanks"),
    "stability": ("stability", "linear slosh-control stability over the flight: margins and slosh-mode damping"),
    "campaign": ("campaign", "run a Monte Carlo campaign of paired slosh-model flights"),
    "replay": ("replay", "re-fly one run of a stored campaign, compare with its stored row, plot it"),
    "verify": ("verify", "fly the NASA NESC 6-DoF check-cases (1, 2, 3, 6, 9) through the production flight path"),
    "report": ("report", "report of a campaign's results: flag rates with exact intervals, the paired "
               "Bauer/pendulum comparison, drivers, and the paper's Figs 7-8 for the worst run"),
}


def _module(command: str):
    return importlib.import_module(f"delta_sim.cli.{SUBCOMMANDS[command][0]}")


class UsageError(Exception):
    """Raised by :class:`OneLineParser` instead of printing the usage block."""

    def __init__(self, prog: str, message: str):
        super().__init__(message)
        self.prog = prog


class OneLineParser(argparse.ArgumentParser):
    """An ``ArgumentParser`` whose errors are a single line (exit status 2)."""

    def error(self, message: str):  # noqa: D401 - argparse API
        raise UsageError(self.prog, message)


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The argument parser; with ``command``, only that subcommand's module is imported
    (the others appear in the listing with their one-line help)."""
    parser = OneLineParser(
        prog="delta-sim",
        description="Launch-vehicle slosh simulation: tank models, rotary-slosh analysis, "
        "6-DoF flights and Monte Carlo campaigns. All inputs in SI units.",
    )
    parser.add_argument("--version", action="version", version=f"delta-sim {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=OneLineParser)
    sub.required = True
    for name, (_, summary) in SUBCOMMANDS.items():
        if command is None or name == command:
            _module(name).register(sub)
        else:
            sub.add_parser(name, help=summary, add_help=False)
    return parser


def _command_in(argv: list[str]) -> str | None:
    """The subcommand named in ``argv`` (its first non-option word), if it is one of ours."""
    for word in argv:
        if not word.startswith("-"):
            return word if word in SUBCOMMANDS else None
    return None


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    command = _command_in(argv)
    parser = build_parser(command if command is not None else "")
    prog = f"delta-sim {command}" if command else "delta-sim"
    try:
        args = parser.parse_args(join_negative_numbers(argv))  # '--viscosity -1e-6' is a number
        return int(args.func(args) or 0)
    except UsageError as exc:
        print(f"{exc.prog}: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except InputError as exc:
        print(f"{prog}: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except FileNotFoundError as exc:
        print(f"{prog}: error: {exc.filename or exc}: no such file", file=sys.stderr)
        return 2
    except BrokenPipeError:  # the reader of our output went away (| head)
        return 1
    except OSError as exc:  # a file the user named: a directory, no permission, disk full
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"{prog}: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return 2


def entry() -> int:
    """The ``delta-sim`` program (the console script, ``python -m delta_sim``): :func:`main`,
    then the process's objects frozen for its exit (``gc.freeze``), so that the interpreter's
    last collections skip them: ~0.2 s of a warm ``delta-sim fly``'s 0.9 s, ~0.5 s after a
    cold one (docs/vehicle.md section 8). Everything the command wrote is closed by then, and
    the exit handlers and the modules' teardown run as usual. :func:`main`, which tests and
    scripts call in a process that goes on, leaves the collector alone."""
    rc = main()
    gc.freeze()
    return rc


def _one_line(exc: Exception) -> str:
    """The message on one line, except a campaign file's list of problems (one per line)."""
    text = str(exc)
    return text if getattr(exc, "problems", None) else " ".join(text.split())


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
