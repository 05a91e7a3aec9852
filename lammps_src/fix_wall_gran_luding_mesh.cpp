/* ----------------------------------------------------------------------
   mesocontact: fix wall/gran/luding, the mesh wall style

     fix ID group wall/gran/luding <coefficient words> mesh FILE [scale S]
         [move linear VX VY VZ | move rotate PX PY PZ AX AY AZ PERIOD] [contacts]

   The file (ASCII or binary STL, luding_stl.cpp) is read on rank 0 and the
   mesh kept whole on every rank (luding_mesh.cpp: triangles, topology,
   bins).  Each step: the mesh's pose, the grains' near-triangle lists when
   they are stale, then for each grain its contacts (docs/model.md
   sec. 11.1), each matched to a history slot by its normal and evaluated
   by touch<>() (fix_wall_gran_luding_touch.h) with the mesh's velocity at
   the contact point.
------------------------------------------------------------------------- */

#include "fix_wall_gran_luding.h"
#include "fix_wall_gran_luding_internal.h"
#include "fix_wall_gran_luding_mesh.h"
#include "fix_wall_gran_luding_touch.h"

#include "luding_dispatch.h"
#include "luding_stl.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "neighbor.h"
#include "update.h"
#include "utils.h"

#include <cmath>
#include <cstring>
#include <mpi.h>

using namespace LAMMPS_NS;
using namespace Luding;
using namespace WallGranLuding;

namespace {

const double TWO_PI = 6.28318530717958647692;

// history slots per grain: a grain in the corner of a box touches three faces
const int MESH_SLOTS = 6;
// a slot: used flag, the contact's normal (mesh frame), then the history
const int MESH_SLOT_HEAD = 4;
// a contact keeps a slot's history if its normal is within 30 degrees of
// the one the slot had at the last step (a contact's normal turns by far
// less in a step; contacts at a corner differ by the corner's angle)
const double MATCH_COS = 0.8660254037844386;

double mesh_number(Error *error, const char *what, const char *word)
{
  return parse_finite(error, (std::string("mesh ") + what).c_str(), word);
}
}    // namespace

/* ----------------------------------------------------------------------
   the words after "mesh": FILE [scale S] [move ...]; returns the index of
   the first word that is not the mesh's (the keywords of every wall)
------------------------------------------------------------------------- */

