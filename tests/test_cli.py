"""The command line: lazy subcommand loading, help texts, units on every value flag."""

import argparse
import subprocess
import sys
from pathlib import Path

import pytest

from delta_sim.cli import SUBCOMMANDS, build_parser, main

# A value flag's help must state its unit (or say it is dimensionless / a count / a path).
UNIT_WORDS = (" m", "m/s", "m^2/s", "m/s^2", " s", "Hz", "kg", "rad", "deg", " N", "Pa", "%",
              "dimensionless", "FILE", "fraction", "ratio", "count", "number", "file", "path", "directory",
              "DIR", "address", "choice", "integer", "seed", "name", "id", "ID", "-]", "[-")


def _subparsers():
    parser = build_parser()
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return action.choices, action._choices_actions


def test_listing_help_matches_each_module():
    choices, listing = _subparsers()
    assert list(choices) == list(SUBCOMMANDS)
    for entry in listing:
        assert entry.help == SUBCOMMANDS[entry.dest][1], entry.dest


@pytest.mark.parametrize("name", list(SUBCOMMANDS))
def test_every_value_flag_states_a_unit(name):
    choices, _ = _subparsers()
    missing = []
    for act in choices[name]._actions:
        if act.nargs == 0 or isinstance(act, argparse._HelpAction):
            continue
        text = f"{act.help or ''} [{act.metavar or ''}]"
        if act.choices is None and not any(w in text for w in UNIT_WORDS):
            missing.append("/".join(act.option_strings) or act.dest)
    assert not missing, f"{name}: no unit in the help of {missing}"


def test_only_the_named_subcommand_is_imported():
    code = ("import sys; from delta_sim.cli import main; "
            "rc = main(['tank', '--radius', '1', '--fill-height', '1', '--accel', '9.8', '--json']); "
            "heavy = [m for m in ('montecarlo', 'delta_sim.sim', 'control', 'pandas') if m in sys.modules]; "
            "print(rc, heavy)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip().splitlines()[-1] == "0 []"


def test_unknown_command_is_one_line_exit_2(capsys):
    assert main(["levitate"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "levitate" in err


def test_top_level_help_lists_every_command(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    for name in SUBCOMMANDS:
        assert name in out


def test_the_program_freezes_its_objects_for_the_exit_and_main_does_not():
    # the console script and python -m delta_sim run cli.entry: main, then gc.freeze() (the
    # interpreter's last collections skip the heap: ~0.2 s of a warm fly); main() alone, which
    # scripts and these tests call in a process that goes on, leaves the collector alone
    import gc
    import tomllib

    from delta_sim.cli import entry

    root = Path(__file__).resolve().parents[1]
    scripts = tomllib.loads((root / "pyproject.toml").read_text())["project"]["scripts"]
    assert scripts["delta-sim"] == "delta_sim.cli:entry"
    assert "sys.exit(entry())" in (root / "delta_sim" / "__main__.py").read_text()
    args = ["tank", "--radius", "1", "--fill-height", "1", "--accel", "9.8", "--json"]
    assert main(args) == 0 and gc.get_freeze_count() == 0
    code = ("import gc, sys; from delta_sim.cli import entry; sys.argv = ['delta-sim'] + sys.argv[1:]; "
            "rc = entry(); print(rc, gc.get_freeze_count() > 0)")
    out = subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True, check=True).stdout
    assert out.strip().splitlines()[-1] == "0 True"
