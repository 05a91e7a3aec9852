/* -*- c++ -*- ----------------------------------------------------------
   mesocontact: the adhesive elasto-plastic contact law of
   Singh, Magnanimo & Luding, "Mesoscale contact models for sticky particles"
   (Granular Matter 2014), with the friction, rolling and twisting
   resistance of Luding, "Cohesive, frictional powders" (Granular Matter
   2008), as specified in docs/model.md.

   This header is the ONLY place in C++ where the force law lives: a pure
   inline function of (coefficients, overlap, normal speed, reduced radius,
   history) returning the force, the energy, the branch and the new history.
   The pair style (pair_gran_luding.cpp) loops over neighbours and calls it;
   the wall fix (fix_wall_gran_luding_contact.cpp) calls it with the wall as
   partner.

   Optional terms are selected at compile time (template arguments), so a
   scene without damping or adhesion carries no code for them.
------------------------------------------------------------------------- */

#ifndef LMP_LUDING_CONTACT_H
#define LMP_LUDING_CONTACT_H

#include <cmath>

namespace LAMMPS_NS {
namespace Luding {

  // k2 interpolation between k1 and kp (paper eq. 10 and eq. 42)
  enum Unloading { LINEAR = 0, SQRT = 1 };
  // non-contact adhesion (paper sec. 2.3)
  enum Adhesion { NONE = 0, REVERSIBLE = 1, JUMPIN = 2 };
  // what the friction template argument holds (bits): tangential friction,
  // and with it rolling and/or twisting resistance
  enum Friction { FRICTION_OFF = 0, TANGENTIAL_ON = 1, ROLLING_ON = 2, TWISTING_ON = 4 };

  // template value: read the mode of each type pair at run time
  // (only used when different type pairs use different modes)
  enum { PER_PAIR = -1 };

  // branch codes reported through single() / compute pair/local
  enum Branch { BRANCH_NONE = 0, BRANCH_LOADING = 1, BRANCH_K2 = 2, BRANCH_TENSILE = 3,
                BRANCH_NONCONTACT = 4 };

  // Coefficients of one type pair: the user's numbers plus what the hot
  // loop needs, derived once by derive() so the kernel never divides by a
  // per-type constant.
  struct Coeffs {
    // as given in pair_coeff (or mixed)
    double k1, kp, kc, phi_f, gamma_n, fa, kca;
    int unloading, adhesion;
    double kt, mu, gamma_t;    // tangential friction (Luding 2008); tangential = 0: off
    int tangential;
    double kr, mu_r, gamma_r;  // rolling resistance (needs tangential); rolling = 0: off
    int rolling;
    double ko, mu_o, gamma_o;  // twisting resistance (needs tangential); twisting = 0: off
    int twisting;
    // derived
    double dk;            // kp - k1
    double dp_per_a12;    // delta_p / a12 = kp phi_f / (kp - k1)  (eq. 11); inf if kp == k1
    double a12_per_dp;    // its inverse; 0 if kp == k1
    double tensile_c;     // linear tensile reset: 4 (k1 + kc) / (kp - k1); 0 if kp == k1
    double sqrt_c;        // sqrt tensile reset: (1 + beta) / eta = (k1 + kc) / (kp - k1)
    double range;         // |delta_a| = fa / kca: reach of non-contact adhesion (0 if none)
    double u0;            // adhesion potential at delta = 0: -fa^2 / (2 kca)
    double inv_kt;        // 1 / kt (0 without friction)
    double inv_kr;        // 1 / kr (0 without rolling resistance)
    double inv_ko;        // 1 / ko (0 without twisting resistance)
  };

  inline void derive(Coeffs &c)
  {
    c.dk = c.kp - c.k1;
    const bool elastic = !(c.dk > 0.0);
    c.dp_per_a12 = elastic ? INFINITY : c.kp * c.phi_f / c.dk;
    c.a12_per_dp = elastic ? 0.0 : c.dk / (c.kp * c.phi_f);
    c.tensile_c = elastic ? 0.0 : 4.0 * (c.k1 + c.kc) / c.dk;
    c.sqrt_c = elastic ? 0.0 : (c.k1 + c.kc) / c.dk;
    c.inv_kt = (c.kt > 0.0) ? 1.0 / c.kt : 0.0;
    c.inv_kr = (c.kr > 0.0) ? 1.0 / c.kr : 0.0;
    c.inv_ko = (c.ko > 0.0) ? 1.0 / c.ko : 0.0;
    if (c.adhesion == NONE) {
      c.fa = 0.0;
      c.range = 0.0;
      c.u0 = 0.0;
    } else {
      c.range = c.fa / c.kca;
      c.u0 = -0.5 * c.fa * c.range;
    }
  }

