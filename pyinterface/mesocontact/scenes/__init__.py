"""What users run: scenes that drive the engines and measure what they did.

Two grains:

- :mod:`~mesocontact.scenes.impacts`      ``impact()``: one head-on collision, any engine
- :mod:`~mesocontact.scenes.sweeps`       restitution against chi or velocity, trajectories,
  the time step and chi <-> velocity helpers, the README's demo
- :mod:`~mesocontact.scenes.paper`        the data of the paper's figures 5-16
- :mod:`~mesocontact.scenes.substrate`    deposition on a large frozen grain (cold spray)
- :mod:`~mesocontact.scenes.calibration`  parameters from a measured restitution curve
  (``calibrate()``), its data rules and CSV file in
  :mod:`~mesocontact.scenes.restitution_data`

Many grains, in LAMMPS (:mod:`~mesocontact.scenes.many_grains`: what they share):

- :mod:`~mesocontact.scenes.packing`      a bed poured onto a rough floor, or into a box
- :mod:`~mesocontact.scenes.packing_sweep` such beds against the Bond number, with and
  without rolling resistance, over seeds
- :mod:`~mesocontact.scenes.compaction`   a sticky packing compressed and unloaded
- :mod:`~mesocontact.scenes.die`          sticky grains compacted by a piston in a die

Checks of the engines:

- :mod:`~mesocontact.scenes.crosscheck`   LAMMPS against the reference engine, step by
  step (its scenes and LAMMPS run: :mod:`~mesocontact.scenes.crosscheck_scenes`)
- :mod:`~mesocontact.scenes.convergence`  accuracy against time step and run time

Scenes return numbers, arrays and dicts; they draw nothing (:mod:`mesocontact.plots`)
and parse no arguments (:mod:`mesocontact.cli`).
"""
