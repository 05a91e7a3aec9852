"""Restitution against chi through the Python API: LAMMPS impacts vs eqs. 27/28.

Uses mesocontact.scenes.collisions.sweeps (impacts returning arrays) and
mesocontact.plots.impacts (plots from data) and writes sweep_api.png in the working directory.

    python examples/sweep_api.py
"""

import numpy as np

from mesocontact import Params, theory
from mesocontact.plots.impacts import plot_sweep
from mesocontact.scenes.collisions import sweeps

p = Params.reference()
grains = sweeps.Grains(radius=1.1e-3, density=2000.0)
chi = sweeps.demo_chis(p, n=12)                     # log-spaced, 3 inside the window
s = sweeps.restitution_sweep(p, grains, chi=chi, engine="lammps", steps_per_tc=100)
e_theory = theory.restitution(p.eta, p.beta, chi)

print(f"{'chi':>8} {'e_n lammps':>11} {'eq. 27/28':>10}")
for c, e, t in zip(chi, s["e_n"], e_theory):
    print(f"{c:8.4f} {e:11.6f} {t:10.6f}")
print(f"max |e_n - theory| = {np.max(np.abs(s['e_n'] - e_theory)):.2e}")

line = np.geomspace(0.04, 12.0, 400)
path = plot_sweep(
    dict(x=chi, e=s["e_n"], xlabel="chi = v_i / v_p", ylabel="e_n", label="LAMMPS",
         window=theory.sticking_window(p.eta, p.beta),
         lines=[(line, theory.restitution(p.eta, p.beta, line), "eqs. 27-29", "k-")]),
    "sweep_api.png", title="reference set: eta = 4, beta = 1")
print(f"wrote {path}")
