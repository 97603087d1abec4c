"""``omniplan --help`` describes the program as it is: any wheel layout, every subcommand listed."""

import argparse

import pytest

from planner.cli.main import build_parser, main


def _subcommands() -> dict[str, str]:
    """Each subcommand of the parser and its one-line help."""
    action = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    return {c.dest: c.help for c in action._choices_actions}


def _help(capsys, *argv) -> str:
    assert main([*argv, "--help"]) == 0
    return capsys.readouterr().out


def test_top_level_help(capsys):
    text = _help(capsys)
    flat = " ".join(text.split())
    assert "three-wheel" not in flat.lower()
    assert "any number of wheels" in flat
    for word in ("waypoints", "obstacles", "keep-in", "simulation", "re-planning", "sweeps", "browser"):
        assert word in flat, word
    commands = _subcommands()
    assert set(commands) == {"cones", "check", "solve", "bench", "sweep", "simulate", "replan-bench", "serve"}
    for name, line in commands.items():
        assert name in text and line, name
        assert " ".join(line.split())[:30] in flat  # its one-line help is shown


@pytest.mark.parametrize("command", sorted(_subcommands()))
def test_each_subcommand_has_help(capsys, command):
    text = _help(capsys, command)
    assert text.startswith(f"usage: omniplan {command}")
    assert "three-wheel" not in text.lower()
