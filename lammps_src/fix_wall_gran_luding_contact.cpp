/* ----------------------------------------------------------------------
   mesocontact: fix wall/gran/luding, the contact path: post_force(), the
   loop over grains, region contacts, and the compile-time kernel selection
   (one grain against one wall surface, touch<>(), is in
   fix_wall_gran_luding_touch.h)
------------------------------------------------------------------------- */

#include "fix_wall_gran_luding.h"
#include "fix_wall_gran_luding_internal.h"
#include "fix_wall_gran_luding_touch.h"

#include "luding_dispatch.h"

#include "atom.h"
#include "error.h"
#include "group.h"
#include "neighbor.h"
#include "region.h"
#include "update.h"

#include <cmath>
#include <vector>

using namespace LAMMPS_NS;
using namespace Luding;
using namespace WallGranLuding;

// a centre behind the wall surface (distance < 0): rare, so the branch is
// laid out off the contact path (measured: BENCHMARKS.md, walls)
#if defined(__GNUC__) || defined(__clang__)
#define WRONG_SIDE(dist) __builtin_expect((dist) < 0.0, 0)
#else
#define WRONG_SIDE(dist) ((dist) < 0.0)
#endif

namespace {
inline double *flat(double **a) { return a ? a[0] : nullptr; }
}    // namespace

/* ---------------------------------------------------------------------- */

void FixWallGranLuding::post_force(int vflag)
{
  v_init(vflag);
  step_setup();
  (this->*kernel)(st, 0, kernel_rows());
  step_finish();
}

// the rows the kernel runs over: the local grains, or a mesh's active grains
int FixWallGranLuding::kernel_rows() const
{
  return (wallstyle == MESH) ? mesh_rows() : atom->nlocal;
}

// the step's wall motion and what the kernel reads; the sums cleared
void FixWallGranLuding::step_setup()
{
  st.update_history = (update->setupflag == 0);    // never written in setup
  st.dt = update->dt;
  st.v = flat(atom->v);
  st.omega = flat(atom->omega);
  st.radius = atom->radius;
  st.f = flat(atom->f);
  st.torque = flat(atom->torque);
  st.evflag = evflag;
  st.deep_overlap = 0;
  st.behind = 0;
  st.energy = 0.0;
  for (auto &fw : st.force) fw[0] = fw[1] = fw[2] = 0.0;
  st.wall_torque[0] = st.wall_torque[1] = st.wall_torque[2] = 0.0;
  st.ncontact = 0;
  for (double &v : st.virial) v = 0.0;
  st.mesh_dropped = 0;
  tally_reduced = 0;
  if (contacts_flag)
    for (int i = 0; i < atom->nlocal; i++)
      for (int k = 0; k < NCONTACT_COLS; k++) array_atom[i][k] = 0.0;

  // (before this step's contacts: the grains recorded since the last
  // re-neighbouring were all owned by this rank since then)
  if (neighbor->ago == 0) warn_behind();
  if (!behind_warned && (int) behind_mark.size() < atom->nlocal) behind_mark.resize(atom->nmax, 0);
  set_wall_motion();
  if (wallstyle == MESH) prepare_mesh_step();
}

// the sums of st into the fix's virial and flags; the collective checks
void FixWallGranLuding::step_finish()
{
  if (evflag && vflag_global)
    for (int k = 0; k < 6; k++) virial[k] += st.virial[k];
  behind_seen |= st.behind;
  // a static group changes only between runs: one sweep in the first real step
  if (st.update_history) sweep_outside_group = group->dynamic[igroup];
  deep_seen |= st.deep_overlap;
  if (neighbor->ago == 0) warn_deep_overlap();
  if (wallstyle == MESH) finish_mesh_step();
}

/* ----------------------------------------------------------------------
   the loop over grains: distance to the wall and the outward normal, then
   touch<>() for each wall surface within reach
------------------------------------------------------------------------- */

