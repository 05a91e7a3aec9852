/* ----------------------------------------------------------------------
   mesocontact: fix wall/gran/luding, what is kept per grain and reported:
   the per-grain history (grow, copy, exchange, restart files), the global
   scalar and vector, memory_usage()
------------------------------------------------------------------------- */

#include "fix_wall_gran_luding.h"
#include "fix_wall_gran_luding_internal.h"

#include "atom.h"
#include "comm.h"
#include "memory.h"
#include "region.h"

#include <cstring>
#include <mpi.h>

using namespace LAMMPS_NS;
using namespace WallGranLuding;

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
  if (!region_changed && (int) stored[0] >= 4 && (int) stored[1] == nslots &&
      (int) stored[2] == slot_size && (int) stored[3] == layout_code()) {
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
  // a mark, the wiggle origin and the wall style, then (a region) the region's motion
  int len = 3 * sizeof(double);
  if (region) region->length_restart_string(len);
  fwrite(&len, sizeof(int), 1, fp);
  const double head[3] = {RESTART_MARK, (double) time_origin, (double) wallstyle};
  fwrite(head, sizeof(double), 3, fp);
  if (region) region->write_restart(fp);
}

void FixWallGranLuding::restart(char *buf)
{
  double first;
  memcpy(&first, buf, sizeof(double));
  if (first != RESTART_MARK) {
    // an entry of an earlier version: the wiggle origin alone (8 bytes for a
    // plane, a region's state after it); reading no further is safe, and a
    // region wall then starts with a fresh history and motion
    time_origin = (bigint) first;
    if (region) region_changed = region_motion_reset = 1;
    return;
  }
  double head[2];
  memcpy(head, buf + sizeof(double), 2 * sizeof(double));
  time_origin = (bigint) head[0];
  // a region reads its motion only from an entry a region wall wrote; the
  // per-grain history (kept per face) only from one of the same region
  if (region) {
    const int start = 3 * sizeof(double);
    int n = start;
    if ((int) head[1] != REGION || !same_region_as_stored(buf + start)) region_changed = 1;
    if ((int) head[1] != REGION || !region->restart(buf, n)) region_motion_reset = 1;
  }
}

/* ----------------------------------------------------------------------
   the ID and style of the region that wrote a restart entry, in the layout
   of Region::write_restart() (for the one LAMMPS version we build against):
   int length, ID, int length, style, then its motion
------------------------------------------------------------------------- */

bool FixWallGranLuding::same_region_as_stored(const char *entry) const
{
  int size;
  memcpy(&size, entry, sizeof(int));
  entry += sizeof(int);
  if (size <= 0 || strcmp(entry, region->id) != 0) return false;
  entry += size;
  memcpy(&size, entry, sizeof(int));
  entry += sizeof(int);
  return size > 0 && strcmp(entry, region->style) == 0;
}

double FixWallGranLuding::memory_usage()
{
  double bytes = (double) atom->nmax * nslots * slot_size * sizeof(double);
  if (contacts_flag) bytes += (double) atom->nmax * NCONTACT_COLS * sizeof(double);
  bytes += (double) behind_mark.capacity();
  return bytes;
}
