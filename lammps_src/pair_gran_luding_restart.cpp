/* ----------------------------------------------------------------------
   mesocontact: pair_style gran/luding, what outlives a step: the contact
   history handed between grains and kept for restarts, restart and data
   files, the coefficient arrays of extract(), memory_usage()
------------------------------------------------------------------------- */

#include "pair_gran_luding.h"

#include "luding_coeffs.h"
#include "luding_lammps_compat.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "fix.h"
#include "neighbor.h"
#include "update.h"
#include "utils.h"

#include <cstring>
#include <mpi.h>

using namespace LAMMPS_NS;
using namespace Luding;

namespace {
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
}    // namespace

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
