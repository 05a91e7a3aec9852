/* ----------------------------------------------------------------------
   mesocontact: pair_style gran/luding

   pair_coeff I J k1 kp kc phi_f [damping gamma_n] [unloading linear|sqrt]
              [adhesion none | reversible fa kca | jumpin fa kca]

   Path of a force: pair_coeff -> coeff() validates and stores the numbers;
   init_style() mixes unset pairs, derives the per-pair constants, picks the
   compiled kernel and sets up neighbour lists and fix neigh/history;
   compute() runs eval<>(), which calls Luding::normal_force() (the force
   law, luding_contact.h) for every neighbour pair.
------------------------------------------------------------------------- */

#include "pair_gran_luding.h"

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
const double MY_PI = 3.14159265358979323846;

// a time step above this fraction of the shortest contact time is unsafe
const double UNSAFE_DT_FRACTION = 1.0 / 20.0;
const double RECOMMENDED_DT_FRACTION = 1.0 / 50.0;

const char *unloading_name(int mode) { return mode == SQRT ? "sqrt" : "linear"; }
const char *adhesion_name(int mode)
{
  return mode == REVERSIBLE ? "reversible" : (mode == JUMPIN ? "jumpin" : "none");
}

double harmonic_mean(double a, double b) { return (a + b > 0.0) ? 2.0 * a * b / (a + b) : 0.0; }

std::string history_fix_id(int instance) { return "NEIGH_HISTORY_LUDING" + std::to_string(instance); }
std::string dummy_fix_id(int instance) { return history_fix_id(instance) + "_DUMMY"; }
}    // namespace

/* ---------------------------------------------------------------------- */

PairGranLuding::PairGranLuding(LAMMPS *lmp) :
    Pair(lmp), k1(nullptr), kp(nullptr), kc(nullptr), phi_f(nullptr), gamma_n(nullptr),
    fa(nullptr), kca(nullptr), unloading(nullptr), adhesion(nullptr), stride(0), any_adhesion(0),
    any_jumpin(0), any_damping(0), size_history(1), history_size_restart(0), fix_dummy(nullptr),
    fix_history(nullptr), onerad_dynamic(nullptr), onerad_frozen(nullptr),
    maxrad_dynamic(nullptr), maxrad_frozen(nullptr), overlap_warned(0)
{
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
  single_extra = 4;    // delta dmax k2 branch
  svector = new double[single_extra];
  nondefault_history_transfer = 1;    // dmax is copied to the partner, not negated
  beyond_contact = 0;
  kernel[0] = kernel[1] = nullptr;

  // placeholder replaced by fix NEIGH_HISTORY in init_style(), so that the
  // history fix keeps this position in the fix list (LAMMPS convention)
  fix_dummy = modify->add_fix(dummy_fix_id(instance_me) + " all DUMMY");
}

/* ---------------------------------------------------------------------- */

PairGranLuding::~PairGranLuding()
{
  if (copymode) return;
  delete[] svector;

  const std::string id = fix_history ? history_fix_id(instance_me) : dummy_fix_id(instance_me);
  if (modify->get_fix_by_id(id)) modify->delete_fix(id);

  if (allocated) {
    memory->destroy(setflag);
    memory->destroy(cutsq);
    memory->destroy(k1);
    memory->destroy(kp);
    memory->destroy(kc);
    memory->destroy(phi_f);
    memory->destroy(gamma_n);
    memory->destroy(fa);
    memory->destroy(kca);
    memory->destroy(unloading);
    memory->destroy(adhesion);
    delete[] onerad_dynamic;
    delete[] onerad_frozen;
    delete[] maxrad_dynamic;
    delete[] maxrad_frozen;
  }
}

/* ---------------------------------------------------------------------- */

void PairGranLuding::compute(int eflag, int vflag)
{
  ev_init(eflag, vflag);
  (this->*kernel[evflag ? 1 : 0])();
}

/* ----------------------------------------------------------------------
   the neighbour loop; everything physical happens in normal_force()
------------------------------------------------------------------------- */