template <int UNLOAD, int ADH, int DAMP, int TANG>
void FixWallGranLuding::apply(Step &st, int begin, int end)
{
  double **x = atom->x;
  const int *mask = atom->mask;
  const double *radius = atom->radius;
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
  // grains outside the group have no wall contact: clear what a grain kept
  // from before it left the group (a dynamic group, or a group redefined
  // between runs) in the first real step of a run and in every step of a
  // dynamic group
  if (update && sweep_outside_group)
    for (int i = begin; i < end; i++)
      if (!(mask[i] & group)) clear_grain(i);
  if (wallstyle <= ZPLANE) {
    const int dim = wallstyle, ss = slot_size;
    const bool lo = bound[0].kind != ABSENT, hi = bound[1].kind != ABSENT;
    // a side that is absent is never within reach
    const double pos_lo = lo ? wall_pos[0] : -INFINITY, pos_hi = hi ? wall_pos[1] : INFINITY;
    const Vec3 n_lo = {dim == 0 ? 1.0 : 0.0, dim == 1 ? 1.0 : 0.0, dim == 2 ? 1.0 : 0.0};
    const Vec3 n_hi = -1.0 * n_lo;    // the normals point into the box
    const Vec3 v_lo = row(side_vel[0]), v_hi = row(side_vel[1]);
    const double *xs = flat(x) + dim;
    for (int i = begin; i < end; i++) {
      if (!(mask[i] & group)) continue;
      const double xi = xs[3 * i];
      const double reach = radius[i] + range;
      double *slots = history[i];
      const double dist_lo = xi - pos_lo, dist_hi = pos_hi - xi;
      // a centre behind the plane (dist < 0) is on the wrong side: no contact
      if (dist_lo < reach) {
        if (WRONG_SIDE(dist_lo))
          behind_wall(st, i, slots);
        else
          touch<UNLOAD, ADH, DAMP, TANG>(st, i, 0, slots, dist_lo, n_lo, INFINITY, v_lo, ZERO);
      } else if (lo) {
        forget(slots);
      }
      if (dist_hi < reach) {
        if (WRONG_SIDE(dist_hi))
          behind_wall(st, i, slots + ss);
        else
          touch<UNLOAD, ADH, DAMP, TANG>(st, i, 1, slots + ss, dist_hi, n_hi, INFINITY, v_hi,
                                         ZERO);
      } else if (hi) {
        forget(slots + ss);
      }
    }
  } else if (wallstyle == ZCYLINDER) {
    const bool rotating = shear && axis != 2;
    // its angular velocity, for rolling and twisting resistance (clockwise
    // seen from +z for vshear > 0)
    const Vec3 wcyl = {0.0, 0.0, rotating ? -vshear / cylradius : 0.0};
    for (int i = begin; i < end; i++) {
      if (!(mask[i] & group)) continue;
      double *hist = history[i];
      const double rxy = sqrt(x[i][0] * x[i][0] + x[i][1] * x[i][1]);
      const double dist = cylradius - rxy;
      if (dist >= radius[i] + range || rxy == 0.0) {
        forget(hist);
        continue;
      }
      if (WRONG_SIDE(dist)) {    // centre outside the cylinder
        behind_wall(st, i, hist);
        continue;
      }
      const Vec3 n = {-x[i][0] / rxy, -x[i][1] / rxy, 0.0};
      Vec3 vwall = row(side_vel[0]);
      // shear x|y: the cylinder turns about z with surface speed vshear
      if (rotating) vwall = vwall + vshear * Vec3{x[i][1] / rxy, -x[i][0] / rxy, 0.0};
      // seen from inside, the surface is concave: R_w = -R
      touch<UNLOAD, ADH, DAMP, TANG>(st, i, 0, hist, dist, n, -cylradius, vwall, wcyl);
    }
  } else {
    std::vector<RegionContact> found(nslots);
    std::vector<int> slot_of_contact(nslots);
    for (int i = begin; i < end; i++) {
      if (!(mask[i] & group)) continue;
      const RegionContact *contacts = found.data();
      int nc;
      if (region_gathered) {
        contacts = &gathered[gathered_first[i]];
        nc = gathered_first[i + 1] - gathered_first[i];
      } else {
        nc = find_region_contacts(i, radius[i] + range, found.data());
      }
      region_contacts<UNLOAD, ADH, DAMP, TANG>(st, i, contacts, nc, slot_of_contact.data());
    }
  }
}

/* ----------------------------------------------------------------------
   a region reports each surface within reach with a stable ID: grain i's
   into found[0 .. n), n returned.  Region::surface() keeps its answer in
   the region, so this is called by one thread at a time
------------------------------------------------------------------------- */

