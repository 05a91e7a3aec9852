/* -*- c++ -*- ----------------------------------------------------------
   mesocontact: fix wall/gran/luding, one grain against one wall surface:
   the law of luding_contact.h with the wall as a grain of infinite mass
   (docs/model.md sec. 11), the force and torque on the grain, the wall's
   tallies.  Included by the files whose loops call it
   (fix_wall_gran_luding_contact.cpp, fix_wall_gran_luding_mesh.cpp).
------------------------------------------------------------------------- */

#ifndef LMP_FIX_WALL_GRAN_LUDING_TOUCH_H
#define LMP_FIX_WALL_GRAN_LUDING_TOUCH_H

#include "fix_wall_gran_luding.h"
#include "fix_wall_gran_luding_internal.h"

#include <cmath>

namespace LAMMPS_NS {
namespace WallGranLuding {
  inline Luding::Vec3 row(const double *a) { return {a[0], a[1], a[2]}; }
  const Luding::Vec3 ZERO = {0.0, 0.0, 0.0};
}    // namespace WallGranLuding

/* ----------------------------------------------------------------------
   one grain and one wall surface at distance dist (centre to surface), n
   from the wall to the grain, curvature radius radius_w (inf for a plane,
   < 0 concave), wall velocity vwall at the contact point
------------------------------------------------------------------------- */

template <int UNLOAD, int ADH, int DAMP, int TANG>
FixWallGranLuding::Applied FixWallGranLuding::touch(Step &st, int i, int surface, double *hist,
                                                    double dist, const Luding::Vec3 &n,
                                                    double radius_w, const Luding::Vec3 &vwall,
                                                    const Luding::Vec3 &wwall)
{
  using namespace Luding;
  using namespace WallGranLuding;
  const double a = st.radius[i];
  const double delta = a - dist;

  // a12 = 2 a R_w / (a + R_w): 2 a for a plane; a concave wall tighter than
  // the grain has no meaningful curvature and is taken flat
  double a12 = 2.0 * a, inv_a12 = 0.5 / a;
  if (std::isfinite(radius_w) && (a + radius_w) * radius_w > 0.0) {
    a12 = 2.0 * a * radius_w / (a + radius_w);
    inv_a12 = 1.0 / a12;
  }

  Vec3 vr = {0.0, 0.0, 0.0};
  double vn = 0.0;
  if (DAMP || TANG) {
    vr = row(&st.v[3 * i]) - vwall;
    vn = -dot(vr, n);
  }
  History h;
  h.dmax = hist[0];
  h.touched = (touched_slot > 0) ? hist[touched_slot] : 0.0;
  const Result res = normal_force<UNLOAD, ADH, DAMP != 0, true>(coeffs, delta, vn, a12, inv_a12, h);
  if (st.update_history) {
    hist[0] = res.hist.dmax;
    if (touched_slot > 0) hist[touched_slot] = res.hist.touched;
  }
  st.deep_overlap |= (2.0 * delta > a);

  Vec3 force = res.f * n;
  Vec3 tor = ZERO;
  double energy = res.energy;
  if (TANG && delta > 0.0) {
    double *xi = &hist[xi_slot];
    const Vec3 wr = a * row(&st.omega[3 * i]);
    const Vec3 vt = contact_slip_velocity(vr, vn, n, wr);
    const Tangential t =
        tangential_force<DAMP != 0>(coeffs, n, vt, row(xi), res.load, st.dt, st.update_history);
    if (st.update_history) {
      xi[0] = t.xi.x;
      xi[1] = t.xi.y;
      xi[2] = t.xi.z;
    }
    force = force + t.f;
    energy += t.energy;
    tor = -a * cross(n, t.f);

    // rolling and twisting resistance against the wall: torques only, arm
    // a' = a12 / 2 (a_i for a plane), relative to the wall's rotation
    constexpr bool ROLL = (TANG & ROLLING_ON) != 0, TWIST = (TANG & TWISTING_ON) != 0;
    if (ROLL || TWIST) {
      const double arm = 0.5 * a12;
      const Vec3 w = row(&st.omega[3 * i]) - wwall;
      if (ROLL) {
        double *xr = &hist[roll_slot];
        const PlaneSpring rs = rolling_resistance<DAMP != 0>(coeffs, n, arm * cross(w, n),
                                                             row(xr), res.load, st.dt,
                                                             st.update_history);
        if (st.update_history) {
          xr[0] = rs.xi.x;
          xr[1] = rs.xi.y;
          xr[2] = rs.xi.z;
        }
        energy += rs.energy;
        tor = tor + arm * cross(n, rs.f);
      }
      if (TWIST) {
        const Twist ts = twisting_resistance<DAMP != 0>(coeffs, arm * dot(n, w), hist[twist_slot],
                                                        res.load, st.dt, st.update_history);
        if (st.update_history) hist[twist_slot] = ts.xi;
        energy += ts.energy;
        tor = tor + (arm * ts.f) * n;
      }
    }
    double *torque = &st.torque[3 * i];
    torque[0] += tor.x;
    torque[1] += tor.y;
    torque[2] += tor.z;
  } else if (TANG && st.update_history) {
    // held beyond contact: no spring
    for (int k = xi_slot; k < hsize; k++) hist[k] = 0.0;
  }

  double *f = &st.f[3 * i];
  f[0] += force.x;
  f[1] += force.y;
  f[2] += force.z;
  double *fw = st.force[surface];
  fw[0] -= force.x;
  fw[1] -= force.y;
  fw[2] -= force.z;
  st.energy += energy;
  if (delta > 0.0) st.ncontact++;

  if (st.evflag) {
    // the pair virial with the wall's contact point as partner: f (x) dist n
    const Vec3 d = dist * n;
    // (the order of LAMMPS's pair tally: xx yy zz xy xz yz = dx fy, dx fz, dy fz)
    const double v[6] = {d.x * force.x, d.y * force.y, d.z * force.z,
                         d.x * force.y, d.x * force.z, d.y * force.z};
    // as Fix::v_tally(): the grain's row, and the step's sum for the global
    if (vflag_global)
      for (int k = 0; k < 6; k++) st.virial[k] += v[k];
    if (vflag_atom)
      for (int k = 0; k < 6; k++) vatom[i][k] += v[k];
  }
  if (contacts_flag) {
    // the grain's deepest wall contact
    double *out = array_atom[i];
    if (out[3] == 0.0 || delta > out[0]) {
      out[0] = delta;
      out[1] = res.hist.dmax;
      out[2] = res.k2;
      out[3] = res.branch;
      out[4] = res.f;
    }
  }
  return Applied{force, tor};
}

}    // namespace LAMMPS_NS

#endif
