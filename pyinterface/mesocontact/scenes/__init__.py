"""What users run: scenes that drive the engines and measure what they did.

- :mod:`~mesocontact.scenes.impacts`      ``impact()``: one two-grain collision, any engine
- :mod:`~mesocontact.scenes.sweeps`       restitution against chi or velocity, trajectories
- :mod:`~mesocontact.scenes.packing`      many grains poured onto a rough floor
- :mod:`~mesocontact.scenes.crosscheck`   LAMMPS against the reference engine, step by step
- :mod:`~mesocontact.scenes.convergence`  accuracy against time step and run time

Scenes return numbers, arrays and dicts; they draw nothing (:mod:`mesocontact.plots`)
and parse no arguments (:mod:`mesocontact.cli`).
"""
