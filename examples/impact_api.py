"""One two-grain impact through the Python API, with each of the three engines (and one
grain on a plane wall).

The paper's reference parameters (Singh, Magnanimo & Luding, figs. 5, 7, 9):
k1 = 100 N/m, kp = 500 N/m, kc = 100 N/m, phi_f = 0.05, radius 1.1 mm,
density 2000 kg/m^3. At chi = v_i/v_p = 0.34 eq. 27 gives e_n = 0.43644.

    python examples/impact_api.py
"""

import math

import mesocontact
from mesocontact import Params, theory

p = Params.reference()
radius, density = 1.1e-3, 2000.0
m = 4.0 / 3.0 * math.pi * radius**3 * density
mr, a12 = m / 2.0, radius                 # two equal grains
chi = 0.34
v = chi * p.v_p(mr, a12)                  # eq. 13: v_p = sqrt(k1/mr) delta_p

print(f"pair_coeff * * {p.pair_coeff()}")
print(f"eta = {p.eta:g}, beta = {p.beta:g}, v_p = {p.v_p(mr, a12):.5f} m/s, "
      f"sticking window chi = {theory.chi_c1(p.eta, p.beta):.4f} .. {theory.chi_c2(p.eta, p.beta):.4f}")
print(f"theory (eq. 27): e_n = {theory.restitution(p.eta, p.beta, chi):.6f}")

dt = p.contact_time(mr, "kp") / 100       # t_c(kp)/100
for engine in ("lammps", "reference", "exact"):
    r = mesocontact.impact(p, radius, density, v, engine=engine,
                           dt=None if engine == "exact" else dt)
    print(f"{engine:>9}: e = {r.e:.6f}  e_n = {r.e_n:.6f}  stuck = {r.stuck}  "
          f"dmax/delta_p = {r.dmax / p.delta_p(a12):.4f}")

# a sticking impact inside the window, and a damped one (no closed form: exact solver)
r = mesocontact.impact(p, radius, density, 0.8 * p.v_p(mr, a12), dt=dt)
print(f"chi = 0.8: stuck = {r.stuck} (window {theory.sticking_window(p.eta, p.beta)})")
pd = Params.reference(damping=5e-3)
lam = mesocontact.impact(pd, radius, density, v, dt=dt)
ex = mesocontact.impact(pd, radius, density, v, engine="exact")
print(f"damping 5e-3 kg/s: e = {lam.e:.5f} (lammps), {ex.e:.5f} (exact solver)")

# the same grain on a plane wall (fix wall/gran/luding in LAMMPS): mr = m, a12 = 2 radius
# (docs/model.md sec. 11), so the same chi gives the same e_n of eq. 27
vw = chi * p.v_p(m, 2.0 * radius)
w = mesocontact.impact(p, radius, density, vw, wall=True, dt=p.contact_time(m, "kp") / 100)
print(f"plane wall (lammps): chi = {w.chi:.4f}, e = {w.e:.6f}, partner = {w.partner}")
