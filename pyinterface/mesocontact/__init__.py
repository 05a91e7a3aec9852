"""mesocontact: adhesive elasto-plastic contacts for sticky, plastic grains.

The contact model of Singh, Magnanimo & Luding, "Mesoscale contact models for
sticky particles" (Granular Matter, 2014), as the LAMMPS pair style
``gran/luding`` and as independent Python witnesses that check it:

- :class:`Params`            parameters, validation, derived quantities
- :mod:`mesocontact.theory`  the paper's closed forms (eqs. 17-43, B.3)
- :mod:`mesocontact.exact`   exact event-driven solver for pair collisions
- :mod:`mesocontact.law`     the contact law in NumPy (the one Python copy)
- :mod:`mesocontact.reference` NumPy engine replicating LAMMPS step by step
- :func:`impact`             a two-grain impact with any of the engines

Importing this package never imports ``lammps`` (LAMMPS imports our
entry-point hook, :mod:`mesocontact._lammps_hook`, while it starts up), so
submodules are loaded on first use.
"""

import importlib

__version__ = "0.1.0"

_SUBMODULES = {
    "params", "theory", "exact", "law", "reference", "lammps_driver", "impacts",
    "crosscheck", "scenes", "cli", "ase",
}
_NAMES = {
    "Params": "params",
    "impact": "impacts",
    "ImpactResult": "impacts",
}

__all__ = sorted(_SUBMODULES | set(_NAMES))


def __getattr__(name):
    if name in _NAMES:
        return getattr(importlib.import_module("." + _NAMES[name], __name__), name)
    if name in _SUBMODULES:
        return importlib.import_module("." + name, __name__)
    raise AttributeError(f"module 'mesocontact' has no attribute {name!r}")


def __dir__():
    return __all__
