/* ----------------------------------------------------------------------
   mesocontact: pair_style gran/luding

   pair_coeff I J k1 kp kc phi_f [damping g] [unloading linear|sqrt]
              [adhesion none|reversible fa kca|jumpin fa kca]
              [tangential kt mu gamma_t] [rolling kr mu_r gamma_r]
              [twisting ko mu_o gamma_o]

   Path of a force: pair_coeff -> coeff() reads the words with
   Luding::parse_coeffs() (luding_coeffs.h, shared with the wall fix);
   init_style() mixes unset pairs, derives the per-pair constants, picks the
   compiled kernel and sets up neighbour lists and fix neigh/history;
   compute() runs eval<>(), which calls Luding::normal_force(),
   Luding::tangential_force(), Luding::rolling_resistance() and
   Luding::twisting_resistance() (the force law, luding_contact.h) for every
   neighbour pair.

   This file holds that force path: construction, compute(), the kernels
   and single().  The setup of a run (pair_coeff, mixing, init_style, the
   history layout, checks) is in pair_gran_luding_setup.cpp; history
   hand-over, restart and data files, extract() in pair_gran_luding_restart.cpp.
------------------------------------------------------------------------- */

#include "pair_gran_luding.h"

#include "luding_dispatch.h"
#include "luding_lammps_compat.h"

#include "atom.h"
#include "error.h"
#include "force.h"
#include "lammps.h"
#include "memory.h"
#include "modify.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "update.h"

#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;
using namespace Luding;

namespace {
// a row of a LAMMPS per-atom array (x, v, f, omega, torque) as a Vec3
inline Vec3 row(const double *a) { return {a[0], a[1], a[2]}; }
// the contiguous storage behind a per-atom array (null before any atom exists):
// Memory::create/grow allocate an n x 3 array as one block, row i at a[0] + 3 i
inline double *flat(double **a) { return a ? a[0] : nullptr; }
inline void store(double *a, const Vec3 &b)
{
  a[0] = b.x;
  a[1] = b.y;
  a[2] = b.z;
}
inline void add(double *a, const Vec3 &b)
{
  a[0] += b.x;
  a[1] += b.y;
  a[2] += b.z;
}
inline void subtract(double *a, const Vec3 &b)
{
  a[0] -= b.x;
  a[1] -= b.y;
  a[2] -= b.z;
}

// the history fix of the first gran/luding in a LAMMPS instance is always
// NEIGH_HISTORY_LUDING, whatever else ran in the process before (a restart
// finds its history by this ID); further ones (pair hybrid) get a suffix
const char *const HISTORY_ID = "NEIGH_HISTORY_LUDING";
}    // namespace

/* ---------------------------------------------------------------------- */

PairGranLuding::PairGranLuding(LAMMPS *lmp) :
    Pair(lmp), stride(0), any_adhesion(0), any_jumpin(0), any_damping(0), any_tangential(0),
    any_rolling(0), any_twisting(0), uniform(0), layout{1, -1, -1, -1, -1},
    layout_restart{0, -1, -1, -1, -1}, fix_history(nullptr),
    overlap_warned(0), deep_seen(0), dt_warned(0), freeze_group_bit(0), inserting(0),
    timestep_pending(0)
{
  first_used = -1;
  radii_may_grow = grown_warned = sub_style_special = 0;

  single_enable = 1;
  no_virial_fdotr_compute = 1;
  finitecutflag = 1;
  writedata = 1;
  single_extra = 14;    // delta dmax k2 branch, f_t[3], xi[3], rolling torque[3], twisting torque
  svector = new double[single_extra];
  nondefault_history_transfer = 1;    // dmax is copied to the partner, not negated
  beyond_contact = 0;
  kernel[0] = kernel[1] = nullptr;

  // placeholders replaced in init_style() by the restart helper and fix
  // NEIGH_HISTORY, so that both keep this position in the fix list (LAMMPS
  // convention) and the helper comes first; created without a suffix (-sf
  // omp would make NEIGH_HISTORY/omp, whose history handling differs)
  history_id = HISTORY_ID;
  for (int k = 1; modify->get_fix_by_id(history_id) || modify->get_fix_by_id(history_id + "_DUMMY");
       k++)
    history_id = HISTORY_ID + std::string("_") + std::to_string(k);
  modify->add_fix(companion_id() + "_DUMMY all DUMMY", 0);
  modify->add_fix(history_id + "_DUMMY all DUMMY", 0);
}

