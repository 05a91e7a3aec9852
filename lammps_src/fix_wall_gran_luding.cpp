/* ----------------------------------------------------------------------
   mesocontact: fix wall/gran/luding

   fix ID group wall/gran/luding <coefficient words> WALLSTYLE args [keywords]
     coefficient words: as after "pair_coeff I J" (luding_coeffs.h)
     WALLSTYLE: xplane|yplane|zplane lo hi  (each a number, NULL or v_name)
                zcylinder R                 (grains inside, axis along z)
                region ID                   (any region, moving or not)
                mesh FILE [scale S] [move linear VX VY VZ |
                           move rotate PX PY PZ AX AY AZ PERIOD]   (an STL file;
                                            fix_wall_gran_luding_mesh.cpp)
     keywords:  wiggle dim A T | shear dim v | contacts

   Path of a force: the constructor reads the words with
   Luding::parse_coeffs(); init() picks the compiled kernel; post_force()
   sets the wall's position and velocity for the step and runs apply<>(),
   which finds each grain's distance to the wall and calls touch<>(), which
   calls Luding::normal_force() and Luding::tangential_force() (the law,
   luding_contact.h) with the wall as a grain of infinite mass
   (docs/model.md sec. 11).

   This file holds the parsing, init(), the checks and the wall motion;
   the contact path from post_force() on is in fix_wall_gran_luding_contact.cpp,
   the per-grain history, restarts and outputs in fix_wall_gran_luding_history.cpp.
------------------------------------------------------------------------- */

#include "fix_wall_gran_luding.h"
#include "fix_wall_gran_luding_internal.h"
#include "fix_wall_gran_luding_mesh.h"

#include "luding_coeffs.h"
#include "luding_warnings.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "group.h"
#include "input.h"
#include "memory.h"
#include "modify.h"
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
using namespace WallGranLuding;

namespace {
const double MY_PI = 3.14159265358979323846;
const char *const USAGE =
    "fix ID group wall/gran/luding k1 kp kc phi_f [keywords of pair_coeff] "
    "xplane|yplane|zplane lo hi | zcylinder R | region ID | mesh FILE [scale S] [move linear VX "
    "VY VZ | move rotate PX PY PZ AX AY AZ PERIOD] [wiggle dim A T] [shear dim v] [contacts]";

bool is_wall_style(const char *word)
{
  return strcmp(word, "xplane") == 0 || strcmp(word, "yplane") == 0 ||
      strcmp(word, "zplane") == 0 || strcmp(word, "zcylinder") == 0 ||
      strcmp(word, "region") == 0 || strcmp(word, "mesh") == 0;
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

// the first region style, in a union or intersection of regions, that does
// not set the curvature (Region::Contact::radius) of its contacts, nullptr
// if all do.  Read from the region sources of LAMMPS 4 Feb 2025 and 4 Jul
// 2026 (2 Aug 2023 and 29 Aug 2024 have the same nine styles): block, plane
// and prism report 0 (flat), sphere, cylinder and cone their curvature,
// ellipsoid nothing; a style not known here counts as not reporting
// (docs/fix_wall_gran_luding.md lists them)
const char *style_without_curvature(const Region *r)
{
  const std::string style = std::string(r->style).substr(0, std::string(r->style).find('/'));
  if (style == "union" || style == "intersect") {
    for (int k = 0; k < r->nregion; k++)
      if (const char *found = style_without_curvature(r->reglist[k])) return found;
    return nullptr;
  }
  for (const char *known : {"block", "plane", "prism", "sphere", "cylinder", "cone"})
    if (style == known) return nullptr;
  return r->style;
}

}    // namespace

/* ---------------------------------------------------------------------- */

FixWallGranLuding::FixWallGranLuding(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), wallstyle(-1), cylradius(0.0), region(nullptr), mesh(nullptr), wiggle(0),
    shear(0),
    axis(-1), amplitude(0.0), period(0.0), angular(0.0), vshear(0.0), hsize(1),
    touched_slot(-1), xi_slot(-1), roll_slot(-1), twist_slot(-1), nslots(0), slot_size(0), history(nullptr), contacts_flag(0),
    tally_reduced(0), deep_seen(0), kernel(nullptr), overlap_warned(0),
    restart_layout_mismatch(0), region_motion_reset(0), wall_changed(0), mesh_changed(0),
    sweep_outside_group(1), behind_seen(0), behind_warned(0), region_curved(1),
    curvature_warned_for(nullptr)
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
      error->all(FLERR, "{}: unknown wall style '{}' (use xplane, yplane, zplane, zcylinder, "
                 "region or mesh); usage: {}", COMMAND, unknown, USAGE);
    error->all(FLERR, "{}: no wall style (xplane, yplane, zplane, zcylinder, region or mesh) "
               "after the coefficients; usage: {}", COMMAND, USAGE);
  }
  coeffs = parse_coeffs(error, COMMAND, "before the wall style", iwall - 3, &arg[3]);
  derive(coeffs);
  if (coeffs.tangential && (!atom->omega_flag || !atom->torque_flag))
    error->all(FLERR, "{}: tangential friction requires per-atom omega and torque (use "
               "atom_style sphere)", COMMAND);

  // the wall
  bound[0] = bound[1] = Bound{ABSENT, 0.0, std::string(), -1, {NOT_SEEN, NOT_SEEN}, {0.0, 0.0}};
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
  } else if (style == "mesh") {
    wallstyle = MESH;
    iarg = parse_mesh(iarg, narg, arg);    // sets nslots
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
  if ((wiggle || shear) && wallstyle == MESH)
    error->all(FLERR, "{}: a mesh wall moves with 'move linear' or 'move rotate' after its "
               "file, not with wiggle or shear", COMMAND);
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
  // region slots lead with a surface ID, mesh slots with a used flag and a normal
  slot_size = hsize + (wallstyle == REGION ? 1 : 0) + (wallstyle == MESH ? 4 : 0);
  region_gathered = false;

  create_attribute = 1;
  restart_peratom = 1;
  restart_global = 1;
  scalar_flag = 1;
  extscalar = 1;
  global_freq = 1;
  vector_flag = 1;
  size_vector = (wallstyle <= ZPLANE || wallstyle == MESH) ? 7 : 4;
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
  delete mesh;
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
    b.seen_step[0] = b.seen_step[1] = NOT_SEEN;    // a new run: nothing seen yet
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
    const char *flat_style = style_without_curvature(region);
    region_curved = (flat_style == nullptr);
    if (flat_style && curvature_warned_for != region) {
      if (comm->me == 0)
        error->warning(FLERR, "{}: region style '{}' (in region '{}') does not report the "
                       "curvature of its surface: its contacts are taken as flat (a12 = 2 a_i)",
                       COMMAND, flat_style, region_id);
      curvature_warned_for = region;
    }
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
  if (mismatch && comm->me == 0 && !mesh_changed)
    error->warning(FLERR, "{}: the restart file keeps another wall history than this fix "
                   "needs (another wall style or region, or jump-in, friction, rolling or "
                   "twisting switched); wall contact history was reset", COMMAND);
  if (utils::strmatch(update->integrate_style, "^respa"))
    error->all(FLERR, "{} does not support run_style respa (use run_style verlet)", COMMAND);

  double smallest = INFINITY;
  for (int i = 0; i < atom->nlocal; i++)
    if (atom->mask[i] & groupbit) smallest = MIN(smallest, atom->radius[i]);
  require_positive_radii(error, world, COMMAND, " in the group", smallest);

  if (wallstyle == ZCYLINDER) {
    double big = 0.0, any;
    for (int i = 0; i < atom->nlocal; i++)
      if (atom->mask[i] & groupbit) big = MAX(big, atom->radius[i]);
    MPI_Allreduce(&big, &any, 1, MPI_DOUBLE, MPI_MAX, world);
    if (any >= cylradius)
      error->all(FLERR, "{}: zcylinder radius ({}) must exceed the largest grain radius ({})",
                 COMMAND, cylradius, any);
  }

  if (wallstyle == MESH) init_mesh();
  choose_kernel();
  overlap_warned = dt_warned = 0;
  behind_warned = behind_seen = 0;
  behind_mark.assign(behind_mark.size(), 0);
  sweep_outside_group = 1;    // the group may have changed since the last run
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
  if (mesh) warn_mesh_contacts_dropped();
  warn_behind();
}

