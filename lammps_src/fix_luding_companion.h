/* -*- c++ -*- ----------------------------------------------------------
   mesocontact: the internal companion fix of pair gran/luding (created by
   the pair, never typed by users).  It gives the pair two calls that LAMMPS
   makes only to fixes:

   - write_restart (on every rank, just before fix neigh/history's): between
     runs the write_restart command migrates atoms and rebuilds the ghost
     atoms but not the neighbour lists, and then fix neigh/history copies
     each contact's history from that stale list into the atoms it writes;
     on several MPI ranks contacts with migrated or ghost partners get wrong
     partners.  The pair rebuilds the list and hands it the history first.
   - post_run (on every rank): the pair reports what it flagged during the
     run (deep overlaps) once, from rank 0.
------------------------------------------------------------------------- */

#ifdef FIX_CLASS
// clang-format off
FixStyle(GRAN_LUDING_COMPANION,FixLudingCompanion);
// clang-format on
#else

#ifndef LMP_FIX_LUDING_COMPANION_H
#define LMP_FIX_LUDING_COMPANION_H

#include "fix.h"

namespace LAMMPS_NS {

class FixLudingCompanion : public Fix {
 public:
  FixLudingCompanion(class LAMMPS *, int, char **);
  int setmask() override { return 0; }
  void write_restart(FILE *) override;
  void restart(char *) override {}
  void post_run() override;

  class PairGranLuding *pair;    // set by the pair that created this fix
};

}    // namespace LAMMPS_NS

#endif
#endif
