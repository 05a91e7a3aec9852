/* -*- c++ -*- ----------------------------------------------------------
   mesocontact: the messages gran/luding and fix wall/gran/luding share,
   worded once: the two warnings (docs/model.md sec. 14), an unsafe time
   step and an overlap deeper than the model is meant for, each reported
   once from rank 0, and the error for a grain without a radius.
------------------------------------------------------------------------- */

#ifndef LMP_LUDING_WARNINGS_H
#define LMP_LUDING_WARNINGS_H

#include "luding_coeffs.h"
#include "luding_threads.h"

#include "error.h"

#include <mpi.h>
#include <string>

namespace LAMMPS_NS {
namespace Luding {

  // warn on rank 0 if dt exceeds UNSAFE_DT_FRACTION of the shortest contact
  // time tmin; `contact` says which contacts tmin is for.  True if it warned.
  inline bool warn_unsafe_timestep(Error *error, int me, const std::string &command,
                                   const std::string &contact, double dt, double tmin)
  {
    if (!(dt > UNSAFE_DT_FRACTION * tmin)) return false;
    if (me == 0)
      error->warning(FLERR,
                     "{}: timestep {:.6g} exceeds 1/20 of the shortest contact time {:.6g} "
                     "({}, damping included); recommended timestep <= {:.6g}",
                     command, dt, tmin, contact, RECOMMENDED_DT_FRACTION * tmin);
    return true;
  }

  // Collective: whether any rank flagged a deep overlap since the last call
  // (the flag is cleared); if so and not yet reported, rank 0 warns once.
  inline void report_deep_overlap(Error *error, MPI_Comm world, int me,
                                  const std::string &what, long step, int &flagged,
                                  int &reported)
  {
    int any = 0;
    MPI_Allreduce(&flagged, &any, 1, MPI_INT, MPI_MAX, world);
    flagged = 0;
    if (!any || reported) return;
    reported = 1;
    if (me == 0)
      error->warning(FLERR,
                     "{} by step {}; the contact model is not meant for such deformations "
                     "(impact too fast or kp too soft for these grains)",
                     what, step);
  }

  // Collective: a grain of zero radius has no contact geometry (a12 = 0).
  // `smallest` is this rank's smallest radius among the grains `command`
  // touches (INFINITY if none); `which` narrows "every grain" in the message.
  inline void require_positive_radii(Error *error, MPI_Comm world, const std::string &command,
                                     const std::string &which, double smallest)
  {
    double all_smallest;
    MPI_Allreduce(&smallest, &all_smallest, 1, MPI_DOUBLE, MPI_MIN, world);
    if (!(all_smallest > 0.0))
      error->all(FLERR, "{}: every grain{} needs a radius > 0, found {} (point particles have "
                 "no contact geometry)", command, which, all_smallest);
  }

  // a /omp style asked for threads it cannot have: say so once, from rank 0
  inline void warn_unthreaded(Error *error, int me, const std::string &command, int nthreads,
                              int &warned)
  {
    if (warned) return;
    warned = 1;
    if (me == 0)
      error->warning(FLERR, "{}: {} threads asked for (package omp), but {}; running on 1 thread",
                     command, nthreads,
                     built_with_openmp() ? "this process has no OpenMP runtime"
                                         : "mesocontact was built without OpenMP");
  }

}    // namespace Luding
}    // namespace LAMMPS_NS

#endif
