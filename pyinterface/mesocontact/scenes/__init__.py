"""What users run: scenes that drive the engines and measure what they did, by kind.

:mod:`~mesocontact.scenes.collisions` - two grains, or a grain on a wall:

- :mod:`~mesocontact.scenes.collisions.impacts`    ``impact()``: one head-on collision, any engine
- :mod:`~mesocontact.scenes.collisions.sweeps`     restitution against chi or velocity,
  trajectories, the time step and chi <-> velocity helpers, the README's demo
- :mod:`~mesocontact.scenes.collisions.paper`      the data of the paper's figures 5-16
- :mod:`~mesocontact.scenes.collisions.substrate`  deposition on a large frozen grain (cold spray)

:mod:`~mesocontact.scenes.calibrations` - parameters from a measured restitution curve
(:mod:`~mesocontact.scenes.calibrations.calibration`: ``calibrate()``; its fit in
:mod:`~mesocontact.scenes.calibrations.calibration_fit`, its data rules and CSV file in
:mod:`~mesocontact.scenes.calibrations.restitution_data`).

:mod:`~mesocontact.scenes.packings` - many grains in LAMMPS
(:mod:`~mesocontact.scenes.packings.many_grains`: what they share):

- :mod:`~mesocontact.scenes.packings.packing`      a bed poured onto a rough floor, or into a box
- :mod:`~mesocontact.scenes.packings.packing_sweep` such beds against the Bond number, with
  and without rolling resistance, over seeds
- :mod:`~mesocontact.scenes.packings.compaction`   a sticky packing compressed and unloaded
- :mod:`~mesocontact.scenes.packings.die`          sticky grains compacted by a piston in a die
- :mod:`~mesocontact.scenes.packings.drum`         a rotating drum of triangles: the dynamic
  angle of repose against the Bond number

:mod:`~mesocontact.scenes.crosschecks` - checks of the engines:

- :mod:`~mesocontact.scenes.crosschecks.crosscheck`  LAMMPS against the reference engine,
  step by step (its scenes and LAMMPS run:
  :mod:`~mesocontact.scenes.crosschecks.crosscheck_scenes`; walls:
  :mod:`~mesocontact.scenes.crosschecks.crosscheck_walls`; mesh walls:
  :mod:`~mesocontact.scenes.crosschecks.crosscheck_mesh`)
- :mod:`~mesocontact.scenes.crosschecks.convergence` accuracy against time step and run time

Scenes return numbers, arrays and dicts; they draw nothing (:mod:`mesocontact.plots`)
and parse no arguments (:mod:`mesocontact.cli`).

The modules' earlier names, ``mesocontact.scenes.<module>`` (before the grouping),
still import: each is the grouped module itself, loaded on first use.
"""

import importlib
import importlib.abc
import importlib.util
import sys

#: where each module lives now
_GROUP_OF = {
    **dict.fromkeys(("impacts", "sweeps", "paper", "substrate"), "collisions"),
    **dict.fromkeys(("calibration", "calibration_fit", "restitution_data"), "calibrations"),
    **dict.fromkeys(("many_grains", "packing", "packing_sweep", "compaction", "die", "drum"),
                    "packings"),
    **dict.fromkeys(("crosscheck", "crosscheck_scenes", "crosscheck_walls",
                     "crosscheck_resistance", "crosscheck_mesh", "convergence"), "crosschecks"),
}


class _EarlierName(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """``import mesocontact.scenes.<module>``: the grouped module under its old name
    (one module object, whichever name imports it first)."""

    def find_spec(self, fullname, path=None, target=None):
        head, _, name = fullname.rpartition(".")
        if head != __name__ or name not in _GROUP_OF:
            return None
        return importlib.util.spec_from_loader(fullname, self)

    def create_module(self, spec):
        name = spec.name.rpartition(".")[2]
        return importlib.import_module(f"{__name__}.{_GROUP_OF[name]}.{name}")

    def exec_module(self, module):
        pass


if not any(isinstance(f, _EarlierName) for f in sys.meta_path):
    sys.meta_path.append(_EarlierName())


def __getattr__(name):
    """``from mesocontact.scenes import <module>`` with an earlier name."""
    if name in _GROUP_OF:
        return importlib.import_module(f"{__name__}.{name}")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
