"""What advances grains: the three engines, each of which calls the contact law.

- :mod:`~mesocontact.engines.lammps`     LAMMPS itself (``pair_style gran/luding``,
  ``fix wall/gran/luding``): :func:`open_lammps`, and a two-grain collision
  (``LammpsTwoGrain``) or a grain-wall impact (``LammpsWall``) run in chunks
- :mod:`~mesocontact.engines.reference`  the NumPy engine that replicates LAMMPS
  step by step (``ReferenceEngine``), with :mod:`mesocontact.law` as its force;
  its plane walls (``fix wall/gran/luding``) are :mod:`~mesocontact.engines.walls`
  (``PlaneWall``)
- :mod:`~mesocontact.engines.exact`      the event-driven exact solver of one
  normal collision (``collide``), no time step
- :mod:`~mesocontact.engines.runners`    one head-on impact (two grains or grain
  and wall) in ``"lammps"`` or ``"reference"``, chosen by name (``impact_runner``)

Engines import the core (:mod:`mesocontact.params`, :mod:`~mesocontact.law`,
:mod:`~mesocontact.theory`) and nothing above it; scenes and the command line
drive them.
"""