  // per-contact memory kept by fix neigh/history
  struct History {
    double dmax;       // history overlap (>= 0), symmetric between partners
    double touched;    // jump-in only: 1 once in contact since entering the range
  };

  struct Result {
    double f;         // normal force, > 0 repulsive (force on i is f n, n from j to i)
    double energy;    // recoverable energy (model.md sec. 7)
    double k2;        // current un/reloading stiffness (0 out of contact)
    double load;      // f_hys + kc delta >= 0: the normal load of the Coulomb limit
    int branch;
    History hist;     // history after this evaluation
  };

  // Positive root s of  s^3 - y s - c y = 0  (model.md sec. 4, sqrt rule,
  // divided by eta; c = (1 + beta)/eta).  The cubic is convex and increasing
  // beyond its single positive root, and s0 = sqrt(y) + cbrt(c y) lies above
  // it, so Newton's iteration descends monotonically onto the root.
  inline double sqrt_tensile_root(double y, double c)
  {
    double s = std::sqrt(y) + std::cbrt(c * y);
    for (int it = 0; it < 60; ++it) {
      const double g = s * s * s - y * s - c * y;
      const double dg = 3.0 * s * s - y;
      const double step = g / dg;
      s -= step;
      if (!(step > 1.0e-15 * s)) break;
    }
    return s;
  }

  /* ----------------------------------------------------------------------
     The normal force between two grains (model.md secs. 4-7).
       delta : overlap a_i + a_j - r (> 0 in contact)
       vn    : normal approach speed -(v_i - v_j).n (only read if DAMP)
       a12   : reduced radius 2 a_i a_j / (a_i + a_j), inv_a12 its inverse
       (the caller has both from one division)
       h     : history before this evaluation
     UNLOAD, ADH: a mode or PER_PAIR; DAMP: viscous term on/off;
     ENERGY: whether the energy is wanted.
  ------------------------------------------------------------------------- */