template <int UNLOAD, int ADH, int DAMP, int EVFLAG> void PairGranLuding::eval()
{
  // history (dmax, touched) is written in real steps only, never in setup
  const bool update_history = (update->setupflag == 0);
  const bool has_touched = (ADH == JUMPIN || ADH == PER_PAIR) && size_history > 1;
  const int hs = size_history;

  double **x = atom->x;
  double **v = atom->v;
  double **f = atom->f;
  const double *radius = atom->radius;
  const int *type = atom->type;
  const int nlocal = atom->nlocal;
  const int newton_pair = force->newton_pair;

  const int inum = list->inum;
  const int *ilist = list->ilist;
  const int *numneigh = list->numneigh;
  int **firstneigh = list->firstneigh;
  int **firsttouch = fix_history->firstflag;
  double **firsthistory = fix_history->firstvalue;

  int deep_overlap = 0;

  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    const double xtmp = x[i][0];
    const double ytmp = x[i][1];
    const double ztmp = x[i][2];
    const double radi = radius[i];
    const int itype = type[i];
    const Coeffs *crow = &table[itype * stride];
    int *touch = firsttouch[i];
    double *allhistory = firsthistory[i];
    const int *jlist = firstneigh[i];
    const int jnum = numneigh[i];

    for (int jj = 0; jj < jnum; jj++) {
      const int j = jlist[jj] & NEIGHMASK;
      const double delx = xtmp - x[j][0];
      const double dely = ytmp - x[j][1];
      const double delz = ztmp - x[j][2];
      const double rsq = delx * delx + dely * dely + delz * delz;
      const double radj = radius[j];
      const double radsum = radi + radj;
      double *history = &allhistory[hs * jj];

      // without adhesion only overlapping pairs interact; with it, pairs
      // within the adhesion range |delta_a| beyond contact too
      const Coeffs *cp = nullptr;
      double reach = radsum;
      if (ADH != NONE) {
        cp = &crow[type[j]];
        reach += cp->range;
      }
      if (rsq >= reach * reach) {
        // forget the contact when the pair separates; most neighbours are
        // already apart, so test before writing
        if (update_history && touch[jj]) {
          touch[jj] = 0;
          for (int k = 0; k < hs; k++) history[k] = 0.0;
        }
        continue;
      }
      if (ADH == NONE) cp = &crow[type[j]];

      // one division gives 1/r, a12 and 1/a12
      const double r = sqrt(rsq);
      const double rr = radi * radj;
      const double w = 1.0 / (r * radsum * rr);
      const double rinv = w * radsum * rr;
      const double a12 = 2.0 * rr * rr * r * w;
      const double inv_a12 = 0.5 * radsum * radsum * r * w;
      const double delta = radsum - r;
      double vn = 0.0;
      if (DAMP)
        vn = -((v[i][0] - v[j][0]) * delx + (v[i][1] - v[j][1]) * dely +
               (v[i][2] - v[j][2]) * delz) * rinv;
      History h;
      h.dmax = history[0];
      h.touched = has_touched ? history[1] : 0.0;

      const Result res = normal_force<UNLOAD, ADH, DAMP != 0, EVFLAG != 0>(*cp, delta, vn, a12, inv_a12, h);

      if (update_history) {
        touch[jj] = 1;
        history[0] = res.hist.dmax;
        if (has_touched) history[1] = res.hist.touched;
      }
      deep_overlap |= (2.0 * delta > (radi < radj ? radi : radj));

      const double fpair = res.f * rinv;
      const double fx = delx * fpair;
      const double fy = dely * fpair;
      const double fz = delz * fpair;
      f[i][0] += fx;
      f[i][1] += fy;
      f[i][2] += fz;
      if (newton_pair || j < nlocal) {
        f[j][0] -= fx;
        f[j][1] -= fy;
        f[j][2] -= fz;
      }
      if (EVFLAG) ev_tally_xyz(i, j, nlocal, newton_pair, res.energy, 0.0, fx, fy, fz, delx, dely, delz);
    }
  }

  if (deep_overlap && !overlap_warned) {
    overlap_warned = 1;
    error->warning(FLERR,
                   "pair gran/luding: an overlap exceeds half the smaller grain radius at step {}; "
                   "the contact model is not meant for such deformations (impact too fast or kp "
                   "too soft for these grains)",
                   update->ntimestep);
  }
}

