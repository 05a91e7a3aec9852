"""mesocontact: adhesive elasto-plastic contacts for sticky, plastic grains.

The contact model of Singh, Magnanimo & Luding, "Mesoscale contact models for
sticky particles" (Granular Matter, 2014), as the LAMMPS pair style
``gran/luding`` and as independent Python witnesses that check it:

- :class:`Params`            parameters, validation, derived quantities
- :mod:`mesocontact.theory`  the paper's closed forms (eqs. 17-43, B.3)
- :mod:`mesocontact.law`     the contact law in NumPy (the one Python copy)
- :mod:`mesocontact.engines` what advances grains: LAMMPS, the NumPy reference
  engine (``mesocontact.reference``) and the exact solver (``mesocontact.exact``)
- :func:`impact`             a two-grain impact with any of the engines

Importing this package never imports ``lammps`` (LAMMPS imports our
entry-point hook, :mod:`mesocontact._lammps_hook`, while it starts up), so
submodules are loaded on first use.
"""

import importlib

__version__ = "0.1.0"

_SUBMODULES = {"params", "law", "theory", "engines", "scenes", "plots", "cli", "ase"}
#: short names for the engines users name most
_ALIASES = {"exact": "engines.exact", "reference": "engines.reference"}
_NAMES = {
    "Params": "params",
    "impact": "scenes.impacts",
    "ImpactResult": "scenes.impacts",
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