int FixWallGranLuding::parse_mesh(int iarg, int narg, char **arg)
{
  if (iarg >= narg) error->all(FLERR, "{}: mesh needs an STL file name", COMMAND);
  mesh = new MeshWall;
  MeshWall &m = *mesh;
  nslots = MESH_SLOTS;
  m.file = arg[iarg++];
  bool moved = false;
  while (iarg < narg) {
    const std::string key = arg[iarg];
    if (key == "scale") {
      if (iarg + 2 > narg) error->all(FLERR, "{}: mesh scale needs a value", COMMAND);
      m.scale = mesh_number(error, "scale", arg[iarg + 1]);
      if (!(m.scale > 0.0))
        error->all(FLERR, "{}: mesh scale ({}) must be > 0", COMMAND, m.scale);
      iarg += 2;
    } else if (key == "move") {
      if (moved) error->all(FLERR, "{}: mesh takes one move keyword", COMMAND);
      moved = true;
      const std::string how = (iarg + 1 < narg) ? arg[iarg + 1] : "";
      if (how == "linear") {
        if (iarg + 5 > narg)
          error->all(FLERR, "{}: mesh move linear needs VX VY VZ", COMMAND);
        m.motion = MeshWall::LINEAR;
        m.velocity = {mesh_number(error, "move linear VX", arg[iarg + 2]),
                      mesh_number(error, "move linear VY", arg[iarg + 3]),
                      mesh_number(error, "move linear VZ", arg[iarg + 4])};
        iarg += 5;
      } else if (how == "rotate") {
        if (iarg + 9 > narg)
          error->all(FLERR, "{}: mesh move rotate needs PX PY PZ AX AY AZ PERIOD", COMMAND);
        m.motion = MeshWall::ROTATE;
        m.point = {mesh_number(error, "move rotate PX", arg[iarg + 2]),
                   mesh_number(error, "move rotate PY", arg[iarg + 3]),
                   mesh_number(error, "move rotate PZ", arg[iarg + 4])};
        const Vec3 a = {mesh_number(error, "move rotate AX", arg[iarg + 5]),
                        mesh_number(error, "move rotate AY", arg[iarg + 6]),
                        mesh_number(error, "move rotate AZ", arg[iarg + 7])};
        const double len = std::sqrt(dot(a, a));
        if (!(len > 0.0))
          error->all(FLERR, "{}: mesh move rotate axis ({} {} {}) must not be zero", COMMAND,
                     a.x, a.y, a.z);
        m.axis = (1.0 / len) * a;
        m.period = mesh_number(error, "move rotate PERIOD", arg[iarg + 8]);
        if (!(m.period > 0.0))
          error->all(FLERR, "{}: mesh move rotate PERIOD ({}) must be > 0 (the axis gives "
                     "the sense of rotation)", COMMAND, m.period);
        m.omega = TWO_PI / m.period;
        iarg += 9;
      } else {
        error->all(FLERR, "{}: mesh move must be 'linear VX VY VZ' or 'rotate PX PY PZ AX AY "
                   "AZ PERIOD', got '{}'", COMMAND, how);
      }
    } else {
      break;
    }
  }

  // rank 0 reads the file; every rank keeps the whole mesh
  StlFile stl;
  if (comm->me == 0) stl = read_stl(m.file, m.scale);
  int nerr = (int) stl.error.size();
  MPI_Bcast(&nerr, 1, MPI_INT, 0, world);
  if (nerr) {
    stl.error.resize(nerr);
    MPI_Bcast(&stl.error[0], nerr, MPI_CHAR, 0, world);
    error->all(FLERR, "{}: {}", COMMAND, stl.error);
  }
  long ncorner = (long) stl.corners.size();
  MPI_Bcast(&ncorner, 1, MPI_LONG, 0, world);
  stl.corners.resize(ncorner);
  MPI_Bcast(stl.corners.data(), (int) ncorner, MPI_DOUBLE, 0, world);
  m.nfacets = (int) (ncorner / 9);

  // stored normals that point against the corners' order (reported only)
  if (comm->me == 0)
    for (int f = 0; f < m.nfacets; f++) {
      const double *c = &stl.corners[9 * f];
      const Vec3 u = {c[3] - c[0], c[4] - c[1], c[5] - c[2]};
      const Vec3 w = {c[6] - c[0], c[7] - c[1], c[8] - c[2]};
      const Vec3 s = {stl.normals[3 * f], stl.normals[3 * f + 1], stl.normals[3 * f + 2]};
      if (dot(cross(u, w), s) < 0.0) m.nreversed++;
    }
  m.ndegenerate = m.mesh.build(stl.corners);
  if (m.mesh.size() == 0)
    error->all(FLERR, "{}: mesh file '{}' has no triangle with an area ({} facets, all "
               "degenerate)", COMMAND, m.file, m.nfacets);
  if (comm->me == 0) {
    if (m.ndegenerate)
      error->warning(FLERR, "{}: mesh file '{}': {} of its {} facets have no area and are "
                     "left out", COMMAND, m.file, m.ndegenerate, m.nfacets);
    if (m.nreversed)
      error->warning(FLERR, "{}: mesh file '{}': {} of its {} facets store a normal against "
                     "the order of their corners; the corners' order (right-hand rule) "
                     "decides the side grains touch", COMMAND, m.file, m.nreversed, m.nfacets);
  }
  if (m.motion == MeshWall::ROTATE) m.reach_of_axis = m.mesh.largest_distance_from_axis(m.point, m.axis);
  m.stamp.assign(m.mesh.size(), 0);
  return iarg;
}

/* ----------------------------------------------------------------------
   at each run: bins for the grains' reach, lists built anew at setup
------------------------------------------------------------------------- */

