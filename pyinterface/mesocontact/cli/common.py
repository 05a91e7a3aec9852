"""What the subcommands share: argument types, help format, error handling, warnings,
JSON output."""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import sys
import warnings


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


@contextlib.contextmanager
def plain_warnings(command: str):
    """Around a subcommand: the package's own warnings (the time-step guard's
    ``TimestepWarning``, LAMMPS's ``LammpsWarning``) print as one line
    ``mesocontact COMMAND: warning: ...`` on stderr, each time step warned
    about once (:func:`mesocontact.timestep.warn_once`)."""
    from ..engines.lammps import LammpsWarning  # noqa: PLC0415 - does not import lammps
    from ..timestep import TimestepWarning, warn_once  # noqa: PLC0415

    original = warnings.formatwarning

    def one_line(message, category, filename, lineno, line=None):
        if issubclass(category, (TimestepWarning, LammpsWarning)):
            return f"mesocontact {command}: warning: {message}\n"
        return original(message, category, filename, lineno, line)

    warnings.formatwarning = one_line
    try:
        with warn_once():
            yield
    finally:
        warnings.formatwarning = original


def emit_json(obj) -> None:
    """Print one JSON object as the last line of output (the --json contract);
    values that are not finite numbers become null, so the line stays valid JSON."""
    sys.stdout.flush()
    print(json.dumps(_plain(obj), allow_nan=False))