/* ---------------------------------------------------------------------- */

PairGranLuding::~PairGranLuding()
{
  if (copymode) return;
  delete[] svector;

  for (const std::string &id :
       {history_id, history_id + "_DUMMY", companion_id(), companion_id() + "_DUMMY"})
    if (modify->get_fix_by_id(id)) modify->delete_fix(id);

  for (auto &array : extracted) memory->destroy(array);
  if (allocated) {
    memory->destroy(setflag);
    memory->destroy(cutsq);
  }
}

/* ---------------------------------------------------------------------- */

void PairGranLuding::compute(int eflag, int vflag)
{
  ev_init(eflag, vflag);
  if (sub_style_special) check_special_bonds();    // hybrid's per-style factors
  Step st = step_setup();
  (this->*kernel[evflag ? 1 : 0])(st, 0, list->inum);
  step_finish(st);
}

/* ----------------------------------------------------------------------
   the step as the kernels see it: LAMMPS's arrays, empty tallies
------------------------------------------------------------------------- */

PairGranLuding::Step PairGranLuding::step_setup()
{
  Step st;
  st.update_history = (update->setupflag == 0);    // never written in setup
  st.hs = layout.size;
  st.touched_slot = layout.touched;
  st.xi_slot = layout.xi;
  st.roll_slot = layout.roll;
  st.twist_slot = layout.twist;
  st.dt = update->dt;
  st.nlocal = atom->nlocal;
  st.newton_pair = force->newton_pair;
  st.deep_overlap = 0;
  st.v = flat(atom->v);
  st.f = flat(atom->f);
  st.omega = flat(atom->omega);
  st.torque = flat(atom->torque);
  st.eng_vdwl = 0.0;
  for (double &v : st.virial) v = 0.0;
  st.eatom = eflag_atom ? eatom : nullptr;
  st.vatom = vflag_atom ? flat(vatom) : nullptr;
  st.rows = list->ilist;
  return st;
}

// the step's tallies into the pair's; what needs all ranks waits for a
// step on which all re-neighbour anyway
void PairGranLuding::step_finish(const Step &st)
{
  eng_vdwl += st.eng_vdwl;
  if (vflag_global)
    for (int k = 0; k < 6; k++) virial[k] += st.virial[k];
  deep_seen |= st.deep_overlap;
  if (neighbor->ago == 0) collective_checks();
}

/* ----------------------------------------------------------------------
   energy and virial of one pair, by the rules of Pair::ev_tally_xyz() and
   in its order of additions: all of it with newton on, else half for each
   owned partner
------------------------------------------------------------------------- */

void PairGranLuding::tally(Step &st, int i, int j, double energy, const Vec3 &force,
                           double delx, double dely, double delz) const
{
  const bool newton = st.newton_pair != 0;
  const bool i_owned = newton || i < st.nlocal, j_owned = newton || j < st.nlocal;
  if (eflag_global) {
    if (newton) {
      st.eng_vdwl += energy;
    } else {
      if (i_owned) st.eng_vdwl += 0.5 * energy;
      if (j_owned) st.eng_vdwl += 0.5 * energy;
    }
  }
  if (eflag_atom) {
    if (i_owned) st.eatom[i] += 0.5 * energy;
    if (j_owned) st.eatom[j] += 0.5 * energy;
  }
  if (!vflag_either) return;
  const double v[6] = {delx * force.x, dely * force.y, delz * force.z,
                       delx * force.y, delx * force.z, dely * force.z};
  if (vflag_global) {
    for (int k = 0; k < 6; k++) {
      if (newton) {
        st.virial[k] += v[k];
      } else {
        if (i_owned) st.virial[k] += 0.5 * v[k];
        if (j_owned) st.virial[k] += 0.5 * v[k];
      }
    }
  }
  if (vflag_atom) {
    for (int k = 0; k < 6; k++) {
      if (i_owned) st.vatom[6 * i + k] += 0.5 * v[k];
      if (j_owned) st.vatom[6 * j + k] += 0.5 * v[k];
    }
  }
}

