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
------------------------------------------------------------------------- */

#include "pair_gran_luding.h"

#include "luding_coeffs.h"
#include "luding_dispatch.h"
#include "luding_warnings.h"
#include "fix_luding_companion.h"
#include "luding_lammps_compat.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "fix.h"
#include "force.h"
#include "lammps.h"
#include "memory.h"
#include "modify.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "update.h"
#include "utils.h"

#include <cmath>
#include <cstring>
#include <limits>
#include <mpi.h>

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

// the coefficients a user types, their mixing rule for unset I J pairs
// (docs/model.md sec. 2.2) and their place in Coeffs; restart files and extract()
// go through this list, in this order
enum Mixing { HARMONIC, ARITHMETIC, GEOMETRIC };
struct Field {
  const char *name;
  double Coeffs::*member;
  Mixing mixing;
};
const Field FIELDS[] = {
    {"k1", &Coeffs::k1, HARMONIC},       {"kp", &Coeffs::kp, HARMONIC},
    {"kc", &Coeffs::kc, HARMONIC},       {"phi_f", &Coeffs::phi_f, ARITHMETIC},
    {"gamma_n", &Coeffs::gamma_n, HARMONIC}, {"fa", &Coeffs::fa, GEOMETRIC},
    {"kca", &Coeffs::kca, HARMONIC},     {"kt", &Coeffs::kt, HARMONIC},
    {"mu", &Coeffs::mu, ARITHMETIC},     {"gamma_t", &Coeffs::gamma_t, HARMONIC},
    {"kr", &Coeffs::kr, HARMONIC},       {"mu_r", &Coeffs::mu_r, ARITHMETIC},
    {"gamma_r", &Coeffs::gamma_r, HARMONIC}, {"ko", &Coeffs::ko, HARMONIC},
    {"mu_o", &Coeffs::mu_o, ARITHMETIC}, {"gamma_o", &Coeffs::gamma_o, HARMONIC},
};
const int NFIELDS = sizeof(FIELDS) / sizeof(FIELDS[0]);
const int NMODES = 5;    // unloading, adhesion, tangential, rolling, twisting
// restart files before rolling and twisting held the first 10 fields and 3
// modes and began with the layout; newer ones begin with this mark
const int NFIELDS_V1 = 10, NMODES_V1 = 3;
const int RESTART_MARK_V2 = -2;

// the modes of a type pair, in the order restart files keep them
int *mode_slot(Coeffs &c, int k)
{
  int *slots[NMODES] = {&c.unloading, &c.adhesion, &c.tangential, &c.rolling, &c.twisting};
  return slots[k];
}

