"""Calibration through the Python API: a restitution curve in, a pair_coeff line out.

Reads examples/restitution_data.csv (synthetic: the closed forms for eta = 6,
beta = 0.5, v_p = 0.271754 m/s with 1% noise; the file's header says how it was
made), fits eta, beta and v_p with k1 = 100 N/m, runs the fitted line in LAMMPS
at the measured velocities and writes calibrate_api.png in the working directory.

    python examples/calibrate_api.py
"""

import os

import numpy as np

import mesocontact as mc
from mesocontact import theory
from mesocontact.plots.calibration import plot_calibration
from mesocontact.scenes.calibrations import calibration
from mesocontact.scenes.calibrations.restitution_data import read_csv, relative_sigma

HERE = os.path.dirname(os.path.abspath(__file__))
TRUE = dict(eta=6.0, beta=0.5, v_p=0.271754)            # what the data file was made from

data = read_csv(os.path.join(HERE, "restitution_data.csv"))
cal = mc.calibrate(data.velocity, data.e, radius=1.1e-3, density=2000.0, k1=100.0,
                   sigma=relative_sigma(data.e, 0.01))  # the file's noise: 1% of e

print(cal.summary())
for name, true in TRUE.items():
    fit, sd = getattr(cal, name), cal.sigma[name]
    print(f"{name}: fitted {fit:.5g} +/- {sd:.2g}, true {true:g} "
          f"({(fit - true) / true:+.2%}, {(fit - true) / sd:+.1f} sigma)")
print(f"pair_coeff * * {cal.rounded().pair_coeff()}")

def true_e(v):
    return theory.restitution(TRUE["eta"], TRUE["beta"], v / TRUE["v_p"])   # eqs. 27-29


check = calibration.verify(cal, params=cal.rounded())   # LAMMPS runs the printed line
print(f"LAMMPS at the {len(data)} measured velocities: max |e - fit| = "
      f"{check['max_diff_fit']:.1e}, max |e - true curve| = "
      f"{np.max(np.abs(check['e'] - true_e(data.velocity))):.1e}")
line = np.geomspace(2e-3, 4.0, 400)

path = plot_calibration(calibration.figure_data(cal, check, (line, true_e(line), "true curve")),
                        "calibrate_api.png")
print(f"wrote {path}")
