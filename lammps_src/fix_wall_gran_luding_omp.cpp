/* ----------------------------------------------------------------------
   mesocontact: fix wall/gran/luding/omp

   The grains are shared among the threads in contiguous blocks
   (Luding::share()); each thread runs the serial fix's kernel
   (FixWallGranLuding::apply<>()) on its block with its own Step.  A wall
   contact changes only its own grain (force, torque, history, outputs), so
   the threads never write the same row; what they sum (energy, the force
   on each wall surface, the contact count, the virial) is added in thread
   order afterwards, the same numbers for the same thread count.  A region
   keeps its answer to Region::surface() in itself, so its contacts are
   found in a serial pass first (gather_region_contacts()); plane and
   cylinder walls find theirs inside the threads.  A mesh shares the grains
   its near-triangle lists hold (built, with its pose, in step_setup(),
   serially) and finds their contacts inside the threads (the mesh is only
   read there); its torque and the contacts left out are summed like the
   rest.
------------------------------------------------------------------------- */

#include "fix_wall_gran_luding_omp.h"

#include "luding_threads.h"
#include "luding_warnings.h"

#include "atom.h"
#include "comm.h"
#include "utils.h"

#include <vector>

using namespace LAMMPS_NS;
using namespace Luding;

/* ---------------------------------------------------------------------- */

FixWallGranLudingOMP::FixWallGranLudingOMP(LAMMPS *lmp, int narg, char **arg) :
    FixWallGranLuding(lmp, narg, arg), unthreaded_warned(0)
{
}

/* ----------------------------------------------------------------------
   LAMMPS names a fix made through a suffix by the suffixed style, and
   matches the per-grain data of a restart file by that name: keep the
   plain style's name, so that restart files of serial and threaded runs
   carry the wall history into one another (they hold the same data)
------------------------------------------------------------------------- */

void FixWallGranLudingOMP::post_constructor()
{
  FixWallGranLuding::post_constructor();
  delete[] style;
  style = utils::strdup("wall/gran/luding");
}

/* ---------------------------------------------------------------------- */

void FixWallGranLudingOMP::init()
{
  FixWallGranLuding::init();
  if (comm->me == 0)
    utils::logmesg(lmp, "fix wall/gran/luding/omp {}: {} thread(s) per MPI task\n", id,
                   threads_available() ? comm->nthreads : 1);
}

/* ---------------------------------------------------------------------- */

void FixWallGranLudingOMP::post_force(int vflag)
{
  const int nthreads = comm->nthreads;
  if (nthreads > 1 && !threads_available())
    warn_unthreaded(error, comm->me, "fix wall/gran/luding/omp", nthreads, unthreaded_warned);
  if (nthreads <= 1 || !threads_available()) {
    FixWallGranLuding::post_force(vflag);
    return;
  }

  v_init(vflag);
  step_setup();
  if (wallstyle == REGION) gather_region_contacts();

  steps.assign(nthreads, st);
  int used_threads = 1;
  const int rows = kernel_rows();
  auto body = [&](int tid, int n) {
    if (tid == 0) used_threads = n;
    int begin, end;
    share(rows, tid, n, begin, end);
    (this->*kernel)(steps[tid], begin, end);
  };
  in_threads(nthreads, body);
  region_gathered = false;

  // the sums in thread order (st starts from zero, as steps[0] did)
  for (int t = 0; t < used_threads; t++) {
    const Step &part = steps[t];
    st.deep_overlap |= part.deep_overlap;
    st.behind |= part.behind;
    st.energy += part.energy;
    for (int s = 0; s < 2; s++)
      for (int k = 0; k < 3; k++) st.force[s][k] += part.force[s][k];
    for (int k = 0; k < 3; k++) st.wall_torque[k] += part.wall_torque[k];
    st.ncontact += part.ncontact;
    for (int k = 0; k < 6; k++) st.virial[k] += part.virial[k];
    st.mesh_dropped += part.mesh_dropped;
  }
  step_finish();
}
