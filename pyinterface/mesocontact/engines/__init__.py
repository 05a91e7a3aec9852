"""What advances grains: the three engines, each of which calls the contact law.

- :mod:`~mesocontact.engines.lammps`     LAMMPS itself (``pair_style gran/luding``):
  :func:`open_lammps`, and a two-grain collision run in chunks (``LammpsTwoGrain``)
- :mod:`~mesocontact.engines.reference`  the NumPy engine that replicates LAMMPS
  step by step (``ReferenceEngine``), with :mod:`mesocontact.law` as its force;
  its plane walls (``fix wall/gran/luding``) are :mod:`~mesocontact.engines.walls`
  (``PlaneWall``)
- :mod:`~mesocontact.engines.exact`      the event-driven exact solver of one
  normal collision (``collide``), no time step

Engines import the core (:mod:`mesocontact.params`, :mod:`~mesocontact.law`,
:mod:`~mesocontact.theory`) and nothing above it; scenes and the command line
drive them.
"""
