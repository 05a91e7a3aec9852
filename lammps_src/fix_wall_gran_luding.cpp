/* ----------------------------------------------------------------------
   mesocontact: fix wall/gran/luding

   fix ID group wall/gran/luding <coefficient words> WALLSTYLE args [keywords]
     coefficient words: as after "pair_coeff I J" (luding_coeffs.h)
     WALLSTYLE: xplane|yplane|zplane lo hi  (each a number, NULL or v_name)
                zcylinder R                 (grains inside, axis along z)
                region ID                   (any region, moving or not)
     keywords:  wiggle dim A T | shear dim v | contacts

   Path of a force: the constructor reads the words with
   Luding::parse_coeffs(); init() picks the compiled kernel; post_force()
   sets the wall's position and velocity for the step and runs apply<>(),
   which finds each grain's distance to the wall and calls touch<>(), which
   calls Luding::normal_force() and Luding::tangential_force() (the law,
   luding_contact.h) with the wall as a grain of infinite mass
   (docs/model.md sec. 11).
------------------------------------------------------------------------- */

#include "fix_wall_gran_luding.h"

#include "luding_coeffs.h"
#include "luding_dispatch.h"
#include "luding_warnings.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "input.h"
#include "memory.h"
#include "modify.h"
#include "neighbor.h"
#include "region.h"
#include "update.h"
#include "utils.h"
#include "variable.h"

#include <cmath>
#include <cstring>
#include <limits>
#include <mpi.h>

using namespace LAMMPS_NS;
using namespace FixConst;
using namespace Luding;

namespace {
const double MY_PI = 3.14159265358979323846;
const char *const COMMAND = "fix wall/gran/luding";
const char *const USAGE =
    "fix ID group wall/gran/luding k1 kp kc phi_f [keywords of pair_coeff] "
    "xplane|yplane|zplane lo hi | zcylinder R | region ID [wiggle dim A T] [shear dim v] "
    "[contacts]";
const int NCONTACT_COLS = 5;    // delta dmax k2 branch fn

bool is_wall_style(const char *word)
{
  return strcmp(word, "xplane") == 0 || strcmp(word, "yplane") == 0 ||
      strcmp(word, "zplane") == 0 || strcmp(word, "zcylinder") == 0 ||
      strcmp(word, "region") == 0;
}

// the keywords and mode words of the coefficient list (luding_coeffs.h)
bool is_coeff_word(const char *word)
{
  for (const char *w : {"damping", "unloading", "linear", "sqrt", "adhesion", "none",
                        "reversible", "jumpin", "tangential", "rolling", "twisting"})
    if (strcmp(word, w) == 0) return true;
  return false;
}

int parse_dim(Error *error, const char *keyword, const char *word)
{
  if (strcmp(word, "x") == 0) return 0;
  if (strcmp(word, "y") == 0) return 1;
  if (strcmp(word, "z") == 0) return 2;
  error->all(FLERR, "{}: {} direction must be x, y or z, got '{}'", COMMAND, keyword, word);
  return -1;
}

double parse_finite(Error *error, const char *name, const char *word)
{
  if (!utils::is_double(word))
    error->all(FLERR, "{}: {} must be a number, got '{}'", COMMAND, name, word);
  const double value = std::strtod(word, nullptr);
  if (!std::isfinite(value))
    error->all(FLERR, "{}: {} must be finite, got '{}'", COMMAND, name, word);
  return value;
}

inline Vec3 row(const double *a) { return {a[0], a[1], a[2]}; }
const Vec3 ZERO = {0.0, 0.0, 0.0};
inline double *flat(double **a) { return a ? a[0] : nullptr; }
}    // namespace

/* ---------------------------------------------------------------------- */