/* ----------------------------------------------------------------------
   the neighbour loop; everything physical happens in luding_contact.h

   Most neighbours are not touching.  The loop only sorts them out; the
   interacting pairs go to interact(), kept out of line so the sorting loop
   stays short (inlining it measured no faster).
------------------------------------------------------------------------- */

#if defined(__GNUC__)
#define LUDING_NOINLINE __attribute__((noinline))
#define LUDING_PREFETCH(address) __builtin_prefetch(address)
#else
#define LUDING_NOINLINE
#define LUDING_PREFETCH(address) ((void) (address))
#endif
// grains ahead whose history is prefetched (1 to 8 measured the same, BENCHMARKS.md)
static constexpr int HISTORY_PREFETCH_AHEAD = 2;

template <int UNLOAD, int ADH, int DAMP, int TANG, int EVFLAG>
void PairGranLuding::eval(Step &st, int begin, int end)
{
  if (!(ADH == JUMPIN || ADH == PER_PAIR)) st.touched_slot = -1;

  double **x = atom->x;
  const double *radius = atom->radius;
  const int *type = atom->type;
  const double *special_lj = force->special_lj;
  const bool update_history = st.update_history;
  const int hs = st.hs;

  const int *ilist = st.rows;
  const int *numneigh = list->numneigh;
  int **firstneigh = list->firstneigh;
  int **firsttouch = fix_history->firstflag;
  double **firsthistory = fix_history->firstvalue;

  // one set of coefficients for every pair spares a per-neighbour type load
  const Coeffs *all_pairs = uniform ? &table[first_used] : nullptr;

  for (int ii = begin; ii < end; ii++) {
    const int i = ilist[ii];
    const double xtmp = x[i][0];
    const double ytmp = x[i][1];
    const double ztmp = x[i][2];
    const double radi = radius[i];
    const Coeffs *crow = &table[type[i] * stride];
    int *touch = firsttouch[i];
    double *allhistory = firsthistory[i];
    const int *jlist = firstneigh[i];
    const int jnum = numneigh[i];
    // the contact history is read only for touching pairs, at scattered
    // places the hardware does not foresee: ask early for the first 128 bytes
    // of a coming grain's block (its ~4 neighbours' slots; reading beyond a
    // short block is harmless, a prefetch never faults)
    if (ii + HISTORY_PREFETCH_AHEAD < end) {
      const double *coming = firsthistory[ilist[ii + HISTORY_PREFETCH_AHEAD]];
      LUDING_PREFETCH(coming);
      LUDING_PREFETCH(coming + 8);
    }

    for (int jj = 0; jj < jnum; jj++) {
      // bonded partners with special_bonds lj 0 never touch (as in LAMMPS's
      // granular styles); the special bits are set only in molecular systems
      if (sbmask(jlist[jj]) && special_lj[sbmask(jlist[jj])] == 0.0) continue;
      const int j = jlist[jj] & NEIGHMASK;
      const double delx = xtmp - x[j][0];
      const double dely = ytmp - x[j][1];
      const double delz = ztmp - x[j][2];
      const double rsq = delx * delx + dely * dely + delz * delz;
      const double radj = radius[j];
      const double radsum = radi + radj;

      // without adhesion only overlapping pairs interact; with it, pairs
      // within the adhesion range |delta_a| beyond contact too
      const Coeffs *cp = nullptr;
      double reach = radsum;
      if (ADH != NONE) {
        cp = all_pairs ? all_pairs : &crow[type[j]];
        reach += cp->range;
      }
      if (rsq >= reach * reach) {
        // forget the contact when the pair separates; most neighbours are
        // already apart, so test before writing
        if (update_history && touch[jj]) {
          touch[jj] = 0;
          for (int k = 0; k < hs; k++) allhistory[hs * jj + k] = 0.0;
        }
        continue;
      }
      if (ADH == NONE) cp = all_pairs ? all_pairs : &crow[type[j]];
      if (update_history) touch[jj] = 1;
      interact<UNLOAD, ADH, DAMP, TANG, EVFLAG>(st, *cp, i, j, radi, radj, delx, dely, delz, rsq,
                                                &allhistory[hs * jj]);
    }
  }
}

