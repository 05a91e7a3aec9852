/* ----------------------------------------------------------------------
   mesocontact: fix GRAN_LUDING_COMPANION (fix_luding_companion.h)
------------------------------------------------------------------------- */

#include "fix_luding_companion.h"

#include "comm.h"
#include "pair_gran_luding.h"

#include <cstdio>

using namespace LAMMPS_NS;

FixLudingCompanion::FixLudingCompanion(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), pair(nullptr)
{
  restart_global = 1;
}

void FixLudingCompanion::write_restart(FILE *fp)
{
  if (pair) pair->prepare_history_for_restart();
  // an empty entry: nothing of ours to restore
  if (comm->me == 0) {
    const int size = 0;
    fwrite(&size, sizeof(int), 1, fp);
  }
}

void FixLudingCompanion::post_run()
{
  if (pair) pair->collective_checks();
}