FixWallGranLuding::FixWallGranLuding(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), wallstyle(-1), cylradius(0.0), region(nullptr), wiggle(0), shear(0),
    axis(-1), amplitude(0.0), period(0.0), angular(0.0), vshear(0.0), hsize(1),
    touched_slot(-1), xi_slot(-1), roll_slot(-1), twist_slot(-1), nslots(0), slot_size(0), history(nullptr), contacts_flag(0),
    tally_reduced(0), deep_seen(0), kernel(nullptr), overlap_warned(0),
    restart_layout_mismatch(0), region_motion_reset(0)
{
  if (!atom->radius_flag || !atom->rmass_flag)
    error->all(FLERR, "{} requires per-atom radius and rmass (use atom_style sphere)", COMMAND);

  // the coefficient words run up to the wall style
  int iwall = 3;
  while (iwall < narg && !is_wall_style(arg[iwall])) iwall++;
  if (iwall == narg) {
    // name the first word that is neither a number nor a coefficient keyword
    std::string unknown;
    for (int k = 7; k < narg && unknown.empty(); k++)
      if (!utils::is_double(arg[k]) && !is_coeff_word(arg[k])) unknown = arg[k];
    if (!unknown.empty())
      error->all(FLERR, "{}: unknown wall style '{}' (use xplane, yplane, zplane, zcylinder or "
                 "region); usage: {}", COMMAND, unknown, USAGE);
    error->all(FLERR, "{}: no wall style (xplane, yplane, zplane, zcylinder or region) after "
               "the coefficients; usage: {}", COMMAND, USAGE);
  }
  coeffs = parse_coeffs(error, COMMAND, "before the wall style", iwall - 3, &arg[3]);
  derive(coeffs);
  if (coeffs.tangential && (!atom->omega_flag || !atom->torque_flag))
    error->all(FLERR, "{}: tangential friction requires per-atom omega and torque (use "
               "atom_style sphere)", COMMAND);

  // the wall
  bound[0] = bound[1] = Bound{ABSENT, 0.0, std::string(), -1};
  const std::string style = arg[iwall];
  int iarg = iwall + 1;
  if (style == "xplane" || style == "yplane" || style == "zplane") {
    wallstyle = style[0] - 'x';
    if (iarg + 2 > narg)
      error->all(FLERR, "{}: {} needs two positions, lo and hi (a number, NULL or v_name)",
                 COMMAND, style);
    for (int side = 0; side < 2; side++) {
      const std::string word = arg[iarg + side];
      const std::string name = style + (side ? " hi" : " lo");
      Bound &b = bound[side];
      if (word == "NULL") {
        b.kind = ABSENT;
      } else if (utils::strmatch(word, "^v_")) {
        b.kind = VARIABLE;
        b.var = word.substr(2);
      } else {
        if (!utils::is_double(word.c_str()))
          error->all(FLERR, "{}: {} must be a number, NULL or v_name, got '{}'", COMMAND, name,
                     word);
        b.kind = CONSTANT;
        b.value = parse_finite(error, name.c_str(), word.c_str());
      }
    }
    if (bound[0].kind == ABSENT && bound[1].kind == ABSENT)
      error->all(FLERR, "{}: {} lo and hi are both NULL: no wall", COMMAND, style);
    if (bound[0].kind == CONSTANT && bound[1].kind == CONSTANT &&
        !(bound[0].value < bound[1].value))
      error->all(FLERR, "{}: {} lo ({}) must be < hi ({})", COMMAND, style, bound[0].value,
                 bound[1].value);
    if (domain->periodicity[wallstyle])
      error->all(FLERR, "{}: cannot put a {} wall in the periodic dimension {}", COMMAND, style,
                 "xyz"[wallstyle]);
    nslots = 2;
    iarg += 2;
  } else if (style == "zcylinder") {
    wallstyle = ZCYLINDER;
    if (iarg + 1 > narg) error->all(FLERR, "{}: zcylinder needs its radius", COMMAND);
    cylradius = parse_finite(error, "zcylinder radius", arg[iarg]);
    if (!(cylradius > 0.0))
      error->all(FLERR, "{}: zcylinder radius ({}) must be > 0", COMMAND, cylradius);
    if (domain->xperiodic || domain->yperiodic)
      error->all(FLERR, "{}: cannot put a zcylinder wall in a box periodic in x or y", COMMAND);
    nslots = 1;
    iarg += 1;
  } else {
    wallstyle = REGION;
    if (iarg + 1 > narg) error->all(FLERR, "{}: region needs a region ID", COMMAND);
    region_id = arg[iarg];
    region = domain->get_region_by_id(region_id);
    if (!region) error->all(FLERR, "{}: region '{}' does not exist", COMMAND, region_id);
    nslots = region->cmax;    // a grain wedged between faces touches more than tmax
    iarg += 1;
  }

  while (iarg < narg) {
    const std::string key = arg[iarg];
    if (key == "wiggle") {
      if (iarg + 4 > narg)
        error->all(FLERR, "{}: wiggle needs dim amplitude period; usage: {}", COMMAND, USAGE);
      axis = parse_dim(error, "wiggle", arg[iarg + 1]);
      amplitude = parse_finite(error, "wiggle amplitude", arg[iarg + 2]);
      period = parse_finite(error, "wiggle period", arg[iarg + 3]);
      if (!(period > 0.0))
        error->all(FLERR, "{}: wiggle period ({}) must be > 0", COMMAND, period);
      wiggle = 1;
      iarg += 4;
    } else if (key == "shear") {
      if (iarg + 3 > narg)
        error->all(FLERR, "{}: shear needs dim vshear; usage: {}", COMMAND, USAGE);
      axis = parse_dim(error, "shear", arg[iarg + 1]);
      vshear = parse_finite(error, "shear velocity", arg[iarg + 2]);
      shear = 1;
      iarg += 3;
    } else if (key == "contacts") {
      contacts_flag = 1;
      iarg += 1;
    } else {
      error->all(FLERR, "{}: unknown keyword '{}'; usage: {}", COMMAND, key, USAGE);
    }
  }
  if (wiggle && shear) error->all(FLERR, "{}: use wiggle or shear, not both", COMMAND);
  if ((wiggle || shear) && wallstyle == REGION)
    error->all(FLERR, "{}: a region wall moves with the region (region ... move/rotate), not "
               "with wiggle or shear", COMMAND);
  if (wiggle && wallstyle == ZCYLINDER && axis != 2)
    error->all(FLERR, "{}: a zcylinder wall can only wiggle along z", COMMAND);
  if (shear && wallstyle <= ZPLANE && axis == wallstyle)
    error->all(FLERR, "{}: shear moves a plane wall within its plane; {} is its normal",
               COMMAND, "xyz"[axis]);
  if (wiggle) angular = 2.0 * MY_PI / period;

  // history per grain and wall surface: dmax [touched] [xi 3]
  if (coeffs.adhesion == JUMPIN) touched_slot = hsize++;
  if (coeffs.tangential) {
    xi_slot = hsize;
    hsize += 3;
  }
  if (coeffs.rolling) {
    roll_slot = hsize;
    hsize += 3;
  }
  if (coeffs.twisting) twist_slot = hsize++;
  slot_size = hsize + (wallstyle == REGION ? 1 : 0);    // region slots lead with a surface ID
  slot_of_contact.assign(nslots, -1);

  create_attribute = 1;
  restart_peratom = 1;
  restart_global = 1;
  scalar_flag = 1;
  extscalar = 1;
  global_freq = 1;
  vector_flag = 1;
  size_vector = (wallstyle <= ZPLANE) ? 7 : 4;
  extvector = 1;
  energy_global_flag = 1;
  virial_global_flag = virial_peratom_flag = 1;
  dynamic_group_allow = 1;
  maxexchange = nslots * slot_size;
  if (contacts_flag) {
    peratom_flag = 1;
    size_peratom_cols = NCONTACT_COLS;
    peratom_freq = 1;
  }
  for (double &t : tally) t = 0.0;
  st = Step();    // nothing measured until the first force evaluation
  dt_warned = inserting = timestep_pending = 0;

  FixWallGranLuding::grow_arrays(atom->nmax);
  atom->add_callback(Atom::GROW);
  atom->add_callback(Atom::RESTART);
  for (int i = 0; i < atom->nlocal; i++) FixWallGranLuding::set_arrays(i);

  time_origin = update->ntimestep;
}