/* ----------------------------------------------------------------------
   compile-time kernel selection: one instantiation per combination of the
   optional terms in use, so the loop has no branch for a term that is off
------------------------------------------------------------------------- */

template <int UNLOAD, int ADH, int DAMP> void PairGranLuding::select_kernel()
{
  kernel[0] = &PairGranLuding::eval<UNLOAD, ADH, DAMP, 0>;
  kernel[1] = &PairGranLuding::eval<UNLOAD, ADH, DAMP, 1>;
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
      unload_modes.push_back(coeffs(i, j).unloading);
      adh_modes.push_back(coeffs(i, j).adhesion);
    }
  const int u = common_mode(unload_modes);
  const int a = common_mode(adh_modes);
  const int d = any_damping;

#define LUDING_SELECT_ADH(U, D)                    \
  switch (a) {                                     \
    case NONE: select_kernel<U, NONE, D>(); break; \
    case REVERSIBLE: select_kernel<U, REVERSIBLE, D>(); break; \
    case JUMPIN: select_kernel<U, JUMPIN, D>(); break; \
    default: select_kernel<U, PER_PAIR, D>(); break; \
  }
#define LUDING_SELECT_UNLOAD(D)                    \
  switch (u) {                                     \
    case LINEAR: LUDING_SELECT_ADH(LINEAR, D) break; \
    case SQRT: LUDING_SELECT_ADH(SQRT, D) break;   \
    default: LUDING_SELECT_ADH(PER_PAIR, D) break; \
  }
  if (d) {
    LUDING_SELECT_UNLOAD(1)
  } else {
    LUDING_SELECT_UNLOAD(0)
  }
#undef LUDING_SELECT_UNLOAD
#undef LUDING_SELECT_ADH
}

/* ---------------------------------------------------------------------- */