void FixWallGranLuding::init_mesh()
{
  MeshWall &m = *mesh;
  double big = 0.0, any;
  for (int i = 0; i < atom->nlocal; i++)
    if (atom->mask[i] & groupbit) big = MAX(big, atom->radius[i]);
  MPI_Allreduce(&big, &any, 1, MPI_DOUBLE, MPI_MAX, world);
  const double range = (coeffs.adhesion != NONE) ? coeffs.range : 0.0;
  m.mesh.make_bins(any + range + neighbor->skin);
  m.built = false;
  if (mesh_changed) {
    if (comm->me == 0)
      error->warning(FLERR, "{}: the restart file's wall history belongs to another mesh "
                     "than the {} facets of '{}' at scale {}; the wall contact history starts "
                     "fresh", COMMAND, m.nfacets, m.file, m.scale);
    mesh_changed = 0;
  }
}

/* ----------------------------------------------------------------------
   the pose of the mesh this step, from the time since the fix was defined
------------------------------------------------------------------------- */

void FixWallGranLuding::set_mesh_pose()
{
  MeshWall &m = *mesh;
  m.elapsed = (double) (update->ntimestep - time_origin) * update->dt;
  if (m.motion == MeshWall::LINEAR) {
    m.shift = m.elapsed * m.velocity;
  } else if (m.motion == MeshWall::ROTATE) {
    // Rodrigues: R = cos I + sin [u]x + (1 - cos) u u^T
    const double th = m.omega * m.elapsed, c = cos(th), s = sin(th), k = 1.0 - c;
    const double u[3] = {m.axis.x, m.axis.y, m.axis.z};
    const double ux[3][3] = {{0.0, -u[2], u[1]}, {u[2], 0.0, -u[0]}, {-u[1], u[0], 0.0}};
    for (int r = 0; r < 3; r++)
      for (int q = 0; q < 3; q++) m.rot[r][q] = (r == q ? c : 0.0) + s * ux[r][q] + k * u[r] * u[q];
  }
}

/* ----------------------------------------------------------------------
   near-triangle lists: stale when LAMMPS re-neighboured (grains moved by
   up to half the skin, or were exchanged and sorted) or the mesh moved by
   more than half the skin since they were built; each then holds what a
   grain can touch while both move by half the skin
------------------------------------------------------------------------- */

void FixWallGranLuding::refresh_near_lists()
{
  MeshWall &m = *mesh;
  const int nlocal = atom->nlocal;
  const double skin = neighbor->skin;
  const double dt_moved = std::fabs(m.elapsed - m.built_elapsed);
  double moved = 0.0;
  if (m.motion == MeshWall::LINEAR) moved = std::sqrt(dot(m.velocity, m.velocity)) * dt_moved;
  if (m.motion == MeshWall::ROTATE) moved = m.reach_of_axis * m.omega * dt_moved;
  if (m.built && neighbor->lastcall == m.built_call && nlocal == m.built_nlocal &&
      !(moved > 0.5 * skin))
    return;

  const double range = (coeffs.adhesion != NONE) ? coeffs.range : 0.0;
  double **x = atom->x;
  m.near_start.assign(nlocal + 1, 0);
  m.near_tri.clear();
  m.active.clear();
  // every grain, in the group or not: a dynamic group's new members are then
  // in the lists already (the loop skips the others)
  for (int i = 0; i < nlocal; i++) {
    if (++m.mark == 0) {    // the stamps wrapped around: start them again
      std::fill(m.stamp.begin(), m.stamp.end(), 0u);
      m.mark = 1;
    }
    const Vec3 p = (m.motion == MeshWall::STILL) ? row(x[i]) : m.to_mesh(x[i]);
    m.mesh.near_triangles(p, atom->radius[i] + range, skin, m.near_tri, m.stamp, m.mark);
    // a grain far from the mesh is skipped until the next build, unless its
    // slots still hold history (cleared at its next real step)
    if ((int) m.near_tri.size() > m.near_start[i] || history[i][0] != 0.0)
      m.active.push_back(i);
    m.near_start[i + 1] = (int) m.near_tri.size();
  }
  m.built = true;
  m.built_call = neighbor->lastcall;
  m.built_nlocal = nlocal;
  m.built_elapsed = m.elapsed;
  m.margin = skin;
}

/* ----------------------------------------------------------------------
   what a step of the mesh kernel needs first, serially: the mesh's pose,
   the near-triangle lists when stale (they write the mesh's shared
   scratch), and the grains outside the group cleared (as in apply<>());
   the kernel then only reads the mesh and writes its own grains' rows
------------------------------------------------------------------------- */