/* ----------------------------------------------------------------------
   one interacting pair: geometry, the law, history, forces, torques, tally
------------------------------------------------------------------------- */

template <int UNLOAD, int ADH, int DAMP, int TANG, int EVFLAG>
LUDING_NOINLINE void PairGranLuding::interact(Step &st, const Coeffs &c, int i, int j,
                                              double radi, double radj, double delx,
                                              double dely, double delz, double rsq,
                                              double *history)
{
  constexpr bool ROLL = (TANG & ROLLING_ON) != 0, TWIST = (TANG & TWISTING_ON) != 0;
  const double radsum = radi + radj;
  // with friction, fetch the rotation early: its loads then overlap the rest
  Vec3 wi = {0.0, 0.0, 0.0}, wj = {0.0, 0.0, 0.0}, wr = {0.0, 0.0, 0.0};
  if (TANG) {
    wi = row(&st.omega[3 * i]);
    wj = row(&st.omega[3 * j]);
    wr = radi * wi + radj * wj;
  }

  // one division gives 1/r, a12 and 1/a12
  const double r = sqrt(rsq);
  const double rr = radi * radj;
  const double w = 1.0 / (r * radsum * rr);
  const double rinv = w * radsum * rr;
  const double a12 = 2.0 * rr * rr * r * w;
  const double inv_a12 = 0.5 * radsum * radsum * r * w;
  const double delta = radsum - r;
  const Vec3 n = {delx * rinv, dely * rinv, delz * rinv};
  Vec3 vr = {0.0, 0.0, 0.0};
  double vn = 0.0;
  if (DAMP || TANG) {
    vr = row(&st.v[3 * i]) - row(&st.v[3 * j]);
    vn = -dot(vr, n);
  }

  History h;
  h.dmax = history[0];
  h.touched = (st.touched_slot > 0) ? history[st.touched_slot] : 0.0;
  const Result res = normal_force<UNLOAD, ADH, DAMP != 0, EVFLAG != 0>(c, delta, vn, a12, inv_a12, h);

  if (st.update_history) {
    history[0] = res.hist.dmax;
    if (st.touched_slot > 0) history[st.touched_slot] = res.hist.touched;
  }
  st.deep_overlap |= (2.0 * delta > (radi < radj ? radi : radj));

  Vec3 force = res.f * n;
  double energy = res.energy;
  const bool j_force = st.newton_pair || j < st.nlocal;

  if (TANG && delta > 0.0 && c.tangential) {
    double *xi = &history[st.xi_slot];
    const Vec3 vt = contact_slip_velocity(vr, vn, n, wr);
    const Tangential t =
        tangential_force<DAMP != 0>(c, n, vt, row(xi), res.load, st.dt, st.update_history);
    if (st.update_history) store(xi, t.xi);
    force = force + t.f;
    if (EVFLAG) energy += t.energy;

    // torque of the tangential force about each centre: -a (n x f_t)
    const Vec3 tor = cross(n, t.f);
    subtract(&st.torque[3 * i], radi * tor);
    if (j_force) subtract(&st.torque[3 * j], radj * tor);

    // rolling and twisting resistance: torques only, with the arm a' = a12/2
    if ((ROLL || TWIST) && (c.rolling || c.twisting)) {
      const double arm = 0.5 * a12;
      const Vec3 w = wi - wj;
      Vec3 rolling_torque = {0.0, 0.0, 0.0};
      if (ROLL && c.rolling) {
        double *xr = &history[st.roll_slot];
        const PlaneSpring rs = rolling_resistance<DAMP != 0>(c, n, arm * cross(w, n), row(xr),
                                                             res.load, st.dt, st.update_history);
        if (st.update_history) store(xr, rs.xi);
        if (EVFLAG) energy += rs.energy;
        rolling_torque = arm * cross(n, rs.f);
      } else if (ROLL && st.update_history) {
        store(&history[st.roll_slot], {0.0, 0.0, 0.0});
      }
      if (TWIST && c.twisting) {
        double *xo = &history[st.twist_slot];
        const Twist ts = twisting_resistance<DAMP != 0>(c, arm * dot(n, w), *xo, res.load, st.dt,
                                                        st.update_history);
        if (st.update_history) *xo = ts.xi;
        if (EVFLAG) energy += ts.energy;
        rolling_torque = rolling_torque + (arm * ts.f) * n;
      } else if (TWIST && st.update_history) {
        history[st.twist_slot] = 0.0;
      }
      add(&st.torque[3 * i], rolling_torque);
      if (j_force) subtract(&st.torque[3 * j], rolling_torque);
    } else if ((ROLL || TWIST) && st.update_history) {
      clear_resistance_springs(history);
    }
  } else if (TANG && st.update_history) {
    // held by adhesion beyond contact (or a pair set without friction):
    // no tangential, rolling or twisting spring
    store(&history[st.xi_slot], {0.0, 0.0, 0.0});
    if (ROLL || TWIST) clear_resistance_springs(history);
  }

  add(&st.f[3 * i], force);
  if (j_force) subtract(&st.f[3 * j], force);
  if (EVFLAG) tally(st, i, j, energy, force, delx, dely, delz);
}