/* ---------------------------------------------------------------------- */

FixWallGranLuding::~FixWallGranLuding()
{
  if (copymode) return;
  atom->delete_callback(id, Atom::GROW);
  atom->delete_callback(id, Atom::RESTART);
  memory->destroy(history);
  memory->destroy(array_atom);
}

int FixWallGranLuding::setmask()
{
  return POST_FORCE;
}

/* ---------------------------------------------------------------------- */

void FixWallGranLuding::init()
{
  for (Bound &b : bound) {
    if (b.kind != VARIABLE) continue;
    b.ivar = input->variable->find(b.var.c_str());
    if (b.ivar < 0) error->all(FLERR, "{}: variable '{}' does not exist", COMMAND, b.var);
    if (!input->variable->equalstyle(b.ivar))
      error->all(FLERR, "{}: variable '{}' must be equal-style", COMMAND, b.var);
  }
  if (wallstyle == REGION) {
    region = domain->get_region_by_id(region_id);
    if (!region) error->all(FLERR, "{}: region '{}' does not exist", COMMAND, region_id);
    if (region->cmax != nslots)
      error->all(FLERR, "{}: region '{}' was redefined with a different number of surfaces; "
                 "define the fix anew", COMMAND, region_id);
    if (region_motion_reset) {
      if (comm->me == 0)
        error->warning(FLERR, "{}: the motion of region '{}' does not match the restart file; "
                       "its velocity is reset", COMMAND, region_id);
      region->reset_vel();
      region_motion_reset = 0;
    }
  }
  // the grains that unpacked a mismatched history may sit on any rank
  int mismatch = 0;
  MPI_Allreduce(&restart_layout_mismatch, &mismatch, 1, MPI_INT, MPI_MAX, world);
  restart_layout_mismatch = 0;
  if (mismatch && comm->me == 0)
    error->warning(FLERR, "{}: the restart file keeps another wall history than this fix "
                   "needs (another wall style or region, or jump-in, friction, rolling or "
                   "twisting switched); wall contact history was reset", COMMAND);
  if (utils::strmatch(update->integrate_style, "^respa"))
    error->all(FLERR, "{} does not support run_style respa (use run_style verlet)", COMMAND);

  if (wallstyle == ZCYLINDER) {
    double big = 0.0, any;
    for (int i = 0; i < atom->nlocal; i++)
      if (atom->mask[i] & groupbit) big = MAX(big, atom->radius[i]);
    MPI_Allreduce(&big, &any, 1, MPI_DOUBLE, MPI_MAX, world);
    if (any >= cylradius)
      error->all(FLERR, "{}: zcylinder radius ({}) must exceed the largest grain radius ({})",
                 COMMAND, cylradius, any);
  }

  choose_kernel();
  overlap_warned = dt_warned = 0;
  inserting = !modify->get_fix_by_style("^pour").empty() ||
      !modify->get_fix_by_style("^deposit").empty();
  // at the start of a run, not in the system init of write_restart or write_data
  timestep_pending = 0;
  if (update->whichflag != 0) check_timestep();
}