// Collective: once per run, how many grains were found on the wrong side of
// the wall (behind_wall()) since the last check; behind_warned is the same
// on every rank, so all skip the reduction together
void FixWallGranLuding::warn_behind()
{
  if (behind_warned) return;
  int mine = 0, all = 0;
  if (behind_seen) {
    for (char &marked : behind_mark) {
      mine += marked;
      marked = 0;
    }
    behind_seen = 0;
  }
  MPI_Allreduce(&mine, &all, 1, MPI_INT, MPI_SUM, world);
  if (all == 0) return;
  behind_warned = 1;
  if (comm->me == 0)
    error->warning(FLERR, "{}: {} grain{} of group '{}' found {} by step {}; the wall does not "
                   "act on them (a grain gets there by moving through the wall in one step: "
                   "reduce the time step or the speed)", COMMAND, all, all == 1 ? "" : "s",
                   group->names[igroup],
                   wallstyle == ZCYLINDER ? "outside the zcylinder" : "behind the plane",
                   update->ntimestep);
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

/* ----------------------------------------------------------------------
   a variable's value at the step before ``now``: the one it had when it was
   evaluated then (exact for any variable, also one that reads a compute or
   an atom's position), else - at the first step of a run - evaluated again
   with the step counter set back (exact for variables of step or time)
------------------------------------------------------------------------- */

double FixWallGranLuding::value_before(Bound &b, bigint now, double value_now)
{
  if (b.seen_step[1] != now) {    // first call at this step (setup calls twice)
    b.seen_step[0] = b.seen_step[1];
    b.seen_value[0] = b.seen_value[1];
    b.seen_step[1] = now;
    b.seen_value[1] = value_now;
  }
  if (b.seen_step[0] == now - 1) return b.seen_value[0];
  return bound_position(b, now - 1);
}

void FixWallGranLuding::set_wall_motion()
{
  for (auto &v : side_vel) v[0] = v[1] = v[2] = 0.0;
  const double dt = update->dt;

  if (wallstyle <= ZPLANE) {
    const bigint now = update->ntimestep;
    for (int side = 0; side < 2; side++) {
      Bound &b = bound[side];
      if (b.kind == ABSENT) continue;
      wall_pos[side] = bound_position(b, now);
      // a variable's rate: its change over the last step, (x(t) - x(t - dt)) / dt,
      // the mean wall speed over the step in which the grains moved
      if (b.kind == VARIABLE)
        side_vel[side][wallstyle] = (wall_pos[side] - value_before(b, now, wall_pos[side])) / dt;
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