void FixWallGranLuding::prepare_mesh_step()
{
  set_mesh_pose();
  refresh_near_lists();
  const int *mask = atom->mask;
  if (st.update_history && sweep_outside_group)
    for (int i = 0; i < atom->nlocal; i++)
      if (!(mask[i] & groupbit)) clear_grain(i);
}

// the kernel's rows: the grains the lists hold (MeshWall::active)
int FixWallGranLuding::mesh_rows() const
{
  return (int) mesh->active.size();
}

// the contacts the step's kernels left out, and their report (collective)
void FixWallGranLuding::finish_mesh_step()
{
  mesh->dropped += st.mesh_dropped;
  if (neighbor->ago == 0) warn_mesh_contacts_dropped();
}

/* ----------------------------------------------------------------------
   the loop over the grains near the mesh, MeshWall::active[begin, end):
   contacts from the grain's near list, each matched to the slot whose
   stored normal is closest (within MATCH_COS), then the law through
   touch<>(); the torque on the mesh and the contacts left out go to st
------------------------------------------------------------------------- */

template <int UNLOAD, int ADH, int DAMP, int TANG>
void FixWallGranLuding::mesh_apply(Step &step, int begin, int end)
{
  // the sums go to a local copy, written back at the end: the compiler then
  // knows that the stores into it leave the fix's members alone (measured:
  // 1.5 % fewer instructions in this loop, BENCHMARKS.md "Threads"); the
  // contacts left out are counted apart, so that the copy's address stays here
  Step st = step;
  int dropped = 0;
  const MeshWall &m = *mesh;
  double **x = atom->x;
  const int *mask = atom->mask;
  const double *radius = atom->radius;
  const double range = (ADH != NONE) ? coeffs.range : 0.0;
  const bool update = st.update_history;
  const bool still = (m.motion == MeshWall::STILL);
  const Vec3 wmesh = (m.motion == MeshWall::ROTATE) ? m.omega * m.axis : ZERO;
  const Vec3 pivot = (m.motion == MeshWall::ROTATE) ? m.point : ZERO;
  const int ss = slot_size;

  MeshContact found[MESH_SLOTS];
  int slot_of[MESH_SLOTS];
  double scratch[MESH_SLOT_HEAD + 16];
  for (int ia = begin; ia < end; ia++) {
    const int i = m.active[ia];
    if (!(mask[i] & groupbit)) continue;
    double *slots = history[i];
    const int b = m.near_start[i], e = m.near_start[i + 1];
    int nused = 0;
    while (nused < nslots && slots[nused * ss] != 0.0) nused++;
    if (b == e && nused == 0) continue;

    const double reach = radius[i] + range;
    const Vec3 p = still ? row(x[i]) : m.to_mesh(x[i]);
    const int nc = (b < e) ? m.mesh.contacts(p, reach, &m.near_tri[b], e - b, found, nslots,
                                             dropped)
                           : 0;

    // match: the pair (contact, slot) with the closest normals first
    int taken = 0;
    for (int ic = 0; ic < nc; ic++) slot_of[ic] = -1;
    for (;;) {
      double best = MATCH_COS;
      int bc = -1, bs = -1;
      for (int ic = 0; ic < nc; ic++) {
        if (slot_of[ic] >= 0) continue;
        for (int s = 0; s < nused; s++) {
          if (taken & (1 << s)) continue;
          const double *sn = &slots[s * ss + 1];
          const double d = found[ic].n.x * sn[0] + found[ic].n.y * sn[1] + found[ic].n.z * sn[2];
          if (d > best) best = d, bc = ic, bs = s;
        }
      }
      if (bc < 0) break;
      slot_of[bc] = bs;
      taken |= 1 << bs;
    }
    // slots no contact took are freed (real steps only)
    if (update) free_untaken_slots(slots, ss, nused, slot_of, nc);

    for (int ic = 0; ic < nc; ic++) {
      const MeshContact &c = found[ic];
      double *slot = nullptr;
      if (slot_of[ic] >= 0) {
        slot = &slots[slot_of[ic] * ss];
      } else if (update && nused < nslots) {
        slot = &slots[nused++ * ss];
        for (int k = 0; k < ss; k++) slot[k] = 0.0;
        slot[0] = 1.0;
      }
      if (!slot) {
        // setup of a new contact: evaluated with a fresh history, not stored
        for (int k = 0; k < ss; k++) scratch[k] = 0.0;
        slot = scratch;
      }
      if (update) {
        slot[1] = c.n.x;
        slot[2] = c.n.y;
        slot[3] = c.n.z;
      }
      const Vec3 n = still ? c.n : m.turn(c.n);
      Vec3 vwall = ZERO;
      if (m.motion == MeshWall::LINEAR) vwall = m.velocity;
      if (m.motion == MeshWall::ROTATE) vwall = cross(wmesh, m.to_lab(c.point) - m.point);
      const Applied on = touch<UNLOAD, ADH, DAMP, TANG>(st, i, 0, slot + MESH_SLOT_HEAD, c.dist, n,
                                                        INFINITY, vwall, wmesh);
      // the mesh receives what the grain loses: angular momentum about the pivot
      const Vec3 lever = row(x[i]) - pivot;
      const Vec3 tq = cross(lever, on.force) + on.torque;
      st.wall_torque[0] -= tq.x;
      st.wall_torque[1] -= tq.y;
      st.wall_torque[2] -= tq.z;
    }
  }
  st.mesh_dropped += dropped;
  step = st;
}