/* ---------------------------------------------------------------------- */

void PairGranLuding::clear_resistance_springs(double *history) const
{
  if (layout.roll >= 0) history[layout.roll] = history[layout.roll + 1] = history[layout.roll + 2] = 0.0;
  if (layout.twist >= 0) history[layout.twist] = 0.0;
}

/* ----------------------------------------------------------------------
   compile-time kernel selection: one instantiation per combination of the
   optional terms in use, so the loop has no branch for a term that is off
------------------------------------------------------------------------- */

template <int UNLOAD, int ADH, int DAMP, int TANG> void PairGranLuding::select()
{
  kernel[0] = &PairGranLuding::eval<UNLOAD, ADH, DAMP, TANG, 0>;
  kernel[1] = &PairGranLuding::eval<UNLOAD, ADH, DAMP, TANG, 1>;
}

namespace {
// the mode shared by all type pairs, or PER_PAIR if they differ
int common_mode(const std::vector<int> &modes)
{
  for (int m : modes)
    if (m != modes.front()) return PER_PAIR;
  return modes.front();
}
}    // namespace

void PairGranLuding::choose_kernel()
{
  std::vector<int> unload_modes, adh_modes;
  const int n = atom->ntypes;
  for (int i = 1; i <= n; i++)
    for (int j = i; j <= n; j++) {
      if (!pair_used(i, j)) continue;
      unload_modes.push_back(coeffs(i, j).unloading);
      adh_modes.push_back(coeffs(i, j).adhesion);
    }
  const int u = unload_modes.empty() ? LINEAR : common_mode(unload_modes);
  const int a = adh_modes.empty() ? NONE : common_mode(adh_modes);

#ifdef LUDING_NORMAL_ONLY
  // benchmark build: the one kernel of a plain scene, nothing else compiled
  if (u != LINEAR || a != NONE || any_damping || any_tangential)
    error->all(FLERR, "pair gran/luding: this build (LUDING_NORMAL_ONLY) has only linear "
               "unloading without damping, adhesion or friction");
#endif

  const int fric = friction_bits(any_tangential, any_rolling, any_twisting);
  dispatch_kernel<true>(u, a, any_damping != 0, fric, *this);
}

/* ----------------------------------------------------------------------
   history index of pair (i,j) in the pair's neighbour list, or -1
------------------------------------------------------------------------- */

int PairGranLuding::history_index(int i, int j)
{
  // only owned atoms have neighbour rows in a half list
  if (!list || !fix_history || !fix_history->firstvalue || i >= atom->nlocal) return -1;
  const int *jlist = list->firstneigh[i];
  const int jnum = list->numneigh[i];
  for (int jj = 0; jj < jnum; jj++)
    if ((jlist[jj] & NEIGHMASK) == j) return jj;
  return -1;
}

