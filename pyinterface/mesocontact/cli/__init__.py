"""The ``mesocontact`` command line: ``mesocontact <subcommand> [--help]``.

Each subcommand lives in the module that does its work; the module exposes
``register(subparsers)``, which adds its parser and sets ``func`` (called
with the parsed arguments, returns the exit code).  This file only collects
them, so adding a subcommand never touches another one.
"""

from __future__ import annotations

import argparse
import importlib

# modules providing subcommands, in the order --help lists them
COMMAND_MODULES = (
    "mesocontact.cli.impacts",       # demo, impact, sweep, figures, substrate
    "mesocontact.cli.packing",       # pack, compact
    "mesocontact.scenes.crosscheck",   # crosscheck
    "mesocontact.scenes.convergence",  # convergence
)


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

