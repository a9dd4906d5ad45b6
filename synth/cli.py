"""The ``gearspall`` console script.

Subcommands are plugins: every package registers its own in the entry-point
group ``gearspall.commands`` (see ``pyproject.toml``), so ``synth`` never
imports ``diagnose``. An entry point names a *command module* that provides

``HELP : str``
    One line for ``gearspall --help``.
``add_arguments(parser: argparse.ArgumentParser) -> None``
    Declares the subcommand's flags (units in every help text).
``run(args: argparse.Namespace) -> int``
    Does the work through library calls and returns the exit status.

User errors (``ValueError``, ``OSError``, :class:`UserError`) raised by
``run`` are printed as one line on stderr with exit status 2, never as a
traceback. Anything else is a bug and propagates.
"""

from __future__ import annotations

import argparse
import importlib.metadata
import sys
import warnings
from collections.abc import Sequence
from types import ModuleType

from synth.commands._common import one_line_warning

__all__ = ["ENTRY_POINT_GROUP", "UserError", "build_parser", "main"]

ENTRY_POINT_GROUP = "gearspall.commands"


class UserError(Exception):
    """An error in what the user asked for; reported in one line, exit 2."""


class _Parser(argparse.ArgumentParser):
    """Argument parser whose usage errors are one line plus the usage hint."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _command_modules() -> dict[str, importlib.metadata.EntryPoint]:
    eps = importlib.metadata.entry_points(group=ENTRY_POINT_GROUP)
    return {ep.name: ep for ep in sorted(eps, key=lambda e: e.name)}


def build_parser(
    commands: dict[str, ModuleType] | None = None,
) -> tuple[argparse.ArgumentParser, dict[str, ModuleType]]:
    """Build the top-level parser from the registered command modules.

    Parameters
    ----------
    commands : dict of str to module, optional
        Command modules by subcommand name. Default: everything registered
        in the ``gearspall.commands`` entry-point group.

    Returns
    -------
    parser : argparse.ArgumentParser
    modules : dict of str to module
        The command modules that loaded.
    """
    from synth import __version__

    parser = _Parser(
        prog="gearspall",
        description="Gear condition monitoring: spalled HCR spur-gear physics, "
        "synthetic datasets and diagnostics.",
    )
    parser.add_argument(
        "--version", action="version", version=f"gearspall {__version__}"
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    loaded: dict[str, ModuleType] = {}
    broken: dict[str, str] = {}
    if commands is None:
        for name, ep in _command_modules().items():
            try:
                loaded[name] = ep.load()
            except Exception as exc:  # a broken plugin must not break the CLI
                broken[name] = f"{type(exc).__name__}: {exc}"
    else:
        loaded = dict(commands)
    for name, module in loaded.items():
        p = sub.add_parser(name, help=module.HELP, description=module.HELP)
        module.add_arguments(p)
    if broken:
        parser.epilog = "unavailable in this install: " + "; ".join(
            f"{name} ({why})" for name, why in broken.items()
        )
    return parser, loaded


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``gearspall`` with ``argv`` (default ``sys.argv[1:]``); return the status."""
    parser, modules = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 2
    previous = warnings.formatwarning
    warnings.formatwarning = one_line_warning  # user-facing: no source lines
    try:
        return int(modules[args.command].run(args) or 0)
    except (UserError, ValueError, OSError) as exc:
        msg = (
            str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        )
        print(f"gearspall {args.command}: error: {msg}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"gearspall {args.command}: interrupted", file=sys.stderr)
        return 130
    finally:
        warnings.formatwarning = previous


if __name__ == "__main__":
    # ``python -m synth.cli``: run the imported module's main, so that the
    # commands' ``synth.cli.UserError`` is the class caught there
    from synth.cli import main as _main

    sys.exit(_main())
