"""Pictures of what the scenes measured: data in, PNG path out, no simulation.

- :mod:`~mesocontact.plots.impacts`      two-grain impacts, sweeps, the substrate and the
  paper's figures 5-16
- :mod:`~mesocontact.plots.packing`      the poured bed (and phi, Z against Bo with and
  without rolling resistance), the compaction cycle, the die
- :mod:`~mesocontact.plots.convergence`  error against run time and time step
- :mod:`~mesocontact.plots.calibration`  a measured restitution curve, its fit, the LAMMPS check

Plots take the dicts and results of :mod:`mesocontact.scenes` and import only
the core (and matplotlib's object API on the Agg canvas).
"""