void FixWallGranLuding::setup(int vflag)
{
  post_force(vflag);
}

/* ----------------------------------------------------------------------
   warn (rank 0) when dt is unsafe for a wall contact: the shortest contact
   time of luding_coeffs.h with mr = m_i of the lightest grain in the group
------------------------------------------------------------------------- */

void FixWallGranLuding::check_timestep()
{
  // grains held by fix freeze never move against the wall
  int frozen = 0;
  for (auto *ifix : modify->get_fix_by_style("^freeze")) frozen |= ifix->groupbit;
  const double none = std::numeric_limits<double>::max();
  double local = none, lightest;
  for (int i = 0; i < atom->nlocal; i++)
    if ((atom->mask[i] & groupbit) && !(atom->mask[i] & frozen))
      local = MIN(local, atom->rmass[i]);
  MPI_Allreduce(&local, &lightest, 1, MPI_DOUBLE, MPI_MIN, world);
  // no grains yet (fix pour, fix deposit): check when they arrive
  timestep_pending = (lightest == none) && inserting;
  if (lightest == none || dt_warned) return;
  dt_warned = warn_unsafe_timestep(error, comm->me, COMMAND,
                                   "wall contacts: stiffest branch, lightest grain, mr = m_i",
                                   update->dt, shortest_contact_time(coeffs, lightest));
}

// overlaps are flagged where they happen and reported once, from rank 0, at
// the next reneighbouring or the end of the run (one reduction, not one a step)
void FixWallGranLuding::warn_deep_overlap()
{
  report_deep_overlap(error, world, comm->me,
                      std::string(COMMAND) + ": a wall overlap exceeds half the grain radius",
                      (long) update->ntimestep, deep_seen, overlap_warned);
  if (timestep_pending) check_timestep();    // collective, like the reduction above
}

void FixWallGranLuding::post_run()
{
  warn_deep_overlap();
}

/* ----------------------------------------------------------------------
   the wall's position and velocity this step
------------------------------------------------------------------------- */

// a plane side's position at a step; a variable is evaluated at that step
double FixWallGranLuding::bound_position(const Bound &b, bigint step)
{
  if (b.kind != VARIABLE) return b.value;
  const bigint now = update->ntimestep;
  update->ntimestep = step;
  modify->clearstep_compute();
  const double value = input->variable->compute_equal(b.ivar);
  update->ntimestep = now;
  modify->addstep_compute(now + 1);
  return value;
}