  template <int UNLOAD, int ADH, bool DAMP, bool ENERGY>
  inline Result normal_force(const Coeffs &c, double delta, double vn, double a12,
                             double inv_a12, const History &h)
  {
    const int unloading = (UNLOAD == PER_PAIR) ? c.unloading : UNLOAD;
    const int adhesion = (ADH == PER_PAIR) ? c.adhesion : ADH;
#ifdef LUDING_NORMAL_ONLY
    (void) adhesion;
#endif

    Result r;
    r.f = 0.0;
    r.energy = 0.0;
    r.k2 = 0.0;
    r.load = 0.0;
    r.branch = BRANCH_NONE;
    r.hist.dmax = 0.0;
    r.hist.touched = 0.0;

    if (delta > 0.0) {
      // 1. loading raises the history overlap
      const double dmax = (delta > h.dmax) ? delta : h.dmax;
      r.branch = (delta >= h.dmax) ? BRANCH_LOADING : BRANCH_K2;

      // 2. k2 from the history overlap, capped at the plastic flow limit
      const double delta_p = c.dp_per_a12 * a12;      // inf when kp == k1
      const double inv_delta_p = c.a12_per_dp * inv_a12;  // 0 when kp == k1
      const double d = (dmax < delta_p) ? dmax : delta_p;
      double s = d * inv_delta_p;
      if (unloading == SQRT) s = std::sqrt(s);
      double k2 = c.k1 + c.dk * s;

      // 3. f = k2 (delta - delta0) with delta0 = (1 - k1/k2) d, written
      //    without the division; equals k1 delta on first loading
      double fhys = k2 * delta - c.dk * s * d;
      double dmax_new = dmax;

      // 4. irreversible tensile branch: clamp to -kc delta and lower dmax
      //    so that the k2 line of the new dmax passes through (delta, -kc delta)
      const double tensile_line = -c.kc * delta;
      if (!(fhys < tensile_line)) {
        // re-evaluating a contact whose dmax was just reset puts it on the
        // tensile line to round-off: report it there (the force is the same)
        if (fhys - tensile_line <= 1.0e-12 * k2 * delta) r.branch = BRANCH_TENSILE;
      } else {
        fhys = tensile_line;
        r.branch = BRANCH_TENSILE;
        if (unloading == SQRT) {
          const double sn = sqrt_tensile_root(delta * inv_delta_p, c.sqrt_c);
          dmax_new = sn * sn * delta_p;
          k2 = c.k1 + c.dk * sn;
        } else {
          dmax_new = 0.5 * (delta + std::sqrt(delta * delta + c.tensile_c * delta * delta_p));
          k2 = c.k1 + c.dk * (dmax_new * inv_delta_p);
        }
      }

      r.f = fhys;
      r.k2 = k2;
      r.load = fhys + c.kc * delta;
      r.hist.dmax = dmax_new;
      if (ENERGY) r.energy = 0.5 * fhys * fhys / k2;    // 0.5 k2 (delta - delta0)^2

#ifndef LUDING_NORMAL_ONLY    // (benchmark build without the optional terms, see BENCHMARKS.md)
      // 5. constant adhesive pull in contact
      if (adhesion != NONE) {
        r.f -= c.fa;
        if (ENERGY) r.energy += c.u0 - c.fa * delta;
        if (adhesion == JUMPIN) r.hist.touched = 1.0;
      }

      // 6. viscous damping, in contact only, never clipped
      if (DAMP) r.f += c.gamma_n * vn;
#endif
    }
#ifndef LUDING_NORMAL_ONLY
    else if (adhesion != NONE) {
      // non-contact adhesion for delta_a < delta <= 0
      const bool in_range = (delta > -c.range);
      const bool active = in_range && (adhesion == REVERSIBLE || h.touched > 0.0);
      if (active) {
        r.f = -c.fa - c.kca * delta;
        r.branch = BRANCH_NONCONTACT;
        if (ENERGY) r.energy = -c.fa * (delta + c.range) - 0.5 * c.kca * (delta * delta - c.range * c.range);
      }
      if (adhesion == JUMPIN && in_range) r.hist.touched = h.touched;
    }
#endif
    return r;
  }