/* ----------------------------------------------------------------------
   one pair, for compute pair/local (history is read, never written):
   returns the energy (normal part, plus the tangential, rolling and
   twisting springs), fforce = f_n / r, svector = delta, dmax, k2, branch,
   then with friction the tangential force on i (3) and the spring xi seen
   from i (3), the rolling torque on i (3) and the twisting torque on i
   along n (1).  Between steps LAMMPS holds owned atoms at the full step and
   ghost atoms at the half step of the last communication, so for a pair
   with a ghost partner the velocity terms mix the two (as in every LAMMPS
   granular pair style's single())
------------------------------------------------------------------------- */

double PairGranLuding::single(int i, int j, int itype, int jtype, double rsq,
                              double /*factor_coul*/, double factor_lj, double &fforce)
{
  for (int k = 0; k < single_extra; k++) svector[k] = 0.0;
  fforce = 0.0;
  if (factor_lj == 0.0) return 0.0;    // bonded grains that do not touch

  const double radi = atom->radius[i];
  const double radj = atom->radius[j];
  const double radsum = radi + radj;
  const Coeffs &c = coeffs(itype, jtype);
  const double r = sqrt(rsq);
  const double delta = radsum - r;
  svector[0] = delta;
  if (delta <= -c.range) return 0.0;    // beyond reach: nothing acts

  double **x = atom->x;
  double **v = atom->v;
  const Vec3 d = row(x[i]) - row(x[j]);
  const Vec3 n = {d.x / r, d.y / r, d.z / r};
  const Vec3 vr = row(v[i]) - row(v[j]);
  const double vn = -dot(vr, n);

  // the pair's history sits with i (j in i's list) or with j
  History h;
  h.dmax = h.touched = 0.0;
  Vec3 xi = {0.0, 0.0, 0.0}, xi_r = {0.0, 0.0, 0.0};
  double xi_o = 0.0;
  int owner = i, jj = history_index(i, j);
  if (jj < 0 && j < atom->nlocal) {
    owner = j;
    jj = history_index(j, i);
  }
  if (jj >= 0) {
    const double *history = &fix_history->firstvalue[owner][layout.size * jj];
    h.dmax = history[0];
    if (layout.touched > 0) h.touched = history[layout.touched];
    if (layout.xi >= 0) {
      const double sign = (owner == i) ? 1.0 : -1.0;    // xi is stored as seen by its owner
      xi = sign * row(&history[layout.xi]);
    }
    // the rolling and twisting springs are the same seen from either grain
    if (layout.roll >= 0) xi_r = row(&history[layout.roll]);
    if (layout.twist >= 0) xi_o = history[layout.twist];
  }

  const Result res =
      normal_force<PER_PAIR, PER_PAIR, true, true>(c, delta, vn, 2.0 * radi * radj / radsum,
                                                   0.5 * radsum / (radi * radj), h);
  fforce = res.f / r;
  svector[1] = res.hist.dmax;
  svector[2] = res.k2;
  svector[3] = res.branch;
  double energy = res.energy;

  if (c.tangential && delta > 0.0) {
    double **omega = atom->omega;
    const Vec3 wr = radi * row(omega[i]) + radj * row(omega[j]);
    const Vec3 vt = contact_slip_velocity(vr, vn, n, wr);
    const Tangential t = tangential_force<true>(c, n, vt, xi, res.load, update->dt, false);
    store(&svector[4], t.f);
    store(&svector[7], t.xi);
    energy += t.energy;

    // rolling torque on i (3) and twisting torque on i along n (1)
    const double arm = radi * radj / radsum;
    const Vec3 w = row(omega[i]) - row(omega[j]);
    if (c.rolling) {
      const PlaneSpring rs =
          rolling_resistance<true>(c, n, arm * cross(w, n), xi_r, res.load, update->dt, false);
      store(&svector[10], arm * cross(n, rs.f));
      energy += rs.energy;
    }
    if (c.twisting) {
      const Twist ts = twisting_resistance<true>(c, arm * dot(n, w), xi_o, res.load, update->dt,
                                                 false);
      svector[13] = arm * ts.f;
      energy += ts.energy;
    }
  }
  return energy;
}
