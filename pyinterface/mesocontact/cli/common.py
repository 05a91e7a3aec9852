"""What the subcommands share: argument types, help format, error handling, warnings,
JSON output."""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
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


def nonnegative_number(text):
    """argparse type: a finite number >= 0."""
    x = float(text)
    if not (x >= 0 and math.isfinite(x)):
        raise argparse.ArgumentTypeError(f"{text!r} must be a finite number >= 0")
    return x


def count(text):
    """argparse type: an integer >= 1 (grains, impacts, steps)."""
    n = int(text)
    if n < 1:
        raise argparse.ArgumentTypeError(f"{text!r} must be an integer >= 1")
    return n


def nonnegative_int(text):
    """argparse type: an integer >= 0 (seeds, counts that may be zero)."""
    n = int(text)
    if n < 0:
        raise argparse.ArgumentTypeError(f"{text!r} must be an integer >= 0")
    return n


def add_threads_option(parser, serial=False):
    """``--threads N``: OpenMP threads of the LAMMPS run (``-sf omp -pk omp N``);
    default one per GRAINS_PER_THREAD grains up to the cores available, or 1
    with ``serial`` (a run compared with the serial summation order;
    mesocontact.engines.threads)."""
    from ..engines.threads import GRAINS_PER_THREAD, available_cores  # noqa: PLC0415

    default = ("1 (the reference engine sums in LAMMPS's serial order)" if serial else
               f"one per {GRAINS_PER_THREAD} grains, up to the {available_cores()} cores "
               "available")
    parser.add_argument("--threads", type=count, default=1 if serial else None, metavar="N",
                        help=f"OpenMP threads of the LAMMPS run; default {default}")


def add_jobs_option(parser, runs="runs"):
    """``--jobs J``: with several ``runs`` (beds, drums), J at once, each in a
    process of its own (mesocontact.engines.processes); default as many as the
    cores hold runs of ``--threads`` threads."""
    parser.add_argument("--jobs", type=count, default=None, metavar="J",
                        help=f"with several {runs}: run J at once, each in its own process "
                             f"(the same {runs} as one after the other); default as many as "
                             "the cores available hold runs of --threads threads")


def announce_jobs(args, runs: int, grains: int, what: str) -> int:
    """How many of ``runs`` runs of ``grains`` grains go at once (``--jobs``,
    ``--threads``), said in a line; the count to pass on to the sweep."""
    from ..engines.processes import process_count  # noqa: PLC0415
    from ..engines.threads import thread_count  # noqa: PLC0415

    jobs = process_count(args.jobs, runs, thread_count(args.threads, "--threads", grains=grains),
                         where="--jobs")
    print(f"{jobs} {what}(s) at once, each in its own process" if jobs > 1 else
          f"one {what} after the other")
    return jobs


def increasing_range(lo, hi, what="range"):
    """Refuse a range that is empty or reversed: 0 < lo < hi (ValueError)."""
    if not (0 < lo < hi):
        raise ValueError(f"{what} ({lo!r}, {hi!r}) must satisfy 0 < lo < hi")


def adhesion_values(fa, kca):
    """FA and KCA of --adhesion MODE FA KCA as numbers; KCA 'kc' means kca = kc
    (None). A word that is not a number names the option (ValueError)."""
    try:
        return float(fa), None if kca == "kc" else float(kca)
    except ValueError:
        raise ValueError(f"--adhesion FA KCA ({fa!r}, {kca!r}) must be numbers") from None


# ------------------------------------------------------------- output locations
def writable_file(option, path, *, make_dirs=False):
    """Refuse, before any simulation runs, a file that cannot be written: ``path``
    must not be a directory and its directory must be writable; it must exist
    unless ``make_dirs`` (the caller creates it). ``option`` names the option
    in the message (ValueError)."""
    if os.path.isdir(path):
        raise ValueError(f"{option}: cannot write {path!r}: it is a directory")
    parent = os.path.dirname(os.path.abspath(path))
    if make_dirs:
        writable_dir(option, parent, of=path)
    elif not os.path.isdir(parent):
        raise ValueError(f"{option}: cannot write {path!r}: directory {parent!r} does not exist")
    elif not os.access(parent, os.W_OK | os.X_OK):
        raise ValueError(f"{option}: cannot write {path!r}: directory {parent!r} is not writable")


def writable_dir(option, path, *, of=None):
    """Refuse a directory that cannot be made or written into: the nearest
    existing ancestor of ``path`` must be a writable directory (a missing
    directory is made by the caller). ``of``: the file named in the message."""
    what = path if of is None else of
    probe = os.path.abspath(path)
    while not os.path.exists(probe):
        probe = os.path.dirname(probe)
    if not os.path.isdir(probe):
        raise ValueError(f"{option}: cannot write {what!r}: {probe!r} is not a directory")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise ValueError(f"{option}: cannot write {what!r}: {probe!r} is not writable")


def figure_path(args, name=None):
    """Where a subcommand's figure goes: ``--outdir`` joined with ``name``
    (default ``--output``), its directory made if missing. Call it before the
    simulation too: it refuses a location that cannot be written."""
    outdir = getattr(args, "outdir", None) or "."
    writable_dir("--outdir", outdir)
    path = os.path.join(outdir, name or args.output)
    writable_file("--output", path, make_dirs=True)
    os.makedirs(os.path.dirname(path) or ".", exist_ok=True)
    return path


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
    """Wrap a subcommand: a parameter error (ValueError) or a file that cannot be
    written or read (OSError) becomes a one-line message on stderr and exit code
    2; an error LAMMPS raises during the run (not a usage error) one line and
    exit code 1. No traceback reaches the user."""
    def wrapped(args):
        try:
            return func(args)
        except (ValueError, OSError) as err:
            print(f"mesocontact {args.command}: error: {err}", file=sys.stderr)
            return 2
        except Exception as err:  # noqa: BLE001 - the lammps module raises plain Exception
            if not _is_lammps_error(err):
                raise
            first = str(err).strip().splitlines()[0]
            print(f"mesocontact {args.command}: LAMMPS error: {first}", file=sys.stderr)
            return 1
    wrapped.__doc__ = func.__doc__
    return wrapped


def _is_lammps_error(err):
    """The lammps module reports a failed command as a plain Exception whose
    message starts with "ERROR" (LAMMPS's own error line)."""
    return str(err).lstrip().startswith("ERROR")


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
