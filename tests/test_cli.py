"""The console script's plugin mechanism and its error contract."""

import argparse
import importlib.metadata
import subprocess
import sys
import types

import pytest

from synth import cli


def _module(run):
    m = types.ModuleType("fake_command")
    m.HELP = "a fake command"
    m.add_arguments = lambda p: p.add_argument("--n", type=int, required=True)
    m.run = run
    return m


_REAL_BUILD_PARSER = cli.build_parser


def _main_with(monkeypatch, commands, argv):
    monkeypatch.setattr(cli, "build_parser", lambda: _REAL_BUILD_PARSER(commands))
    return cli.main(argv)


def test_user_error_is_one_line_exit_2(monkeypatch, capsys):
    def run(args):
        raise ValueError("n must be > 0, got -1\nsecond line never shown")

    assert _main_with(monkeypatch, {"fake": _module(run)}, ["fake", "--n", "-1"]) == 2
    err = capsys.readouterr().err
    assert err.strip() == "gearspall fake: error: n must be > 0, got -1"


def test_usage_error_exit_2(monkeypatch, capsys):
    with pytest.raises(SystemExit) as exc:
        _main_with(monkeypatch, {"fake": _module(lambda a: 0)}, ["fake", "--n", "x"])
    assert exc.value.code == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


def test_run_status_is_returned(monkeypatch):
    def run(args: argparse.Namespace) -> int:
        return args.n

    assert _main_with(monkeypatch, {"fake": _module(run)}, ["fake", "--n", "0"]) == 0
    assert _main_with(monkeypatch, {"fake": _module(run)}, ["fake", "--n", "3"]) == 3


def test_commands_are_registered_entry_points():
    eps = importlib.metadata.entry_points(group=cli.ENTRY_POINT_GROUP)
    names = {ep.name for ep in eps}
    assert "stiffness" in names
    for ep in eps:
        module = ep.load()
        assert isinstance(module.HELP, str) and module.HELP
        assert callable(module.add_arguments) and callable(module.run)


def test_console_script_help_lists_commands():
    out = subprocess.run(
        [sys.executable, "-m", "synth.cli", "--help"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    assert "stiffness" in out