  // a 3-vector by value: the compiler keeps its parts in registers, where
  // arrays indexed in loops would live on the stack
  struct Vec3 {
    double x, y, z;
  };
  inline Vec3 operator+(const Vec3 &a, const Vec3 &b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
  inline Vec3 operator-(const Vec3 &a, const Vec3 &b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
  inline Vec3 operator*(double s, const Vec3 &a) { return {s * a.x, s * a.y, s * a.z}; }
  inline double dot(const Vec3 &a, const Vec3 &b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
  inline Vec3 cross(const Vec3 &a, const Vec3 &b)
  {
    return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
  }

  // velocity of i relative to j at the contact point, in the tangent plane:
  // vr = v_i - v_j, vn = -vr.n, wr = a_i w_i + a_j w_j (contact point of i
  // at -a_i n, of j at +a_j n)
  inline Vec3 contact_slip_velocity(const Vec3 &vr, double vn, const Vec3 &n, const Vec3 &wr)
  {
    return vr + vn * n + cross(n, wr);
  }

  /* ----------------------------------------------------------------------
     A spring in the tangent plane with a viscous term and a Coulomb-type
     limit, for contacts (delta > 0):
       f = -(k xi + gamma v),  |f| <= mu load
     xi is the spring (history), advanced by v dt in real steps (advance)
     and kept in the tangent plane as the contact turns; beyond the limit f
     sits on it along the trial force and the spring is reset so that
     k |xi| = |f|.  Tangential friction (docs/model.md sec. 10) and rolling
     resistance (sec. 12) are this spring with their own coefficients.
  ------------------------------------------------------------------------- */

  struct PlaneSpring {
    Vec3 f;           // force on i (friction) or rolling "force" f_r
    Vec3 xi;          // spring after this evaluation
    double energy;    // 0.5 k |xi|^2
  };

  // DAMP: the viscous term gamma v is compiled in
  template <bool DAMP>
  inline PlaneSpring plane_spring(double k, double inv_k, double gamma, double mu, const Vec3 &n,
                                  const Vec3 &v, Vec3 xi, double load, double dt, bool advance)
  {
    if (advance) xi = xi + dt * v;
    xi = xi - dot(xi, n) * n;
    PlaneSpring s;
    s.f = -k * xi;
    if (DAMP) s.f = s.f - gamma * v;
    const double fmag2 = dot(s.f, s.f);
    const double flimit = mu * (load > 0.0 ? load : 0.0);
    if (fmag2 > flimit * flimit) {
      s.f = (flimit / std::sqrt(fmag2)) * s.f;
      xi = -inv_k * s.f;
    }
    s.xi = xi;
    s.energy = 0.5 * k * dot(xi, xi);
    return s;
  }

  /* ----------------------------------------------------------------------
     Tangential friction with the adhesion-shifted Coulomb limit (Luding,
     "Cohesive, frictional powders", 2008):
       f_t  = -(kt xi + gamma_t v_t),  |f_t| <= mu (f_n,contact + kc delta + fa)
     where f_n,contact = f_hys - fa, so the bracket is Result::load.
       n : unit normal (j to i);  vt: tangential velocity of i relative to j
       at the contact point (contact_slip_velocity)
  ------------------------------------------------------------------------- */

  using Tangential = PlaneSpring;

  template <bool DAMP>
  inline Tangential tangential_force(const Coeffs &c, const Vec3 &n, const Vec3 &vt, Vec3 xi,
                                     double load, double dt, bool advance)
  {
    return plane_spring<DAMP>(c.kt, c.inv_kt, c.gamma_t, c.mu, n, vt, xi, load, dt, advance);
  }

  /* ----------------------------------------------------------------------
     Rolling and twisting resistance (docs/model.md sec. 12), limits shifted
     by the adhesion like the Coulomb limit (the same load).  With
     a' = a_i a_j / (a_i + a_j) = a12 / 2 and w = w_i - w_j:
       rolling velocity  v_r = a' w x n   (in the tangent plane)
       twisting velocity v_o = a' n . w
       f_r = -(kr xi_r + gamma_r v_r), |f_r| <= mu_r load: torques a' n x f_r
             on i and -a' n x f_r on j
       f_o = -(ko xi_o + gamma_o v_o), |f_o| <= mu_o load: torques a' f_o n
             on i and -a' f_o n on j
     Seen from j (n -> -n, w -> -w) both velocities are the same, so the
     springs xi_r and xi_o are the same for both partners (copied, not
     negated, when the history changes owner).
  ------------------------------------------------------------------------- */

  template <bool DAMP>
  inline PlaneSpring rolling_resistance(const Coeffs &c, const Vec3 &n, const Vec3 &vr,
                                        Vec3 xi_r, double load, double dt, bool advance)
  {
    return plane_spring<DAMP>(c.kr, c.inv_kr, c.gamma_r, c.mu_r, n, vr, xi_r, load, dt, advance);
  }

  struct Twist {
    double f;         // twisting "force" f_o
    double xi;        // spring after this evaluation
    double energy;    // 0.5 ko xi_o^2
  };

  template <bool DAMP>
  inline Twist twisting_resistance(const Coeffs &c, double vo, double xi_o, double load,
                                   double dt, bool advance)
  {
    if (advance) xi_o += dt * vo;
    Twist t;
    t.f = -c.ko * xi_o;
    if (DAMP) t.f -= c.gamma_o * vo;
    const double flimit = c.mu_o * (load > 0.0 ? load : 0.0);
    if (std::fabs(t.f) > flimit) {
      t.f = (t.f > 0.0) ? flimit : -flimit;
      xi_o = -c.inv_ko * t.f;
    }
    t.xi = xi_o;
    t.energy = 0.5 * c.ko * xi_o * xi_o;
    return t;
  }

}    // namespace Luding
}    // namespace LAMMPS_NS

#endif
