"""The ``mesocontact`` command line: ``mesocontact <subcommand> [--help]``.

Each subcommand module exposes ``register(subparsers)``, which adds its parsers
and sets ``func`` (called with the parsed arguments, returns the exit code):
:mod:`~mesocontact.cli.impacts` (demo, impact, sweep, figures, substrate),
:mod:`~mesocontact.cli.packing` (pack, compact), :mod:`~mesocontact.cli.die` (die), :mod:`~mesocontact.cli.drum` (drum),
:mod:`~mesocontact.cli.checks` (crosscheck, convergence),
:mod:`~mesocontact.cli.calibration` (calibrate); :mod:`~mesocontact.cli.common`
holds what they share.
This file only collects them, so adding a subcommand never touches another one.
The command line is the outermost layer: it calls scenes and plots, and no
module outside it parses arguments.
"""

from __future__ import annotations

import argparse


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="mesocontact",
        description="Adhesive elasto-plastic contacts (Singh, Magnanimo & Luding) in LAMMPS "
                    "(pair_style gran/luding), checked against theory and a NumPy reference.")
    sub = parser.add_subparsers(dest="command", metavar="<subcommand>")
    # subcommand modules load here, on use, in the order --help lists them
    from . import calibration, checks, die, drum, impacts, packing  # noqa: PLC0415

    for module in (impacts, packing, die, drum, checks, calibration):
        module.register(sub)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    from .common import plain_warnings  # noqa: PLC0415

    with plain_warnings(args.command):
        return int(args.func(args) or 0)