void FixWallGranLuding::set_wall_motion()
{
  for (auto &v : side_vel) v[0] = v[1] = v[2] = 0.0;
  const double dt = update->dt;

  if (wallstyle <= ZPLANE) {
    const bigint now = update->ntimestep;
    for (int side = 0; side < 2; side++) {
      const Bound &b = bound[side];
      if (b.kind == ABSENT) continue;
      wall_pos[side] = bound_position(b, now);
      // a variable's rate: its change over the last step, (x(t) - x(t - dt)) / dt,
      // the mean wall speed over the step in which the grains moved
      if (b.kind == VARIABLE)
        side_vel[side][wallstyle] = (wall_pos[side] - bound_position(b, now - 1)) / dt;
    }
    if (bound[0].kind != ABSENT && bound[1].kind != ABSENT && !(wall_pos[0] < wall_pos[1]))
      error->all(FLERR, "{}: {}plane lo ({}) must be < hi ({}) (step {})", COMMAND,
                 "xyz"[wallstyle], wall_pos[0], wall_pos[1], update->ntimestep);
  }
  if (wiggle) {
    const double phase = angular * (double) (update->ntimestep - time_origin) * dt;
    if (axis == wallstyle)
      for (int side = 0; side < 2; side++) wall_pos[side] += amplitude * (1.0 - cos(phase));
    for (auto &v : side_vel) v[axis] += amplitude * angular * sin(phase);
  } else if (shear && !(wallstyle == ZCYLINDER && axis != 2)) {
    for (auto &v : side_vel) v[axis] += vshear;
  }
  if (wallstyle == REGION) {
    region->prematch();
    if (region->dynamic_check()) {
      if (update->setupflag) set_region_velocity_at_setup();
      else region->set_velocity();
    }
  }
}

/* ----------------------------------------------------------------------
   A region's velocity is its motion over the last step, which LAMMPS's
   Region::set_velocity() finds from the position it stored at the previous
   call.  At the setup of a run that position is already the current one
   (or, at step 0, absent), so the region would stand still for the setup's
   force evaluation, unlike a v_name plane.  Give it the motion over the
   last step here as well: store the region's position at the previous step
   as its "previous" one, then let set_velocity() do the rest.
------------------------------------------------------------------------- */

void FixWallGranLuding::set_region_velocity_at_setup()
{
  const bigint now = update->ntimestep;
  // (set_velocity() does nothing twice at one step: vel_timestep must differ)
  update->ntimestep = now - 1;
  region->prematch();
  region->vel_timestep = now;
  region->set_velocity();    // stores the position (and shape) at the previous step
  update->ntimestep = now;
  region->prematch();
  region->vel_timestep = -1;
  // set_velocity() reports no motion at step 0: let it count from step 1
  update->ntimestep = (now > 0) ? now : 1;
  region->set_velocity();
  update->ntimestep = now;
  region->vel_timestep = now;
}

/* ---------------------------------------------------------------------- */

void FixWallGranLuding::post_force(int vflag)
{
  v_init(vflag);
  st.update_history = (update->setupflag == 0);    // never written in setup
  st.dt = update->dt;
  st.v = flat(atom->v);
  st.omega = flat(atom->omega);
  st.radius = atom->radius;
  st.f = flat(atom->f);
  st.torque = flat(atom->torque);
  st.evflag = evflag;
  st.deep_overlap = 0;
  st.energy = 0.0;
  for (auto &fw : st.force) fw[0] = fw[1] = fw[2] = 0.0;
  st.ncontact = 0;
  tally_reduced = 0;
  if (contacts_flag)
    for (int i = 0; i < atom->nlocal; i++)
      for (int k = 0; k < NCONTACT_COLS; k++) array_atom[i][k] = 0.0;

  set_wall_motion();
  (this->*kernel)();

  deep_seen |= st.deep_overlap;
  if (neighbor->ago == 0) warn_deep_overlap();
}

/* ----------------------------------------------------------------------
   the loop over grains: distance to the wall and the outward normal, then
   touch<>() for each wall surface within reach
------------------------------------------------------------------------- */

