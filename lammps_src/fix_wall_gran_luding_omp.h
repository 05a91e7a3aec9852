/* -*- c++ -*- ----------------------------------------------------------
   mesocontact: fix wall/gran/luding/omp
   fix wall/gran/luding with its loop over grains shared among threads,
   picked up by -sf omp / suffix omp with package omp N like LAMMPS's own
   /omp styles; the same syntax, history and numbers.  The thread count is
   comm->nthreads, which package omp sets (1 without it: the serial loop).
------------------------------------------------------------------------- */

#ifdef FIX_CLASS
// clang-format off
FixStyle(wall/gran/luding/omp,FixWallGranLudingOMP);
// clang-format on
#else

#ifndef LMP_FIX_WALL_GRAN_LUDING_OMP_H
#define LMP_FIX_WALL_GRAN_LUDING_OMP_H

#include "fix_wall_gran_luding.h"

#include <vector>

namespace LAMMPS_NS {

class FixWallGranLudingOMP : public FixWallGranLuding {
 public:
  FixWallGranLudingOMP(class LAMMPS *, int, char **);
  void post_constructor() override;
  void init() override;
  void post_force(int) override;

 protected:
  int unthreaded_warned;
  std::vector<Step> steps;    // one per thread, kept between steps
};

}    // namespace LAMMPS_NS

#endif
#endif
