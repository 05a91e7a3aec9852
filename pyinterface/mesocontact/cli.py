"""The ``mesocontact`` command line: ``mesocontact <subcommand> [--help]``.

Each subcommand lives in the module that does its work; the module exposes
``register(subparsers)``, which adds its parser and sets ``func`` (called
with the parsed arguments, returns the exit code).  This file only collects
them, so adding a subcommand never touches another one.
"""

from __future__ import annotations

import argparse
import importlib
import json
import math
import sys

# modules providing subcommands, in the order --help lists them
COMMAND_MODULES = (
    "mesocontact.cli_impacts",     # demo, impact, sweep, figures, substrate
    "mesocontact.cli_packing",     # pack, compact
    "mesocontact.crosscheck",      # crosscheck
    "mesocontact.convergence",     # convergence
)


def _plain(obj):
    """JSON-ready copy: numpy scalars/arrays to Python, NaN and inf to null."""
    if isinstance(obj, dict):
        return {str(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    if hasattr(obj, "tolist"):
        return _plain(obj.tolist())
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def positive_number(text):
    """argparse type: a finite number > 0."""
    x = float(text)
    if not (x > 0 and math.isfinite(x)):
        raise argparse.ArgumentTypeError(f"{text!r} must be a finite number > 0")
    return x


class DefaultsHelp(argparse.HelpFormatter):
    """Appends "(default: X)" to an option's help unless the help already says it or
    the default is empty (None, False)."""

    def _get_help_string(self, action):
        text = action.help or ""
        d = action.default
        if "default" not in text and d is not None and d is not False \
                and d is not argparse.SUPPRESS and (action.option_strings or action.nargs == "?"):
            text += " (default: %(default)s)"
        return text


def guarded(func):
    """Wrap a subcommand: a parameter error (ValueError) becomes a one-line
    message on stderr and exit code 2, not a traceback."""
    def wrapped(args):
        try:
            return func(args)
        except ValueError as err:
            print(f"mesocontact {args.command}: error: {err}", file=sys.stderr)
            return 2
    wrapped.__doc__ = func.__doc__
    return wrapped


def emit_json(obj) -> None:
    """Print one JSON object as the last line of output (the --json contract);
    values that are not finite numbers become null, so the line stays valid JSON."""
    sys.stdout.flush()
    print(json.dumps(_plain(obj), allow_nan=False))


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="mesocontact",
        description="Adhesive elasto-plastic contacts (Singh, Magnanimo & Luding) in LAMMPS "
                    "(pair_style gran/luding), checked against theory and a NumPy reference.")
    sub = parser.add_subparsers(dest="command", metavar="<subcommand>")
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    return int(args.func(args) or 0)


if __name__ == "__main__":
    raise SystemExit(main())