template <int UNLOAD, int ADH, int DAMP, int TANG> void FixWallGranLuding::apply()
{
  double **x = atom->x;
  const int *mask = atom->mask;
  const double *radius = atom->radius;
  const int nlocal = atom->nlocal;
  const double range = (ADH != NONE) ? coeffs.range : 0.0;

  // most grains are away from the wall: the loop only sorts them out, with
  // what it reads held in locals (touch() writes through pointers the
  // compiler cannot tell from these members)
  const bool update = st.update_history;
  const int touched = touched_slot;
  auto forget = [&](double *hist) {
    // test before writing: most slots are already clear
    if (update && (hist[0] != 0.0 || (touched > 0 && hist[touched] != 0.0))) clear_slot(hist);
  };

  const int group = groupbit;
  if (wallstyle <= ZPLANE) {
    const int dim = wallstyle, ss = slot_size;
    const bool lo = bound[0].kind != ABSENT, hi = bound[1].kind != ABSENT;
    // a side that is absent is never within reach
    const double pos_lo = lo ? wall_pos[0] : -INFINITY, pos_hi = hi ? wall_pos[1] : INFINITY;
    const Vec3 n_lo = {dim == 0 ? 1.0 : 0.0, dim == 1 ? 1.0 : 0.0, dim == 2 ? 1.0 : 0.0};
    const Vec3 n_hi = -1.0 * n_lo;    // the normals point into the box
    const Vec3 v_lo = row(side_vel[0]), v_hi = row(side_vel[1]);
    const double *xs = flat(x) + dim;
    for (int i = 0; i < nlocal; i++) {
      if (!(mask[i] & group)) continue;
      const double xi = xs[3 * i];
      const double reach = radius[i] + range;
      double *slots = history[i];
      const double dist_lo = xi - pos_lo, dist_hi = pos_hi - xi;
      if (dist_lo < reach)
        touch<UNLOAD, ADH, DAMP, TANG>(i, 0, slots, dist_lo, n_lo, INFINITY, v_lo, ZERO);
      else if (lo)
        forget(slots);
      if (dist_hi < reach)
        touch<UNLOAD, ADH, DAMP, TANG>(i, 1, slots + ss, dist_hi, n_hi, INFINITY, v_hi, ZERO);
      else if (hi)
        forget(slots + ss);
    }
  } else if (wallstyle == ZCYLINDER) {
    const bool rotating = shear && axis != 2;
    // its angular velocity, for rolling and twisting resistance (clockwise
    // seen from +z for vshear > 0)
    const Vec3 wcyl = {0.0, 0.0, rotating ? -vshear / cylradius : 0.0};
    for (int i = 0; i < nlocal; i++) {
      if (!(mask[i] & group)) continue;
      double *hist = history[i];
      const double rxy = sqrt(x[i][0] * x[i][0] + x[i][1] * x[i][1]);
      const double dist = cylradius - rxy;
      if (dist >= radius[i] + range || rxy == 0.0) {
        forget(hist);
        continue;
      }
      const Vec3 n = {-x[i][0] / rxy, -x[i][1] / rxy, 0.0};
      Vec3 vwall = row(side_vel[0]);
      // shear x|y: the cylinder turns about z with surface speed vshear
      if (rotating) vwall = vwall + vshear * Vec3{x[i][1] / rxy, -x[i][0] / rxy, 0.0};
      // seen from inside, the surface is concave: R_w = -R
      touch<UNLOAD, ADH, DAMP, TANG>(i, 0, hist, dist, n, -cylradius, vwall, wcyl);
    }
  } else {
    for (int i = 0; i < nlocal; i++) {
      if (!(mask[i] & groupbit)) continue;
      region_contacts<UNLOAD, ADH, DAMP, TANG>(i, radius[i] + range);
    }
  }
}

/* ----------------------------------------------------------------------
   a region reports each surface within reach with a stable ID; the grain
   keeps one history slot per surface it touches
------------------------------------------------------------------------- */

