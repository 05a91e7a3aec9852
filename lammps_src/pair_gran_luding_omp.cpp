/* ----------------------------------------------------------------------
   mesocontact: pair_style gran/luding/omp

   The neighbour list's rows are shared among the threads in contiguous
   blocks (Luding::share()); each thread runs the kernel of the serial
   style (PairGranLuding::eval<>()) on its block.  So each contact's history,
   kept in its row, is read and written by one thread only.  The partner j
   of a contact may belong to another thread's block (or be a ghost): its
   force and torque go into the thread's own buffer, summed into LAMMPS's
   arrays after the loop in thread order, with no atomics in the loop and
   the same numbers for the same thread count.  Energies and the virial are
   summed per thread and added in thread order too.
------------------------------------------------------------------------- */

#include "pair_gran_luding_omp.h"

#include "luding_warnings.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "force.h"
#include "neigh_list.h"
#include "utils.h"

#include <vector>

using namespace LAMMPS_NS;
using namespace Luding;

/* ---------------------------------------------------------------------- */

PairGranLudingOMP::PairGranLudingOMP(LAMMPS *lmp) : PairGranLuding(lmp), unthreaded_warned(0) {}

/* ---------------------------------------------------------------------- */

void PairGranLudingOMP::init_style()
{
  PairGranLuding::init_style();
  if (comm->me == 0)
    utils::logmesg(lmp, "pair gran/luding/omp: {} thread(s) per MPI task\n",
                   threads_available() ? comm->nthreads : 1);
}

/* ---------------------------------------------------------------------- */

void PairGranLudingOMP::compute(int eflag, int vflag)
{
  const int nthreads = comm->nthreads;
  if (nthreads > 1 && !threads_available())
    warn_unthreaded(error, comm->me, "pair gran/luding/omp", nthreads, unthreaded_warned);
  if (nthreads <= 1 || !threads_available()) {
    PairGranLuding::compute(eflag, vflag);
    return;
  }
  ev_init(eflag, vflag);
  if (sub_style_special) check_special_bonds();
  compute_threaded(nthreads);
}

/* ---------------------------------------------------------------------- */

void PairGranLudingOMP::compute_threaded(int nthreads)
{
  const Step base = step_setup();
  const int nall = atom->nlocal + atom->nghost;
  // rows anyone writes: with newton off, forces on ghosts are not applied
  const int nrows = force->newton_pair ? nall : atom->nlocal;
  forces.reserve(nthreads, nall, 3);
  if (any_tangential) torques.reserve(nthreads, nall, 3);
  if (eflag_atom) atom_energies.reserve(nthreads, nall, 1);
  if (vflag_atom) atom_virials.reserve(nthreads, nall, 6);

  steps.assign(nthreads, base);
  Kernel kernel_now = kernel[evflag ? 1 : 0];
  const int inum = list->inum;
  int used_threads = 1;

  auto body = [&](int tid, int n) {
    if (tid == 0) used_threads = n;
    Step &st = steps[tid];
    if (tid > 0) {
      st.f = forces.of(tid);
      if (any_tangential) st.torque = torques.of(tid);
      if (eflag_atom) st.eatom = atom_energies.of(tid);
      if (vflag_atom) st.vatom = atom_virials.of(tid);
    }
    int begin, end;
    share(inum, tid, n, begin, end);
    (this->*kernel_now)(st, begin, end);

    // every thread's contacts are in its buffer: sum them, each thread a
    // block of rows
    barrier();
    share(nrows, tid, n, begin, end);
    forces.add_into(base.f, n, begin, end);
    if (any_tangential) torques.add_into(base.torque, n, begin, end);
    if (eflag_atom) atom_energies.add_into(base.eatom, n, begin, end);
    if (vflag_atom) atom_virials.add_into(base.vatom, n, begin, end);
  };
  in_threads(nthreads, body);

  // the tallies in thread order
  Step total = base;
  for (int t = 0; t < used_threads; t++) {
    total.eng_vdwl += steps[t].eng_vdwl;
    for (int k = 0; k < 6; k++) total.virial[k] += steps[t].virial[k];
    total.deep_overlap |= steps[t].deep_overlap;
  }
  step_finish(total);
}

/* ---------------------------------------------------------------------- */

double PairGranLudingOMP::memory_usage()
{
  const double per_thread_row = 3.0 + (any_tangential ? 3.0 : 0.0);
  return PairGranLuding::memory_usage() +
      (double) (comm->nthreads - 1) * atom->nmax * per_thread_row * sizeof(double);
}