double mix(Mixing rule, double a, double b)
{
  switch (rule) {
    case HARMONIC:
      return (a + b > 0.0) ? 2.0 * a * b / (a + b) : 0.0;
    case ARITHMETIC:
      return 0.5 * (a + b);
    default:
      return sqrt(a * b);
  }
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
  radii_may_grow = grown_warned = 0;

  // our declarations of LAMMPS internals are only valid for one version
  if (strcmp(lmp->version, LUDING_BUILT_FOR) != 0)
    error->all(FLERR,
               "pair gran/luding was built for LAMMPS version '{}' but this is LAMMPS '{}': "
               "reinstall mesocontact in this environment (pip install --force-reinstall "
               "<mesocontact source>) or build it with -DLAMMPS_SOURCE_DIR=<your lammps/src>",
               LUDING_BUILT_FOR, lmp->version);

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
  (this->*kernel[evflag ? 1 : 0])();
  // what needs all ranks waits for a step on which all re-neighbour anyway
  if (neighbor->ago == 0) collective_checks();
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

template <int UNLOAD, int ADH, int DAMP, int TANG, int EVFLAG> void PairGranLuding::eval()
{
  Step st;
  st.update_history = (update->setupflag == 0);    // never written in setup
  st.hs = layout.size;
  st.touched_slot = (ADH == JUMPIN || ADH == PER_PAIR) ? layout.touched : -1;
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

  double **x = atom->x;
  const double *radius = atom->radius;
  const int *type = atom->type;
  const bool update_history = st.update_history;
  const int hs = st.hs;

  const int inum = list->inum;
  const int *ilist = list->ilist;
  const int *numneigh = list->numneigh;
  int **firstneigh = list->firstneigh;
  int **firsttouch = fix_history->firstflag;
  double **firsthistory = fix_history->firstvalue;

  // one set of coefficients for every pair spares a per-neighbour type load
  const Coeffs *all_pairs = uniform ? &table[first_used] : nullptr;

  for (int ii = 0; ii < inum; ii++) {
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
    if (ii + HISTORY_PREFETCH_AHEAD < inum) {
      const double *coming = firsthistory[ilist[ii + HISTORY_PREFETCH_AHEAD]];
      LUDING_PREFETCH(coming);
      LUDING_PREFETCH(coming + 8);
    }

    for (int jj = 0; jj < jnum; jj++) {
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

  deep_seen |= st.deep_overlap;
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
  if (EVFLAG)
    ev_tally_xyz(i, j, st.nlocal, st.newton_pair, energy, 0.0, force.x, force.y, force.z, delx,
                 dely, delz);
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

/* ---------------------------------------------------------------------- */

void PairGranLuding::allocate()
{
  allocated = 1;
  const int n = atom->ntypes;
  stride = n + 1;

  memory->create(setflag, n + 1, n + 1, "pair:setflag");
  for (int i = 1; i <= n; i++)
    for (int j = i; j <= n; j++) setflag[i][j] = 0;
  memory->create(cutsq, n + 1, n + 1, "pair:cutsq");

  given.assign((size_t) stride * stride, Coeffs());
  table.assign((size_t) stride * stride, Coeffs());
  extracted.assign(NFIELDS, nullptr);
  for (int k = 0; k < NFIELDS; k++) {
    memory->create(extracted[k], n + 1, n + 1, "pair:coeff");
    for (int i = 0; i <= n; i++)
      for (int j = 0; j <= n; j++) extracted[k][i][j] = 0.0;
  }
  maxrad_dynamic.assign(n + 1, 0.0);
  maxrad_frozen.assign(n + 1, 0.0);
}

/* ---------------------------------------------------------------------- */

void PairGranLuding::settings(int narg, char **arg)
{
  if (narg > 0)
    error->all(FLERR,
               "pair_style gran/luding takes no arguments (got '{}'); contact parameters go in "
               "pair_coeff I J k1 kp kc phi_f [keywords]",
               arg[0]);
}

/* ----------------------------------------------------------------------
   pair_coeff I J <the coefficient words of luding_coeffs.h>
------------------------------------------------------------------------- */

void PairGranLuding::coeff(int narg, char **arg)
{
  if (!allocated) allocate();

  int ilo, ihi, jlo, jhi;
  if (narg < 2)
    error->all(FLERR, "pair_coeff gran/luding: expected I J k1 kp kc phi_f [keywords]");
  utils::bounds(FLERR, arg[0], 1, atom->ntypes, ilo, ihi, error);
  utils::bounds(FLERR, arg[1], 1, atom->ntypes, jlo, jhi, error);

  const Coeffs c = Luding::parse_coeffs(error, "pair_coeff gran/luding",
                                        "after the two atom types", narg - 2, arg + 2);

  int count = 0;
  for (int i = ilo; i <= ihi; i++) {
    for (int j = MAX(jlo, i); j <= jhi; j++) {
      given[i * stride + j] = c;
      setflag[i][j] = 1;
      count++;
    }
  }
  if (count == 0) error->all(FLERR, "pair_coeff gran/luding: no type pair in {} {}", arg[0], arg[1]);
}

/* ----------------------------------------------------------------------
   mix unset I != J pairs (docs/model.md sec. 2.2) and derive the kernel table
------------------------------------------------------------------------- */

void PairGranLuding::mix_and_derive()
{
  const int n = atom->ntypes;
  any_adhesion = any_jumpin = any_damping = any_tangential = any_rolling = any_twisting = 0;
  used.assign((size_t) stride * stride, 0);

  for (int i = 1; i <= n; i++) {
    for (int j = i; j <= n; j++) {
      // under pair_style hybrid a type pair may belong to another style:
      // neither set here nor mixable from I I and J J set here
      if (!setflag[i][j] && !(setflag[i][i] && setflag[j][j])) {
        Coeffs none = Coeffs();
        derive(none);
        table[i * stride + j] = table[j * stride + i] = none;
        continue;
      }
      used[i * stride + j] = used[j * stride + i] = 1;
      Coeffs c;
      if (setflag[i][j]) {
        c = given[i * stride + j];
      } else {
        const Coeffs &a = given[i * stride + i];
        const Coeffs &b = given[j * stride + j];
        auto must_agree = [&](int ma, int mb, const char *what, const char *na, const char *nb) {
          if (ma != mb)
            error->all(FLERR,
                       "pair gran/luding: types {} and {} use different {} ({} and {}) and "
                       "cannot be mixed; set 'pair_coeff {} {} ...' explicitly",
                       i, j, what, na, nb, i, j);
        };
        must_agree(a.unloading, b.unloading, "unloading rules", unloading_name(a.unloading),
                   unloading_name(b.unloading));
        must_agree(a.adhesion, b.adhesion, "adhesion modes", adhesion_name(a.adhesion),
                   adhesion_name(b.adhesion));
        must_agree(a.tangential, b.tangential, "tangential settings",
                   a.tangential ? "tangential" : "none", b.tangential ? "tangential" : "none");
        must_agree(a.rolling, b.rolling, "rolling settings", a.rolling ? "rolling" : "none",
                   b.rolling ? "rolling" : "none");
        must_agree(a.twisting, b.twisting, "twisting settings", a.twisting ? "twisting" : "none",
                   b.twisting ? "twisting" : "none");
        c = a;
        for (const Field &fld : FIELDS) c.*fld.member = mix(fld.mixing, a.*fld.member, b.*fld.member);
      }
      derive(c);
      table[i * stride + j] = table[j * stride + i] = c;
      for (int k = 0; k < NFIELDS; k++)
        extracted[k][i][j] = extracted[k][j][i] = c.*FIELDS[k].member;

      if (c.adhesion != NONE) any_adhesion = 1;
      if (c.adhesion == JUMPIN) any_jumpin = 1;
      // one flag for every viscous term: normal, tangential, rolling, twisting
      if (c.gamma_n > 0.0 || (c.tangential && c.gamma_t > 0.0) ||
          (c.rolling && c.gamma_r > 0.0) || (c.twisting && c.gamma_o > 0.0))
        any_damping = 1;
      if (c.tangential) any_tangential = 1;
      if (c.rolling) any_rolling = 1;
      if (c.twisting) any_twisting = 1;
    }
  }

  // one set of coefficients for every pair this style computes?
  first_used = -1;
  for (int k = 0; k < stride * stride && first_used < 0; k++)
    if (used[k]) first_used = k;
  uniform = (first_used >= 0);
  const Coeffs &first = table[first_used >= 0 ? first_used : 0];
  for (int i = 1; i <= n; i++)
    for (int j = i; j <= n; j++) {
      if (!pair_used(i, j)) continue;
      const Coeffs &c = table[i * stride + j];
      for (const Field &fld : FIELDS)
        if (c.*fld.member != first.*fld.member) uniform = 0;
      if (c.unloading != first.unloading || c.adhesion != first.adhesion ||
          c.tangential != first.tangential || c.rolling != first.rolling ||
          c.twisting != first.twisting)
        uniform = 0;
    }
}

/* ---------------------------------------------------------------------- */

void PairGranLuding::init_style()
{
  if (!atom->radius_flag || !atom->rmass_flag)
    error->all(FLERR, "pair gran/luding requires per-atom radius and rmass (use atom_style sphere)");
  if (!atom->tag_enable)
    error->all(FLERR, "pair gran/luding requires atom IDs to keep contact history "
               "(do not use atom_modify id no)");
  if (comm->ghost_velocity == 0)
    error->all(FLERR, "pair gran/luding requires ghost atoms to store velocities: add "
               "'comm_modify vel yes' to the input");

  // a grain of zero radius has no contact geometry (a12 = 0)
  double smallest = INFINITY, all_smallest;
  for (int i = 0; i < atom->nlocal; i++) smallest = MIN(smallest, atom->radius[i]);
  MPI_Allreduce(&smallest, &all_smallest, 1, MPI_DOUBLE, MPI_MIN, world);
  if (!(all_smallest > 0.0))
    error->all(FLERR, "pair gran/luding: every grain needs a radius > 0, found {} (point "
               "particles have no contact geometry)", all_smallest);

  mix_and_derive();
  if (any_tangential && (!atom->omega_flag || !atom->torque_flag))
    error->all(FLERR, "pair gran/luding: tangential friction requires per-atom omega and torque "
               "(use atom_style sphere)");

  // beyond-contact adhesion needs pairs up to a_i + a_j + |delta_a|: a
  // type-based list (a size list only holds pairs within a_i + a_j + skin)
  // whose history fix neigh/history keeps beyond contact
  beyond_contact = any_adhesion;
  int flags = NeighConst::REQ_HISTORY;
  if (!any_adhesion) flags |= NeighConst::REQ_SIZE;
  neighbor->add_request(this, flags);

  create_history_fix();
  choose_kernel();
  find_max_radii();
  inserting = !modify->get_fix_by_style("^pour").empty() ||
      !modify->get_fix_by_style("^deposit").empty();
  radii_may_grow = !modify->get_fix_by_style("^adapt").empty();
  grown_warned = 0;
  dt_warned = overlap_warned = 0;
  deep_seen = 0;
  // at the start of a run, not in the system init of write_restart or write_data
  if (update->whichflag != 0) check_timestep();
}

/* ----------------------------------------------------------------------
   largest radius per type, of grains present and announced by pour/deposit
------------------------------------------------------------------------- */

void PairGranLuding::find_max_radii()
{
  freeze_group_bit = 0;
  for (auto *ifix : modify->get_fix_by_style("^freeze")) freeze_group_bit |= ifix->groupbit;

  const int n = atom->ntypes;
  std::vector<double> dynamic(n + 1, 0.0), frozen(n + 1, 0.0);
  for (int i = 1; i <= n; i++) {
    for (const char *inserter : {"^pour", "^deposit"}) {
      for (auto *ifix : modify->get_fix_by_style(inserter)) {
        int itype = i;
        auto *maxrad = (double *) ifix->extract("radius", itype);
        if (maxrad && *maxrad > dynamic[i]) dynamic[i] = *maxrad;
      }
    }
  }
  const double *radius = atom->radius;
  const int *mask = atom->mask;
  const int *type = atom->type;
  for (int i = 0; i < atom->nlocal; i++) {
    double &slot = (mask[i] & freeze_group_bit) ? frozen[type[i]] : dynamic[type[i]];
    slot = MAX(slot, radius[i]);
  }
  MPI_Allreduce(dynamic.data(), maxrad_dynamic.data(), n + 1, MPI_DOUBLE, MPI_MAX, world);
  MPI_Allreduce(frozen.data(), maxrad_frozen.data(), n + 1, MPI_DOUBLE, MPI_MAX, world);
}

/* ----------------------------------------------------------------------
   fix NEIGH_HISTORY with 1 value per contact (dmax), +1 with jump-in
   adhesion (touched), +3 with friction (xi), +3 with rolling (xi_r), +1
   with twisting (xi_o) resistance; its ID is stable so restarts find it
------------------------------------------------------------------------- */

PairGranLuding::HistoryLayout PairGranLuding::needed_layout() const
{
  HistoryLayout need{1, -1, -1, -1, -1};
  if (any_jumpin) need.touched = need.size++;
  if (any_tangential) {
    need.xi = need.size;
    need.size += 3;
  }
  if (any_rolling) {
    need.roll = need.size;
    need.size += 3;
  }
  if (any_twisting) need.twist = need.size++;
  return need;
}

// a slot the coefficients need that the layout does not have: "jump-in",
// "tangential", or nullptr if none is missing
const char *PairGranLuding::missing_slot(const HistoryLayout &have, const HistoryLayout &need)
{
  if (need.touched >= 0 && have.touched < 0) return "jump-in";
  if (need.xi >= 0 && have.xi < 0) return "tangential";
  if (need.roll >= 0 && have.roll < 0) return "rolling";
  if (need.twist >= 0 && have.twist < 0) return "twisting";
  return nullptr;
}

void PairGranLuding::create_history_fix()
{
  HistoryLayout need = needed_layout();
  if (layout_restart.size > 0) {
    // the stored layout decides what the restarted history means
    if (const char *missing = missing_slot(layout_restart, need))
      error->all(FLERR,
                 "pair gran/luding: the restart file keeps no {} history, which these pair "
                 "coefficients need; start such runs from a data file instead",
                 missing);
    need = layout_restart;
  }

  // the restart's layout holds for the history it brought, i.e. for the
  // first run after read_restart only
  layout_restart.size = 0;

  const std::string &id = history_id;
  const std::string cmd = fmt::format("{} all NEIGH_HISTORY {}", id, need.size);
  if (fix_history == nullptr) {
    auto *companion = static_cast<FixLudingCompanion *>(modify->replace_fix(
        companion_id() + "_DUMMY", companion_id() + " all GRAN_LUDING_COMPANION", 0));
    companion->pair = this;
    modify->replace_fix(history_id + "_DUMMY", cmd, 0);
    layout = need;
  } else if (missing_slot(layout, need)) {
    // pair_coeff switched jump-in or friction on between runs: the layout
    // grows.  LAMMPS replaces a fix only under a new ID: go through a
    // placeholder so that the history fix keeps its ID and its place
    modify->replace_fix(id, id + "_DUMMY all DUMMY", 0);
    modify->replace_fix(id + "_DUMMY", cmd, 0);
    layout = need;
    if (comm->me == 0)
      error->warning(FLERR, "pair gran/luding: jump-in adhesion, friction, rolling or twisting "
                     "resistance was switched on between runs; contact history was reset");
  }

  Fix *fix = modify->get_fix_by_id(id);
  if (!fix || strcmp(fix->style, "NEIGH_HISTORY") != 0)
    error->all(FLERR, "pair gran/luding: could not find its history fix {}", id);
  fix_history = static_cast<FixNeighHistory *>(fix);
  fix_history->pair = this;
}

/* ----------------------------------------------------------------------
   warn (once per run, rank 0) when dt is unsafe for the stiffest branch of
   the lightest grains: Luding::shortest_contact_time() (luding_coeffs.h)
   with mr = m_i m_j / (m_i + m_j) between mobile grains and mr = m_i
   against a frozen one.  Types without grains yet (fix pour, fix deposit)
   are checked when their first grains arrive (collective_checks()).
------------------------------------------------------------------------- */

void PairGranLuding::check_timestep()
{
  const int n = atom->ntypes;
  const double none = std::numeric_limits<double>::max();
  // per type: the lightest mobile grain, and (as 1 - x) whether any is frozen
  std::vector<double> local(2 * (n + 1), none), all(2 * (n + 1));
  std::vector<int> count(n + 1, 0), mobile_count(n + 1, 0);
  for (int i = 0; i < atom->nlocal; i++) {
    const int t = atom->type[i];
    if (atom->mask[i] & freeze_group_bit) {
      local[n + 1 + t] = 0.0;
    } else {
      local[t] = MIN(local[t], atom->rmass[i]);
      count[t]++;
    }
  }
  MPI_Allreduce(local.data(), all.data(), 2 * (n + 1), MPI_DOUBLE, MPI_MIN, world);
  MPI_Allreduce(count.data(), mobile_count.data(), n + 1, MPI_INT, MPI_SUM, world);
  const double *lightest = all.data();
  auto frozen = [&](int t) { return all[n + 1 + t] == 0.0; };
  auto mobile = [&](int t) { return lightest[t] != none; };
  // two mobile grains of one type can meet only if the type has two
  auto pair_of_mobiles = [&](int i, int j) {
    return mobile(i) && mobile(j) && (i != j || mobile_count[i] > 1 || inserting);
  };

  double tmin = none;
  timestep_pending = 0;
  for (int i = 1; i <= n; i++) {
    if (!mobile(i) && !frozen(i)) timestep_pending = inserting;
    for (int j = i; j <= n; j++) {
      if (!pair_used(i, j)) continue;
      const Coeffs &c = coeffs(i, j);
      const double mi = lightest[i], mj = lightest[j];
      if (pair_of_mobiles(i, j)) tmin = MIN(tmin, shortest_contact_time(c, mi * mj / (mi + mj)));
      if (mobile(i) && frozen(j)) tmin = MIN(tmin, shortest_contact_time(c, mi));
      if (frozen(i) && mobile(j)) tmin = MIN(tmin, shortest_contact_time(c, mj));
    }
  }
  if (tmin == none || dt_warned) return;
  dt_warned = warn_unsafe_timestep(error, comm->me, "pair gran/luding",
                                   "stiffest branch, lightest grains", update->dt, tmin);
}

/* ----------------------------------------------------------------------
   on every rank, on re-neighbouring steps and at the end of a run (one
   reduction, not one every step): report a deep overlap flagged on any rank
   once, from rank 0; check the time step for grains that have arrived
------------------------------------------------------------------------- */

void PairGranLuding::collective_checks()
{
  report_deep_overlap(error, world, comm->me,
                      "pair gran/luding: an overlap exceeds half the smaller grain radius",
                      (long) update->ntimestep, deep_seen, overlap_warned);
  if (timestep_pending && !dt_warned) check_timestep();
  if (radii_may_grow && !grown_warned) check_radii();
}

/* ----------------------------------------------------------------------
   the neighbour cutoff of each type pair was built from the largest radii
   at the start of the run: a grain grown past them (fix adapt diameter)
   can miss contacts, with adhesion (a type-based list) as soon as it grows,
   without (a size list) once it has eaten half the skin
------------------------------------------------------------------------- */

void PairGranLuding::check_radii()
{
  const int n = atom->ntypes;
  std::vector<double> local(2 * (n + 1), 0.0), all(2 * (n + 1));
  for (int i = 0; i < atom->nlocal; i++) {
    const int t = atom->type[i];
    double &slot = (atom->mask[i] & freeze_group_bit) ? local[n + 1 + t] : local[t];
    slot = MAX(slot, atom->radius[i]);
  }
  MPI_Allreduce(local.data(), all.data(), 2 * (n + 1), MPI_DOUBLE, MPI_MAX, world);
  const double slack = beyond_contact ? 0.0 : 0.5 * neighbor->skin;
  for (int t = 1; t <= n; t++) {
    const double built = MAX(maxrad_dynamic[t], maxrad_frozen[t]);
    const double now = MAX(all[t], all[n + 1 + t]);
    if (now > built + slack) {
      grown_warned = 1;
      if (comm->me == 0)
        error->warning(FLERR,
                       "pair gran/luding: grains of type {} grew to radius {:.6g}, past the {:.6g} "
                       "the neighbour cutoff was built for at the start of the run: contacts "
                       "may be missed; grow them in shorter runs (each run rebuilds the cutoff)",
                       t, now, built);
      return;
    }
  }
}

/* ---------------------------------------------------------------------- */

double PairGranLuding::init_one(int i, int j)
{
  // cutoff = sum of the largest radii of the two types, for dynamic/dynamic
  // and dynamic/frozen pairs (not frozen/frozen), plus the adhesion range
  double cutoff = maxrad_dynamic[i] + maxrad_dynamic[j];
  cutoff = MAX(cutoff, maxrad_frozen[i] + maxrad_dynamic[j]);
  cutoff = MAX(cutoff, maxrad_dynamic[i] + maxrad_frozen[j]);

  // two types of frozen grains only never interact: no neighbours at all
  if (maxrad_dynamic[i] == 0.0 && maxrad_dynamic[j] == 0.0 &&
      (maxrad_frozen[i] > 0.0 || maxrad_frozen[j] > 0.0))
    return 0.0;

  // no grains of these types yet (e.g. a later fix pour): use the largest
  // radius of any type, since a zero cutoff would break neighbour binning
  if (cutoff == 0.0) {
    double maxrad = 0.0;
    for (int k = 1; k <= atom->ntypes; k++)
      maxrad = MAX(maxrad, MAX(maxrad_dynamic[k], maxrad_frozen[k]));
    cutoff = 2.0 * maxrad;
  }
  return cutoff + coeffs(i, j).range;
}

/* ----------------------------------------------------------------------
   fix adapt wrote new values into arrays that extract() handed out: take
   them as the coefficients of their type pairs (an unset pair keeps being
   mixed unless adapted itself), check them with the pair_coeff rules, and
   derive the kernel table again; the contact history is kept
------------------------------------------------------------------------- */

void PairGranLuding::reinit()
{
  const char *command = "fix adapt on pair gran/luding";
  const int n = atom->ntypes;
  for (int i = 1; i <= n; i++) {
    for (int j = i; j <= n; j++) {
      if (!pair_used(i, j)) continue;
      const Coeffs &now = table[i * stride + j];
      Coeffs c = setflag[i][j] ? given[i * stride + j] : now;
      bool changed = false;
      for (int k = 0; k < NFIELDS; k++) {
        const double value = extracted[k][i][j];
        if (value == now.*FIELDS[k].member) continue;
        const std::string name = FIELDS[k].name;
        if (name == "fa" || name == "kca")
          error->all(FLERR, "{}: {} of types {} {} cannot change during a run: it sets the "
                     "adhesion range and so the neighbour cutoff", command, name, i, j);
        const struct {
          int on;
          const char *what, *names[3];
        } optional[] = {{c.tangential, "tangential friction", {"kt", "mu", "gamma_t"}},
                        {c.rolling, "rolling resistance", {"kr", "mu_r", "gamma_r"}},
                        {c.twisting, "twisting resistance", {"ko", "mu_o", "gamma_o"}}};
        for (const auto &term : optional)
          for (const char *param : term.names)
            if (!term.on && name == param)
              error->all(FLERR, "{}: types {} {} have no {}, so no {} to adapt", command, i, j,
                         term.what, name);
        c.*FIELDS[k].member = value;
        changed = true;
      }
      if (!changed) continue;
      validate_coeffs(error, fmt::format("{} (types {} {})", command, i, j), c);
      given[i * stride + j] = c;
      setflag[i][j] = 1;
    }
  }
  mix_and_derive();
  choose_kernel();
  Pair::reinit();    // cutoffs, unchanged: the adhesion range is fixed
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
                              double /*factor_coul*/, double /*factor_lj*/, double &fforce)
{
  for (int k = 0; k < single_extra; k++) svector[k] = 0.0;
  fforce = 0.0;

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

/* ----------------------------------------------------------------------
   fix neigh/history hands a pair's history to the partner atom: dmax and
   touched are symmetric and copied; the tangential spring is seen from the
   other grain, so it changes sign; the rolling and twisting springs are the
   same from either grain (luding_contact.h), so they are copied
------------------------------------------------------------------------- */

void PairGranLuding::transfer_history(double *source, double *target, int, int)
{
  for (int k = 0; k < layout.size; k++) target[k] = source[k];
  if (layout.xi >= 0)
    for (int k = layout.xi; k < layout.xi + 3; k++) target[k] = -source[k];
}

void PairGranLuding::clear_resistance_springs(double *history) const
{
  if (layout.roll >= 0) history[layout.roll] = history[layout.roll + 1] = history[layout.roll + 2] = 0.0;
  if (layout.twist >= 0) history[layout.twist] = 0.0;
}

/* ----------------------------------------------------------------------
   Between runs the write_restart command migrates atoms and rebuilds the
   ghost atoms but not the neighbour lists, and then fix neigh/history copies
   the history from the stale list into the atoms it writes: contacts with a
   migrated or ghost partner get the wrong partners, in the file and in
   memory (LAMMPS's own granular styles share this).  Called on every rank by
   fix GRAN_LUDING_COMPANION just before: finish what a run's setup does,
   rebuild the lists and hand them the history (saved by atom ID at the end
   of the run).
------------------------------------------------------------------------- */

void PairGranLuding::prepare_history_for_restart()
{
  if (update->whichflag == 0 && fix_history && list) {
    neighbor->build(1);
    static_cast<Fix *>(fix_history)->post_neighbor();
  }
}

/* ----------------------------------------------------------------------
   restart: the history layout and every set type pair
------------------------------------------------------------------------- */

void PairGranLuding::write_restart(FILE *fp)
{
  const int stored[7] = {RESTART_MARK_V2, NFIELDS,     layout.size, layout.touched,
                         layout.xi,       layout.roll, layout.twist};
  fwrite(stored, sizeof(int), 7, fp);
  for (int i = 1; i <= atom->ntypes; i++) {
    for (int j = i; j <= atom->ntypes; j++) {
      fwrite(&setflag[i][j], sizeof(int), 1, fp);
      if (setflag[i][j]) {
        Coeffs c = given[i * stride + j];
        double values[NFIELDS];
        int modes[NMODES];
        for (int k = 0; k < NFIELDS; k++) values[k] = c.*FIELDS[k].member;
        for (int k = 0; k < NMODES; k++) modes[k] = *mode_slot(c, k);
        fwrite(values, sizeof(double), NFIELDS, fp);
        fwrite(modes, sizeof(int), NMODES, fp);
      }
    }
  }
}

void PairGranLuding::read_restart(FILE *fp)
{
  allocate();
  const int me = comm->me;
  // [mark, nfields, layout (5)] or, in files before rolling and twisting,
  // the layout's first three values
  int stored[7] = {0, 0, 0, -1, -1, -1, -1};
  if (me == 0) {
    utils::sfread(FLERR, stored, sizeof(int), 3, fp, nullptr, error);
    if (stored[0] == RESTART_MARK_V2) utils::sfread(FLERR, &stored[3], sizeof(int), 4, fp, nullptr, error);
  }
  MPI_Bcast(stored, 7, MPI_INT, 0, world);
  int nfields = NFIELDS_V1, nmodes = NMODES_V1;
  if (stored[0] == RESTART_MARK_V2) {
    if (stored[1] != NFIELDS)
      error->all(FLERR, "pair gran/luding: the restart file keeps {} coefficients per type pair, "
                 "this version {}: it was written by another version of mesocontact",
                 stored[1], NFIELDS);
    nfields = NFIELDS;
    nmodes = NMODES;
    layout_restart = {stored[2], stored[3], stored[4], stored[5], stored[6]};
  } else {
    layout_restart = {stored[0], stored[1], stored[2], -1, -1};
  }

  for (int i = 1; i <= atom->ntypes; i++) {
    for (int j = i; j <= atom->ntypes; j++) {
      if (me == 0) utils::sfread(FLERR, &setflag[i][j], sizeof(int), 1, fp, nullptr, error);
      MPI_Bcast(&setflag[i][j], 1, MPI_INT, 0, world);
      if (!setflag[i][j]) continue;
      double values[NFIELDS] = {0.0};
      int modes[NMODES] = {0};
      if (me == 0) {
        utils::sfread(FLERR, values, sizeof(double), nfields, fp, nullptr, error);
        utils::sfread(FLERR, modes, sizeof(int), nmodes, fp, nullptr, error);
      }
      MPI_Bcast(values, NFIELDS, MPI_DOUBLE, 0, world);
      MPI_Bcast(modes, NMODES, MPI_INT, 0, world);
      Coeffs &c = given[i * stride + j];
      for (int k = 0; k < NFIELDS; k++) c.*FIELDS[k].member = values[k];
      for (int k = 0; k < NMODES; k++) *mode_slot(c, k) = modes[k];
    }
  }
}

/* ----------------------------------------------------------------------
   data files: the same words a user would type after "pair_coeff I J"
------------------------------------------------------------------------- */

std::string PairGranLuding::coeff_string(int i, int j) const
{
  return coeff_words(setflag[i][j] ? given[i * stride + j] : coeffs(i, j));
}

void PairGranLuding::write_data(FILE *fp)
{
  for (int i = 1; i <= atom->ntypes; i++) fmt::print(fp, "{} {}\n", i, coeff_string(i, i));
}

void PairGranLuding::write_data_all(FILE *fp)
{
  for (int i = 1; i <= atom->ntypes; i++)
    for (int j = i; j <= atom->ntypes; j++) fmt::print(fp, "{} {} {}\n", i, j, coeff_string(i, j));
}

/* ----------------------------------------------------------------------
   extract("k1" ... "gamma_o", the names of FIELDS, and "damping" for
   gamma_n): the per-type-pair values in use (mixed where not set), valid
   after the first run's init
------------------------------------------------------------------------- */

void *PairGranLuding::extract(const char *name, int &dim)
{
  dim = 2;
  const std::string key = (strcmp(name, "damping") == 0) ? "gamma_n" : name;
  for (int k = 0; k < NFIELDS && k < (int) extracted.size(); k++)
    if (key == FIELDS[k].name) return (void *) extracted[k];
  return nullptr;
}

double PairGranLuding::memory_usage()
{
  return Pair::memory_usage() + (double) (table.size() + given.size()) * sizeof(Coeffs) +
      (double) NFIELDS * stride * stride * sizeof(double);
}