int FixWallGranLuding::find_region_contacts(int i, double reach, RegionContact *found)
{
  double **x = atom->x;
  int nc = 0;
  if (region->match(x[i][0], x[i][1], x[i][2])) nc = region->surface(x[i][0], x[i][1], x[i][2], reach);
  if (nc > nslots)
    error->one(FLERR, "{}: region '{}' reported {} contacts for one grain, more than its {} "
               "surfaces", COMMAND, region_id, nc, nslots);
  const bool moving = region->dynamic_check();
  for (int ic = 0; ic < nc; ic++) {
    const Region::Contact &c = region->contact[ic];
    RegionContact &out = found[ic];
    out.tag = c.iwall + 1.0;
    out.r = c.r;
    out.n[0] = c.delx / c.r;
    out.n[1] = c.dely / c.r;
    out.n[2] = c.delz / c.r;
    // the region's curvature radius: 0 for a flat surface, < 0 where concave;
    // a style that does not set it is taken flat
    out.radius_w = (!region_curved || c.radius == 0.0) ? INFINITY : c.radius;
    out.vwall[0] = out.vwall[1] = out.vwall[2] = 0.0;
    if (moving) region->velocity_contact(out.vwall, x[i], ic);
  }
  return nc;
}

// every grain's region contacts for this step, for the threads of the /omp fix
void FixWallGranLuding::gather_region_contacts()
{
  const int nlocal = atom->nlocal;
  const double range = (coeffs.adhesion != NONE) ? coeffs.range : 0.0;
  gathered_first.assign(nlocal + 1, 0);
  gathered.resize(nslots);    // room for one grain's
  int total = 0;
  for (int i = 0; i < nlocal; i++) {
    gathered_first[i] = total;
    if (!(atom->mask[i] & groupbit)) continue;
    if ((int) gathered.size() < total + nslots) gathered.resize(2 * (total + nslots));
    total += find_region_contacts(i, atom->radius[i] + range, &gathered[total]);
  }
  gathered_first[nlocal] = total;
  region_gathered = true;
}

/* ----------------------------------------------------------------------
   the region contacts found[0 .. nc) of grain i: the grain keeps one
   history slot per surface it touches
------------------------------------------------------------------------- */

template <int UNLOAD, int ADH, int DAMP, int TANG>
void FixWallGranLuding::region_contacts(Step &st, int i, const RegionContact *found, int nc,
                                        int *slot_of_contact)
{
  double *slots = history[i];

  // the grain's used slots come first (tag = surface ID + 1), packed, so
  // that a grain with no surface near and none kept costs one test
  int nused = 0;
  while (nused < nslots && slots[nused * slot_size] != 0.0) nused++;
  if (nc == 0 && nused == 0) return;

  // match the reported surfaces to the grain's slots
  for (int ic = 0; ic < nc; ic++) {
    slot_of_contact[ic] = -1;
    for (int s = 0; s < nused; s++)
      if (slots[s * slot_size] == found[ic].tag) slot_of_contact[ic] = s;
  }
  // a slot whose surface is out of reach is freed (real steps only): the
  // last used slot moves into its place
  if (st.update_history) free_untaken_slots(slots, slot_size, nused, slot_of_contact, nc);

  double scratch[16];
  const Vec3 wregion = (region->dynamic_check() && region->rotateflag) ? row(region->omega) : ZERO;
  for (int ic = 0; ic < nc; ic++) {
    const RegionContact &c = found[ic];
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
      slot[0] = c.tag;
      hist = slot + 1;
    }
    if (!hist) {
      // setup of a new contact: evaluated with a fresh history, not stored
      for (int k = 0; k < hsize; k++) scratch[k] = 0.0;
      hist = scratch;
    }
    touch<UNLOAD, ADH, DAMP, TANG>(st, i, 0, hist, c.r, row(c.n), c.radius_w, row(c.vwall),
                                   wregion);
  }
}

void FixWallGranLuding::clear_slot(double *hist)
{
  for (int k = 0; k < hsize; k++) hist[k] = 0.0;
}

// every slot of grain i (real steps only)
void FixWallGranLuding::clear_grain(int i)
{
  double *h = history[i];
  const int n = nslots * slot_size;
  bool used = false;
  for (int k = 0; k < n && !used; k++) used = (h[k] != 0.0);
  if (used)    // test before writing: most grains outside the group have none
    for (int k = 0; k < n; k++) h[k] = 0.0;
}

// a grain on the wrong side of a plane or outside the zcylinder: no
// contact (its slot is cleared in real steps), recorded for warn_behind()
void FixWallGranLuding::behind_wall(Step &st, int i, double *hist)
{
  if (st.update_history) clear_slot(hist);
  if (!behind_warned) {
    behind_mark[i] = 1;
    st.behind = 1;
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
  if (wallstyle == MESH) {
    choose_mesh_kernel();
    return;
  }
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