template <int UNLOAD, int ADH, int DAMP, int TANG>
void FixWallGranLuding::region_contacts(int i, double reach)
{
  double **x = atom->x;
  double *slots = history[i];
  int nc = 0;
  if (region->match(x[i][0], x[i][1], x[i][2])) nc = region->surface(x[i][0], x[i][1], x[i][2], reach);
  if (nc > nslots)
    error->one(FLERR, "{}: region '{}' reported {} contacts for one grain, more than its {} "
               "surfaces", COMMAND, region_id, nc, nslots);

  // the grain's used slots come first (tag = surface ID + 1), packed, so
  // that a grain with no surface near and none kept costs one test
  int nused = 0;
  while (nused < nslots && slots[nused * slot_size] != 0.0) nused++;
  if (nc == 0 && nused == 0) return;

  // match the reported surfaces to the grain's slots
  for (int ic = 0; ic < nc; ic++) {
    slot_of_contact[ic] = -1;
    const double tag = region->contact[ic].iwall + 1.0;
    for (int s = 0; s < nused; s++)
      if (slots[s * slot_size] == tag) slot_of_contact[ic] = s;
  }
  // a slot whose surface is out of reach is freed (real steps only): the
  // last used slot moves into its place
  if (st.update_history) {
    for (int s = 0; s < nused;) {
      bool reported = false;
      for (int ic = 0; ic < nc; ic++) reported |= (slot_of_contact[ic] == s);
      if (reported) {
        s++;
        continue;
      }
      const int last = --nused;
      for (int k = 0; k < slot_size; k++) {
        slots[s * slot_size + k] = slots[last * slot_size + k];
        slots[last * slot_size + k] = 0.0;
      }
      for (int ic = 0; ic < nc; ic++)
        if (slot_of_contact[ic] == last) slot_of_contact[ic] = s;
    }
  }

  double scratch[16];
  const Vec3 wregion = (region->dynamic_check() && region->rotateflag) ? row(region->omega) : ZERO;
  for (int ic = 0; ic < nc; ic++) {
    const Region::Contact &c = region->contact[ic];
    // a centre on the surface itself has no direction to the wall: the
    // overlap is the whole radius, far beyond what the model is for
    if (!(c.r > 0.0)) {
      st.deep_overlap = 1;
      continue;
    }
    double *hist = nullptr;
    if (slot_of_contact[ic] >= 0) {
      hist = &slots[slot_of_contact[ic] * slot_size + 1];
    } else if (st.update_history && nused < nslots) {
      double *slot = &slots[nused++ * slot_size];
      for (int k = 0; k < slot_size; k++) slot[k] = 0.0;
      slot[0] = c.iwall + 1.0;
      hist = slot + 1;
    }
    if (!hist) {
      // setup of a new contact: evaluated with a fresh history, not stored
      for (int k = 0; k < hsize; k++) scratch[k] = 0.0;
      hist = scratch;
    }
    const Vec3 n = {c.delx / c.r, c.dely / c.r, c.delz / c.r};
    double vw[3] = {0.0, 0.0, 0.0};
    if (region->dynamic_check()) region->velocity_contact(vw, x[i], ic);
    // the region's curvature radius: 0 for a flat surface, < 0 where concave
    const double radius_w = (c.radius == 0.0) ? INFINITY : c.radius;
    touch<UNLOAD, ADH, DAMP, TANG>(i, 0, hist, c.r, n, radius_w, row(vw), wregion);
  }
}

void FixWallGranLuding::clear_slot(double *hist)
{
  for (int k = 0; k < hsize; k++) hist[k] = 0.0;
}

/* ----------------------------------------------------------------------
   one grain and one wall surface at distance dist (centre to surface), n
   from the wall to the grain, curvature radius radius_w (inf for a plane,
   < 0 concave), wall velocity vwall at the contact point
------------------------------------------------------------------------- */

template <int UNLOAD, int ADH, int DAMP, int TANG>
void FixWallGranLuding::touch(int i, int surface, double *hist, double dist, const Vec3 &n,
                              double radius_w, const Vec3 &vwall, const Vec3 &wwall)
{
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
    Vec3 tor = -a * cross(n, t.f);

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
    double v[6] = {d.x * force.x, d.y * force.y, d.z * force.z,
                   d.x * force.y, d.x * force.z, d.y * force.z};
    v_tally(i, v);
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
}

/* ----------------------------------------------------------------------
   compile-time kernel selection, as in the pair style: a term that is off
   is not in the loop
------------------------------------------------------------------------- */

template <int UNLOAD, int ADH, int DAMP, int TANG> void FixWallGranLuding::select()
{
  kernel = &FixWallGranLuding::apply<UNLOAD, ADH, DAMP, TANG>;
}

void FixWallGranLuding::choose_kernel()
{
  const bool damp = coeffs.gamma_n > 0.0 || (coeffs.tangential && coeffs.gamma_t > 0.0) ||
      (coeffs.rolling && coeffs.gamma_r > 0.0) || (coeffs.twisting && coeffs.gamma_o > 0.0);
  const int u = coeffs.unloading, a = coeffs.adhesion;
#ifdef LUDING_NORMAL_ONLY
  if (u != LINEAR || a != NONE || damp || coeffs.tangential)
    error->all(FLERR, "{}: this build (LUDING_NORMAL_ONLY) has only linear unloading without "
               "damping, adhesion or friction", COMMAND);
#endif

  const int fric = friction_bits(coeffs.tangential, coeffs.rolling, coeffs.twisting);
  dispatch_kernel<false>(u, a, damp, fric, *this);
}

/* ----------------------------------------------------------------------
   output: the recoverable energy of the wall contacts (fix_modify energy
   yes adds it to thermo pe), and the force the grains exert on each wall
   surface with the number of contacts
------------------------------------------------------------------------- */

double FixWallGranLuding::compute_scalar()
{
  double total = 0.0;
  MPI_Allreduce(&st.energy, &total, 1, MPI_DOUBLE, MPI_SUM, world);
  return total;
}