// contacts beyond a grain's slots (the shallowest) are left out; reported
// once from rank 0 with their count (collective, at re-neighbouring)
void FixWallGranLuding::warn_mesh_contacts_dropped()
{
  int local = mesh->dropped, total = 0;
  MPI_Allreduce(&local, &total, 1, MPI_INT, MPI_SUM, world);
  mesh->dropped = 0;
  if (!total || mesh->dropped_warned) return;
  mesh->dropped_warned = 1;
  if (comm->me == 0)
    error->warning(FLERR, "{}: {} mesh contacts left out by step {}: a grain touched more than "
                   "{} surfaces of the mesh at once (the shallowest are left out)", COMMAND,
                   total, update->ntimestep, MESH_SLOTS);
}

/* ----------------------------------------------------------------------
   compile-time kernel selection for the mesh loop (luding_dispatch.h)
------------------------------------------------------------------------- */

namespace LAMMPS_NS {
struct MeshKernelChooser {
  FixWallGranLuding &fix;
  template <int UNLOAD, int ADH, int DAMP, int TANG> void select()
  {
    fix.kernel = &FixWallGranLuding::mesh_apply<UNLOAD, ADH, DAMP, TANG>;
  }
};
}    // namespace LAMMPS_NS

void FixWallGranLuding::choose_mesh_kernel()
{
  const bool damp = coeffs.gamma_n > 0.0 || (coeffs.tangential && coeffs.gamma_t > 0.0) ||
      (coeffs.rolling && coeffs.gamma_r > 0.0) || (coeffs.twisting && coeffs.gamma_o > 0.0);
  MeshKernelChooser chooser{*this};
  dispatch_kernel<false>(coeffs.unloading, coeffs.adhesion, damp,
                         friction_bits(coeffs.tangential, coeffs.rolling, coeffs.twisting),
                         chooser);
}

/* ----------------------------------------------------------------------
   restart files: the number of triangles and the mesh's fingerprint follow
   the wall's head; a restart with another mesh starts the history fresh
------------------------------------------------------------------------- */

int FixWallGranLuding::mesh_restart_length() const
{
  return 3 * sizeof(double);
}

void FixWallGranLuding::write_mesh_restart(FILE *fp) const
{
  const uint64_t fp64 = mesh->mesh.fingerprint();
  const double entry[3] = {(double) mesh->nfacets, (double) (fp64 >> 32),
                           (double) (fp64 & 0xffffffffULL)};
  fwrite(entry, sizeof(double), 3, fp);
}

void FixWallGranLuding::read_mesh_restart(const char *entry)
{
  double stored[3];
  memcpy(stored, entry, sizeof(stored));
  const uint64_t fp64 = mesh->mesh.fingerprint();
  if (stored[0] != (double) mesh->nfacets || stored[1] != (double) (fp64 >> 32) ||
      stored[2] != (double) (fp64 & 0xffffffffULL))
    wall_changed = mesh_changed = 1;
}