void PairGranLuding::allocate()
{
  allocated = 1;
  const int n = atom->ntypes;

  memory->create(setflag, n + 1, n + 1, "pair:setflag");
  for (int i = 1; i <= n; i++)
    for (int j = i; j <= n; j++) setflag[i][j] = 0;
  memory->create(cutsq, n + 1, n + 1, "pair:cutsq");

  memory->create(k1, n + 1, n + 1, "pair:k1");
  memory->create(kp, n + 1, n + 1, "pair:kp");
  memory->create(kc, n + 1, n + 1, "pair:kc");
  memory->create(phi_f, n + 1, n + 1, "pair:phi_f");
  memory->create(gamma_n, n + 1, n + 1, "pair:gamma_n");
  memory->create(fa, n + 1, n + 1, "pair:fa");
  memory->create(kca, n + 1, n + 1, "pair:kca");
  memory->create(unloading, n + 1, n + 1, "pair:unloading");
  memory->create(adhesion, n + 1, n + 1, "pair:adhesion");

  onerad_dynamic = new double[n + 1];
  onerad_frozen = new double[n + 1];
  maxrad_dynamic = new double[n + 1];
  maxrad_frozen = new double[n + 1];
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
   pair_coeff I J k1 kp kc phi_f [damping g] [unloading linear|sqrt]
              [adhesion none|reversible fa kca|jumpin fa kca]
------------------------------------------------------------------------- */

namespace {
enum { V_K1, V_KP, V_KC, V_PHIF, V_GAMMA, V_FA, V_KCA, NVALUES };

double parse_number(Error *error, const char *name, const char *str)
{
  if (!utils::is_double(str))
    error->all(FLERR, "pair_coeff gran/luding: {} must be a number, got '{}'", name, str);
  const double value = std::strtod(str, nullptr);
  if (!std::isfinite(value))
    error->all(FLERR, "pair_coeff gran/luding: {} must be finite, got '{}'", name, str);
  return value;
}
}    // namespace

void PairGranLuding::parse_coeffs(int narg, char **arg, int &unload, int &adh, double *values)
{
  const char *usage = "pair_coeff I J k1 kp kc phi_f [damping gamma_n] [unloading linear|sqrt] "
                      "[adhesion none|reversible fa kca|jumpin fa kca]";
  if (narg < 6)
    error->all(FLERR, "pair_coeff gran/luding: expected the four numbers k1 kp kc phi_f after "
               "the two atom types, got {}; usage: {}", narg - 2, usage);

  values[V_K1] = parse_number(error, "k1", arg[2]);
  values[V_KP] = parse_number(error, "kp", arg[3]);
  values[V_KC] = parse_number(error, "kc", arg[4]);
  values[V_PHIF] = parse_number(error, "phi_f", arg[5]);
  values[V_GAMMA] = 0.0;
  values[V_FA] = 0.0;
  values[V_KCA] = 0.0;
  unload = LINEAR;
  adh = NONE;

  bool seen_damping = false, seen_unloading = false, seen_adhesion = false;
  int iarg = 6;
  while (iarg < narg) {
    const std::string key = arg[iarg];
    auto need = [&](int n, const char *what) {
      if (iarg + n >= narg)
        error->all(FLERR, "pair_coeff gran/luding: keyword '{}' needs {}; usage: {}", key, what,
                   usage);
    };
    auto once = [&](bool &seen) {
      if (seen) error->all(FLERR, "pair_coeff gran/luding: keyword '{}' given twice", key);
      seen = true;
    };
    if (key == "damping") {
      once(seen_damping);
      need(1, "one number, gamma_n");
      values[V_GAMMA] = parse_number(error, "damping gamma_n", arg[iarg + 1]);
      iarg += 2;
    } else if (key == "unloading") {
      once(seen_unloading);
      need(1, "a rule, linear or sqrt");
      const std::string rule = arg[iarg + 1];
      if (rule == "linear")
        unload = LINEAR;
      else if (rule == "sqrt")
        unload = SQRT;
      else
        error->all(FLERR, "pair_coeff gran/luding: unknown unloading rule '{}' (use linear or sqrt)",
                   rule);
      iarg += 2;
    } else if (key == "adhesion") {
      once(seen_adhesion);
      need(1, "a mode, none, reversible fa kca, or jumpin fa kca");
      const std::string mode = arg[iarg + 1];
      if (mode == "none") {
        adh = NONE;
        iarg += 2;
      } else if (mode == "reversible" || mode == "jumpin") {
        adh = (mode == "reversible") ? REVERSIBLE : JUMPIN;
        if (iarg + 3 >= narg)
          error->all(FLERR, "pair_coeff gran/luding: adhesion {} needs two numbers, fa and kca",
                     mode);
        values[V_FA] = parse_number(error, "adhesion fa", arg[iarg + 2]);
        values[V_KCA] = parse_number(error, "adhesion kca", arg[iarg + 3]);
        iarg += 4;
      } else {
        error->all(FLERR,
                   "pair_coeff gran/luding: unknown adhesion mode '{}' (use none, reversible fa "
                   "kca, or jumpin fa kca)",
                   mode);
      }
    } else if (key == "tangential") {
      error->all(FLERR, "pair_coeff gran/luding: keyword 'tangential' (friction) is not "
                 "implemented yet in this version");
    } else {
      error->all(FLERR, "pair_coeff gran/luding: unknown keyword '{}'; usage: {}", key, usage);
    }
  }

  // the rules of model.md sec. 2, stated with the offending value
  if (!(values[V_K1] > 0.0))
    error->all(FLERR, "pair_coeff gran/luding: k1 ({}) must be > 0", values[V_K1]);
  if (!(values[V_KP] >= values[V_K1]))
    error->all(FLERR, "pair_coeff gran/luding: kp ({}) must be >= k1 ({})", values[V_KP],
               values[V_K1]);
  if (!(values[V_KC] >= 0.0))
    error->all(FLERR, "pair_coeff gran/luding: kc ({}) must be >= 0", values[V_KC]);
  if (!(values[V_PHIF] > 0.0 && values[V_PHIF] <= 1.0))
    error->all(FLERR, "pair_coeff gran/luding: phi_f ({}) must be in (0, 1]", values[V_PHIF]);
  if (!(values[V_GAMMA] >= 0.0))
    error->all(FLERR, "pair_coeff gran/luding: damping gamma_n ({}) must be >= 0",
               values[V_GAMMA]);
  if (adh != NONE) {
    if (!(values[V_FA] >= 0.0))
      error->all(FLERR, "pair_coeff gran/luding: adhesion fa ({}) must be >= 0", values[V_FA]);
    if (!(values[V_KCA] > 0.0))
      error->all(FLERR, "pair_coeff gran/luding: adhesion kca ({}) must be > 0", values[V_KCA]);
  }
}

void PairGranLuding::coeff(int narg, char **arg)
{
  if (!allocated) allocate();

  int ilo, ihi, jlo, jhi;
  if (narg < 2)
    error->all(FLERR, "pair_coeff gran/luding: expected I J k1 kp kc phi_f [keywords]");
  utils::bounds(FLERR, arg[0], 1, atom->ntypes, ilo, ihi, error);
  utils::bounds(FLERR, arg[1], 1, atom->ntypes, jlo, jhi, error);

  int unload, adh;
  double values[NVALUES];
  parse_coeffs(narg, arg, unload, adh, values);

  int count = 0;
  for (int i = ilo; i <= ihi; i++) {
    for (int j = MAX(jlo, i); j <= jhi; j++) {
      k1[i][j] = values[V_K1];
      kp[i][j] = values[V_KP];
      kc[i][j] = values[V_KC];
      phi_f[i][j] = values[V_PHIF];
      gamma_n[i][j] = values[V_GAMMA];
      fa[i][j] = values[V_FA];
      kca[i][j] = values[V_KCA];
      unloading[i][j] = unload;
      adhesion[i][j] = adh;
      setflag[i][j] = 1;
      count++;
    }
  }
  if (count == 0) error->all(FLERR, "pair_coeff gran/luding: no type pair in {} {}", arg[0], arg[1]);
}

/* ----------------------------------------------------------------------
   mix unset I != J pairs (interfaces.md) and derive the kernel table
------------------------------------------------------------------------- */

void PairGranLuding::mix_and_derive()
{
  const int n = atom->ntypes;
  stride = n + 1;
  table.assign((size_t) stride * stride, Coeffs());
  any_adhesion = any_jumpin = any_damping = 0;

  for (int i = 1; i <= n; i++) {
    for (int j = i; j <= n; j++) {
      if (!setflag[i][j]) {
        if (unloading[i][i] != unloading[j][j])
          error->all(FLERR,
                     "pair gran/luding: types {} and {} use different unloading rules ({} and {}) "
                     "and cannot be mixed; set 'pair_coeff {} {} ...' explicitly",
                     i, j, unloading_name(unloading[i][i]), unloading_name(unloading[j][j]), i, j);
        if (adhesion[i][i] != adhesion[j][j])
          error->all(FLERR,
                     "pair gran/luding: types {} and {} use different adhesion modes ({} and {}) "
                     "and cannot be mixed; set 'pair_coeff {} {} ...' explicitly",
                     i, j, adhesion_name(adhesion[i][i]), adhesion_name(adhesion[j][j]), i, j);
        k1[i][j] = harmonic_mean(k1[i][i], k1[j][j]);
        kp[i][j] = harmonic_mean(kp[i][i], kp[j][j]);
        kc[i][j] = harmonic_mean(kc[i][i], kc[j][j]);
        kca[i][j] = harmonic_mean(kca[i][i], kca[j][j]);
        gamma_n[i][j] = harmonic_mean(gamma_n[i][i], gamma_n[j][j]);
        phi_f[i][j] = 0.5 * (phi_f[i][i] + phi_f[j][j]);
        fa[i][j] = sqrt(fa[i][i] * fa[j][j]);
        unloading[i][j] = unloading[i][i];
        adhesion[i][j] = adhesion[i][i];
      }
      // mirror so that extract() shows the values in use for both orders
      k1[j][i] = k1[i][j];
      kp[j][i] = kp[i][j];
      kc[j][i] = kc[i][j];
      kca[j][i] = kca[i][j];
      gamma_n[j][i] = gamma_n[i][j];
      phi_f[j][i] = phi_f[i][j];
      fa[j][i] = fa[i][j];
      unloading[j][i] = unloading[i][j];
      adhesion[j][i] = adhesion[i][j];

      Coeffs c;
      c.k1 = k1[i][j];
      c.kp = kp[i][j];
      c.kc = kc[i][j];
      c.phi_f = phi_f[i][j];
      c.gamma_n = gamma_n[i][j];
      c.fa = fa[i][j];
      c.kca = kca[i][j];
      c.unloading = unloading[i][j];
      c.adhesion = adhesion[i][j];
      derive(c);
      table[i * stride + j] = table[j * stride + i] = c;

      if (c.adhesion != NONE) any_adhesion = 1;
      if (c.adhesion == JUMPIN) any_jumpin = 1;
      if (c.gamma_n > 0.0) any_damping = 1;
    }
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

  mix_and_derive();

  // beyond-contact adhesion needs pairs up to a_i + a_j + |delta_a|: a
  // type-based list (a size list only holds pairs within a_i + a_j + skin)
  // whose history fix neigh/history keeps beyond contact
  beyond_contact = any_adhesion;
  int flags = NeighConst::REQ_HISTORY;
  if (!any_adhesion) flags |= NeighConst::REQ_SIZE;
  neighbor->add_request(this, flags);

  create_history_fix();
  choose_kernel();

  // largest radius per type, of grains present and announced by pour/deposit
  int freeze_group_bit = 0;
  for (auto *ifix : modify->get_fix_by_style("^freeze")) freeze_group_bit |= ifix->groupbit;

  const int n = atom->ntypes;
  for (int i = 1; i <= n; i++) {
    onerad_dynamic[i] = onerad_frozen[i] = 0.0;
    for (const char *inserter : {"^pour", "^deposit"}) {
      for (auto *ifix : modify->get_fix_by_style(inserter)) {
        int itype = i;
        auto *maxrad = (double *) ifix->extract("radius", itype);
        if (maxrad && *maxrad > onerad_dynamic[i]) onerad_dynamic[i] = *maxrad;
      }
    }
  }
  const double *radius = atom->radius;
  const int *mask = atom->mask;
  const int *type = atom->type;
  for (int i = 0; i < atom->nlocal; i++) {
    double &slot = (mask[i] & freeze_group_bit) ? onerad_frozen[type[i]] : onerad_dynamic[type[i]];
    slot = MAX(slot, radius[i]);
  }
  MPI_Allreduce(&onerad_dynamic[1], &maxrad_dynamic[1], n, MPI_DOUBLE, MPI_MAX, world);
  MPI_Allreduce(&onerad_frozen[1], &maxrad_frozen[1], n, MPI_DOUBLE, MPI_MAX, world);

  check_timestep();
  overlap_warned = 0;
}

/* ----------------------------------------------------------------------
   fix NEIGH_HISTORY with 1 value per contact (dmax), 2 with jump-in
   adhesion (dmax, touched); its ID is stable so restarts find it
------------------------------------------------------------------------- */

void PairGranLuding::create_history_fix()
{
  int needed = 1 + any_jumpin;
  if (history_size_restart > 0) {
    if (needed > history_size_restart)
      error->all(FLERR,
                 "pair gran/luding: the restart file keeps {} history value per contact, but "
                 "jump-in adhesion needs 2; start jump-in runs from a data file instead",
                 history_size_restart);
    needed = history_size_restart;    // the stored layout decides
  }

  const std::string id = history_fix_id(instance_me);
  const std::string cmd = fmt::format("{} all NEIGH_HISTORY {}", id, needed);
  if (fix_history == nullptr) {
    modify->replace_fix(dummy_fix_id(instance_me), cmd, 1);
    size_history = needed;
  } else if (needed > size_history) {
    // pair_coeff switched jump-in on between runs: the layout must grow
    modify->replace_fix(id, cmd, 1);
    size_history = needed;
    if (comm->me == 0)
      error->warning(FLERR, "pair gran/luding: jump-in adhesion was switched on between runs; "
                     "contact history was reset");
  }

  Fix *fix = modify->get_fix_by_id(id);
  if (!fix || strcmp(fix->style, "NEIGH_HISTORY") != 0)
    error->all(FLERR, "pair gran/luding: could not find its history fix {}", id);
  fix_history = static_cast<FixNeighHistory *>(fix);
  fix_history->pair = this;
  fix_dummy = nullptr;
}

/* ----------------------------------------------------------------------
   warn (once per run, rank 0) when dt is unsafe for the stiffest branch:
   t_c(kp) = pi sqrt(mr / kp) for the lightest grains, or the damping time
   pi mr / gamma_n if shorter (over-critical damping)
------------------------------------------------------------------------- */

void PairGranLuding::check_timestep()
{
  const int n = atom->ntypes;
  std::vector<double> local(n + 1, std::numeric_limits<double>::max()), lightest(n + 1);
  for (int i = 0; i < atom->nlocal; i++)
    local[atom->type[i]] = MIN(local[atom->type[i]], atom->rmass[i]);
  MPI_Allreduce(local.data(), lightest.data(), n + 1, MPI_DOUBLE, MPI_MIN, world);

  double tmin = std::numeric_limits<double>::max();
  for (int i = 1; i <= n; i++) {
    for (int j = i; j <= n; j++) {
      const double mi = lightest[i], mj = lightest[j];
      if (mi == std::numeric_limits<double>::max() || mj == std::numeric_limits<double>::max())
        continue;
      const Coeffs &c = coeffs(i, j);
      const double mr = mi * mj / (mi + mj);
      double t = MY_PI * sqrt(mr / c.kp);
      if (c.gamma_n > 0.0) t = MIN(t, MY_PI * mr / c.gamma_n);
      tmin = MIN(tmin, t);
    }
  }
  if (tmin == std::numeric_limits<double>::max()) return;
  if (comm->me == 0 && update->dt > UNSAFE_DT_FRACTION * tmin)
    error->warning(FLERR,
                   "pair gran/luding: timestep {:.6g} exceeds 1/20 of the shortest contact time "
                   "{:.6g} (kp branch, lightest grains, damping included); recommended "
                   "timestep <= {:.6g}",
                   update->dt, tmin, RECOMMENDED_DT_FRACTION * tmin);
}

/* ---------------------------------------------------------------------- */

double PairGranLuding::init_one(int i, int j)
{
  // cutoff = sum of the largest radii of the two types, for dynamic/dynamic
  // and dynamic/frozen pairs (not frozen/frozen), plus the adhesion range
  double cutoff = maxrad_dynamic[i] + maxrad_dynamic[j];
  cutoff = MAX(cutoff, maxrad_frozen[i] + maxrad_dynamic[j]);
  cutoff = MAX(cutoff, maxrad_dynamic[i] + maxrad_frozen[j]);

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
   one pair, for compute pair/local: energy returned, fforce = f / r,
   svector = delta, dmax, k2, branch (history is read, never written)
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
  const double reach = radsum + c.range;
  if (rsq >= reach * reach) return 0.0;

  const double r = sqrt(rsq);
  const double delta = radsum - r;
  double **x = atom->x;
  double **v = atom->v;
  const double delx = x[i][0] - x[j][0];
  const double dely = x[i][1] - x[j][1];
  const double delz = x[i][2] - x[j][2];
  const double vn =
      -((v[i][0] - v[j][0]) * delx + (v[i][1] - v[j][1]) * dely + (v[i][2] - v[j][2]) * delz) / r;

  // the pair's history sits with i (j in i's list) or with j
  History h;
  h.dmax = h.touched = 0.0;
  int owner = i, jj = history_index(i, j);
  if (jj < 0 && j < atom->nlocal) {
    owner = j;
    jj = history_index(j, i);
  }
  if (jj >= 0) {
    const double *history = &fix_history->firstvalue[owner][size_history * jj];
    h.dmax = history[0];
    if (size_history > 1) h.touched = history[1];
  }

  const Result res =
      normal_force<PER_PAIR, PER_PAIR, true, true>(c, delta, vn, 2.0 * radi * radj / radsum,
                                                   0.5 * radsum / (radi * radj), h);
  fforce = res.f / r;
  svector[0] = delta;
  svector[1] = res.hist.dmax;
  svector[2] = res.k2;
  svector[3] = res.branch;
  return res.energy;
}

/* ----------------------------------------------------------------------
   fix neigh/history hands a pair's history to the partner atom: the
   history overlap is symmetric, so it is copied, not negated
------------------------------------------------------------------------- */

void PairGranLuding::transfer_history(double *source, double *target, int, int)
{
  for (int k = 0; k < size_history; k++) target[k] = source[k];
}

/* ----------------------------------------------------------------------
   restart: the layout of the history and every set type pair
------------------------------------------------------------------------- */

void PairGranLuding::write_restart(FILE *fp)
{
  fwrite(&size_history, sizeof(int), 1, fp);
  for (int i = 1; i <= atom->ntypes; i++) {
    for (int j = i; j <= atom->ntypes; j++) {
      fwrite(&setflag[i][j], sizeof(int), 1, fp);
      if (setflag[i][j]) {
        const double values[NVALUES] = {k1[i][j], kp[i][j], kc[i][j], phi_f[i][j],
                                        gamma_n[i][j], fa[i][j], kca[i][j]};
        const int modes[2] = {unloading[i][j], adhesion[i][j]};
        fwrite(values, sizeof(double), NVALUES, fp);
        fwrite(modes, sizeof(int), 2, fp);
      }
    }
  }
}

void PairGranLuding::read_restart(FILE *fp)
{
  allocate();
  const int me = comm->me;
  if (me == 0) utils::sfread(FLERR, &history_size_restart, sizeof(int), 1, fp, nullptr, error);
  MPI_Bcast(&history_size_restart, 1, MPI_INT, 0, world);

  for (int i = 1; i <= atom->ntypes; i++) {
    for (int j = i; j <= atom->ntypes; j++) {
      if (me == 0) utils::sfread(FLERR, &setflag[i][j], sizeof(int), 1, fp, nullptr, error);
      MPI_Bcast(&setflag[i][j], 1, MPI_INT, 0, world);
      if (setflag[i][j]) {
        double values[NVALUES];
        int modes[2];
        if (me == 0) {
          utils::sfread(FLERR, values, sizeof(double), NVALUES, fp, nullptr, error);
          utils::sfread(FLERR, modes, sizeof(int), 2, fp, nullptr, error);
        }
        MPI_Bcast(values, NVALUES, MPI_DOUBLE, 0, world);
        MPI_Bcast(modes, 2, MPI_INT, 0, world);
        k1[i][j] = values[V_K1];
        kp[i][j] = values[V_KP];
        kc[i][j] = values[V_KC];
        phi_f[i][j] = values[V_PHIF];
        gamma_n[i][j] = values[V_GAMMA];
        fa[i][j] = values[V_FA];
        kca[i][j] = values[V_KCA];
        unloading[i][j] = modes[0];
        adhesion[i][j] = modes[1];
      }
    }
  }
}

/* ----------------------------------------------------------------------
   data files: the same words a user would type after "pair_coeff I J"
------------------------------------------------------------------------- */

std::string PairGranLuding::coeff_string(int i, int j) const
{
  std::string s = fmt::format("{:.17g} {:.17g} {:.17g} {:.17g}", k1[i][j], kp[i][j], kc[i][j],
                              phi_f[i][j]);
  if (gamma_n[i][j] > 0.0) s += fmt::format(" damping {:.17g}", gamma_n[i][j]);
  if (unloading[i][j] == SQRT) s += " unloading sqrt";
  if (adhesion[i][j] != NONE)
    s += fmt::format(" adhesion {} {:.17g} {:.17g}", adhesion_name(adhesion[i][j]), fa[i][j],
                     kca[i][j]);
  return s;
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

/* ---------------------------------------------------------------------- */

void *PairGranLuding::extract(const char *name, int &dim)
{
  dim = 2;
  if (strcmp(name, "k1") == 0) return (void *) k1;
  if (strcmp(name, "kp") == 0) return (void *) kp;
  if (strcmp(name, "kc") == 0) return (void *) kc;
  if (strcmp(name, "phi_f") == 0) return (void *) phi_f;
  if (strcmp(name, "gamma_n") == 0 || strcmp(name, "damping") == 0) return (void *) gamma_n;
  if (strcmp(name, "fa") == 0) return (void *) fa;
  if (strcmp(name, "kca") == 0) return (void *) kca;
  return nullptr;
}

double PairGranLuding::memory_usage()
{
  return Pair::memory_usage() + (double) table.size() * sizeof(Coeffs);
}
