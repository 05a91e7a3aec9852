"""mesocontact: adhesive elasto-plastic contacts for sticky, plastic grains.

The contact model of Singh, Magnanimo & Luding, "Mesoscale contact models for
sticky particles" (Granular Matter, 2014), as the LAMMPS pair style
``gran/luding`` and as independent Python witnesses that check it.

The package in four layers; each imports only the layers below it:

=============================  ==================================================
``cli/``                       the ``mesocontact`` command: argument parsing, printing
``scenes/``, ``plots/``        what users run (:func:`impact`, sweeps, the paper's
                               figures, packings, the crosschecks, :func:`calibrate`),
                               and its pictures
``engines/``                   what advances grains: ``lammps`` (the pair style
                               itself), ``reference`` (the NumPy engine replicating
                               LAMMPS step by step), ``exact`` (the event-driven
                               solver of one collision, no time step)
``params.py``, ``law.py``,     the core: :class:`Params` (validation, derived
``theory.py``,                 quantities, time-step limits), the contact law in
``timestep.py``                NumPy, the paper's closed forms (eqs. 17-43, B.3),
                               the time-step guard of every entry point
=============================  ==================================================

:mod:`mesocontact.ase` (an ASE calculator) stands beside the scenes.

Where the law is: once per language, each a pure function. In C++,
``lammps_src/luding_contact.h`` (``normal_force``, ``tangential_force``,
``rolling_resistance``, ``twisting_resistance``); in Python,
:mod:`mesocontact.law` (``contact_force``, ``tangential_force``,
``resistance_torques``).
From a LAMMPS input line to a force: ``pair_coeff I J k1 kp kc phi_f ...`` is
parsed and checked by ``PairGranLuding::coeff`` in
``lammps_src/pair_gran_luding_setup.cpp``, mixed and derived when a run starts
(``init_style``, same file), and at each step ``compute()``
(``lammps_src/pair_gran_luding.cpp``) runs ``eval<>()`` over the
neighbour pairs, which calls ``Luding::normal_force`` with the overlap, the
normal speed and the stored history. In Python, :class:`Params` holds the same
coefficients (:meth:`Params.pair_coeff` writes the line);
:class:`~mesocontact.engines.reference.ReferenceEngine` turns it into law
coefficients (:func:`mesocontact.law.coeffs`) and calls
:func:`mesocontact.law.contact_force` on all its pairs at once.

Importing this package never imports ``lammps`` (LAMMPS imports our
entry-point hook, :mod:`mesocontact._lammps_hook`, while it starts up), so
submodules are loaded on first use; ``mesocontact.exact`` and
``mesocontact.reference`` name the engines of those names.
"""

import importlib

__version__ = "0.1.0"

_SUBMODULES = {"params", "law", "theory", "timestep", "engines", "scenes", "plots", "cli", "ase"}
#: short names for the engines users name most
_ALIASES = {"exact": "engines.exact", "reference": "engines.reference"}
_NAMES = {
    "Params": "params",
    "impact": "scenes.collisions.impacts",
    "ImpactResult": "scenes.collisions.impacts",
    "calibrate": "scenes.calibrations.calibration",
    "Calibration": "scenes.calibrations.calibration",
}

__all__ = sorted(_SUBMODULES | set(_ALIASES) | set(_NAMES))


def __getattr__(name):
    if name in _NAMES:
        return getattr(importlib.import_module("." + _NAMES[name], __name__), name)
    if name in _SUBMODULES or name in _ALIASES:
        return importlib.import_module("." + _ALIASES.get(name, name), __name__)
    raise AttributeError(f"module 'mesocontact' has no attribute {name!r}")


def __dir__():
    return __all__