double FixWallGranLuding::compute_vector(int n)
{
  if (!tally_reduced) {
    double local[7];
    const int nf = size_vector - 1;
    for (int k = 0; k < nf; k++) local[k] = st.force[k / 3][k % 3];
    local[nf] = st.ncontact;
    MPI_Allreduce(local, tally, size_vector, MPI_DOUBLE, MPI_SUM, world);
    tally_reduced = 1;
  }
  return tally[n];
}

/* ----------------------------------------------------------------------
   per-grain history: grows, moves and migrates with the grain
------------------------------------------------------------------------- */

void FixWallGranLuding::grow_arrays(int nmax)
{
  memory->grow(history, nmax, nslots * slot_size, "wall/gran/luding:history");
  if (contacts_flag) memory->grow(array_atom, nmax, NCONTACT_COLS, "wall/gran/luding:contacts");
}

void FixWallGranLuding::copy_arrays(int i, int j, int /*delflag*/)
{
  for (int k = 0; k < nslots * slot_size; k++) history[j][k] = history[i][k];
  if (contacts_flag)
    for (int k = 0; k < NCONTACT_COLS; k++) array_atom[j][k] = array_atom[i][k];
}

void FixWallGranLuding::set_arrays(int i)
{
  for (int k = 0; k < nslots * slot_size; k++) history[i][k] = 0.0;
  if (contacts_flag)
    for (int k = 0; k < NCONTACT_COLS; k++) array_atom[i][k] = 0.0;
}

int FixWallGranLuding::pack_exchange(int i, double *buf)
{
  const int n = nslots * slot_size;
  for (int k = 0; k < n; k++) buf[k] = history[i][k];
  return n;
}

int FixWallGranLuding::unpack_exchange(int nlocal, double *buf)
{
  const int n = nslots * slot_size;
  for (int k = 0; k < n; k++) history[nlocal][k] = buf[k];
  return n;
}

/* ----------------------------------------------------------------------
   restart files: per grain its history with the layout it was written in;
   globally the wiggle phase origin and the region's motion
------------------------------------------------------------------------- */

int FixWallGranLuding::pack_restart(int i, double *buf)
{
  const int n = nslots * slot_size;
  buf[0] = n + 4;    // length first: other fixes skip over it by this count
  buf[1] = nslots;
  buf[2] = slot_size;
  buf[3] = layout_code();
  for (int k = 0; k < n; k++) buf[4 + k] = history[i][k];
  return n + 4;
}

void FixWallGranLuding::unpack_restart(int nlocal, int nth)
{
  double **extra = atom->extra;
  int m = 0;
  for (int k = 0; k < nth; k++) m += static_cast<int>(extra[nlocal][m]);
  const double *stored = &extra[nlocal][m];
  if ((int) stored[0] >= 4 && (int) stored[1] == nslots && (int) stored[2] == slot_size &&
      (int) stored[3] == layout_code()) {
    for (int k = 0; k < nslots * slot_size; k++) history[nlocal][k] = stored[4 + k];
  } else {
    set_arrays(nlocal);
    restart_layout_mismatch = 1;
  }
}

int FixWallGranLuding::size_restart(int /*nlocal*/)
{
  return nslots * slot_size + 4;
}

int FixWallGranLuding::maxsize_restart()
{
  return nslots * slot_size + 4;
}

// what a history slot means: the wall style and which optional values it holds
int FixWallGranLuding::layout_code() const
{
  return wallstyle + 8 * (touched_slot > 0) + 16 * (xi_slot > 0) + 32 * (roll_slot > 0) +
      64 * (twist_slot > 0);
}

void FixWallGranLuding::write_restart(FILE *fp)
{
  if (comm->me != 0) return;
  // the wiggle origin and the wall style, then (a region) the region's motion
  int len = 2 * sizeof(double);
  if (region) region->length_restart_string(len);
  fwrite(&len, sizeof(int), 1, fp);
  const double head[2] = {(double) time_origin, (double) wallstyle};
  fwrite(head, sizeof(double), 2, fp);
  if (region) region->write_restart(fp);
}

void FixWallGranLuding::restart(char *buf)
{
  double head[2];
  memcpy(head, buf, 2 * sizeof(double));
  time_origin = (bigint) head[0];
  // a region reads its motion only from an entry a region wall wrote
  if (region) {
    int n = 2 * sizeof(double);
    if ((int) head[1] != REGION || !region->restart(buf, n)) region_motion_reset = 1;
  }
}

double FixWallGranLuding::memory_usage()
{
  double bytes = (double) atom->nmax * nslots * slot_size * sizeof(double);
  if (contacts_flag) bytes += (double) atom->nmax * NCONTACT_COLS * sizeof(double);
  return bytes;
}
