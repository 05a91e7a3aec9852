/* ----------------------------------------------------------------------
   mesocontact: pair_style gran/luding/omp

   The neighbour list's rows are shared among the threads (plan(): blocks
   of about equal cost); each thread runs the kernel of the serial style
   (PairGranLuding::eval<>()) on its rows.  So each contact's history, kept
   in its row, is read and written by one thread only.  Rows whose partners
   all belong to the thread's own block write into LAMMPS's arrays; the
   others (partners in another block or ghosts) run after a barrier, threads
   1.. adding into their own buffers, summed into LAMMPS's arrays in thread
   order: no atomics in the loop, the same numbers for the same thread
   count.  Energies and the virial are summed per thread and added in
   thread order too.
------------------------------------------------------------------------- */

#include "pair_gran_luding_omp.h"

#include "luding_warnings.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "luding_lammps_compat.h"
#include "force.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "update.h"
#include "utils.h"

#include <algorithm>
#include <vector>

using namespace LAMMPS_NS;
using namespace Luding;

/* ---------------------------------------------------------------------- */

PairGranLudingOMP::PairGranLudingOMP(LAMMPS *lmp) :
    PairGranLuding(lmp), planned_threads(0), planned_inum(-1), planned_in_setup(false),
    unthreaded_warned(0)
{
}

/* ---------------------------------------------------------------------- */

void PairGranLudingOMP::init_style()
{
  PairGranLuding::init_style();
  planned_inum = -1;    // a new run builds its lists anew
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

  // a plan made in setup knows no contacts yet (setup writes no history)
  if (neighbor->ago == 0 || planned_in_setup || planned_threads != nthreads ||
      planned_inum != list->inum)
    plan(nthreads, nrows);

  steps.assign(nthreads, base);
  Kernel kernel_now = kernel[evflag ? 1 : 0];
  int used_threads = 1;

  auto body = [&](int tid, int n) {
    if (tid == 0) used_threads = n;
    Step &st = steps[tid];
    auto into_buffers = [&]() {
      if (tid == 0) return;
      st.f = forces.of(tid);
      if (any_tangential) st.torque = torques.of(tid);
      if (eflag_atom) st.eatom = atom_energies.of(tid);
      if (vflag_atom) st.vatom = atom_virials.of(tid);
    };
    const std::pair<int, int> *written = shared_atoms.data();
    if (n == nthreads) {
      // 1. the rows that write only the thread's own atoms, into LAMMPS's
      // arrays; 2. the others, threads 1.. into their buffers
      st.rows = plan_rows.data();
      (this->*kernel_now)(st, own_start[tid], own_start[tid + 1]);
      barrier();
      into_buffers();
      (this->*kernel_now)(st, shared_start[tid], shared_start[tid + 1]);
    } else {
      // the runtime gave fewer threads than asked for: every row shared
      into_buffers();
      int begin, end;
      share(list->inum, tid, n, begin, end);
      (this->*kernel_now)(st, begin, end);
      written = nullptr;
    }

    // the buffers into LAMMPS's arrays, each thread a share of the atoms
    // threads 1.. wrote
    barrier();
    const int first = written ? buffered_atoms.first : 0;
    const int last = written ? buffered_atoms.second : nrows;
    if (first >= last) return;
    int begin, end;
    share(last - first, tid, n, begin, end);
    begin += first;
    end += first;
    forces.add_into(base.f, n, begin, end, written);
    if (any_tangential) torques.add_into(base.torque, n, begin, end, written);
    if (eflag_atom) atom_energies.add_into(base.eatom, n, begin, end, written);
    if (vflag_atom) atom_virials.add_into(base.vatom, n, begin, end, written);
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

/* ----------------------------------------------------------------------
   Which thread runs which rows, planned on each neighbour list build.

   The rows are cut into one block per thread of about equal cost (rows of
   equal count differ: a dense bed against a dilute flow above it).  A row
   costs a distance check per neighbour and, per pair in contact at the last
   step, the law: about 10 checks' worth without friction, 24 with it (the
   static chute of BENCHMARKS.md: 3 ns a check, 35 and 80 ns a contact).
   Block t's atoms are its own.  A row whose partners are all the thread's
   own atoms writes into LAMMPS's arrays directly, next to the other threads;
   the rest (partners in another block, or ghosts with newton on), a band
   along the blocks' borders, run after them, shared again by cost, threads
   1.. into their buffers.
------------------------------------------------------------------------- */

void PairGranLudingOMP::plan(int nthreads, int nrows)
{
  const int inum = list->inum;
  const int *ilist = list->ilist;
  const int *numneigh = list->numneigh;
  int **firstneigh = list->firstneigh;
  int **firsttouch = fix_history->firstflag;
  const bigint per_contact = any_tangential ? 24 : 10;

  std::vector<bigint> &cost = row_costs;
  cost.resize(inum);
  bigint total = 0;
  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    const int *touch = firsttouch[i];
    bigint touching = 0;
    for (int jj = 0; jj < numneigh[i]; jj++) touching += touch[jj] != 0;
    cost[ii] = 1 + numneigh[i] + per_contact * touching;
    total += cost[ii];
  }

  // block t: ilist[block[t], block[t + 1])
  std::vector<int> block(nthreads + 1, inum);
  block[0] = 0;
  bigint before = 0;    // the cost of rows [0, ii)
  for (int ii = 0, t = 1; ii < inum && t < nthreads; ii++) {
    while (t < nthreads && before * nthreads >= total * t) block[t++] = ii;
    before += cost[ii];
  }
  owner.assign(atom->nlocal + atom->nghost, -1);
  for (int t = 0; t < nthreads; t++)
    for (int ii = block[t]; ii < block[t + 1]; ii++) owner[ilist[ii]] = t;

  plan_rows.resize(inum);
  own_start.assign(nthreads + 1, 0);
  std::vector<int> &shared = shared_rows;    // as indices into ilist
  shared.clear();
  bigint shared_cost = 0;
  int placed = 0;
  for (int t = 0; t < nthreads; t++) {
    for (int ii = block[t]; ii < block[t + 1]; ii++) {
      const int i = ilist[ii];
      const int *jlist = firstneigh[i];
      bool own = true;
      for (int jj = 0; jj < numneigh[i] && own; jj++) {
        const int j = jlist[jj] & NEIGHMASK;
        own = j >= nrows || owner[j] == t;
      }
      if (own) {
        plan_rows[placed++] = i;
      } else {
        shared.push_back(ii);
        shared_cost += cost[ii];
      }
    }
    own_start[t + 1] = placed;
  }

  // the shared rows after them, cut again by cost; the atoms each share writes
  shared_start.assign(nthreads + 1, inum);
  shared_start[0] = placed;
  shared_atoms.assign(nthreads, {nrows, 0});
  before = 0;
  int t = 0;
  for (int ii : shared) {
    while (t + 1 < nthreads && before * nthreads >= shared_cost * (t + 1))
      shared_start[++t] = placed;
    before += cost[ii];
    const int i = ilist[ii];
    plan_rows[placed++] = i;
    std::pair<int, int> &range = shared_atoms[t];
    range.first = std::min(range.first, i);
    range.second = std::max(range.second, i + 1);
    const int *jlist = firstneigh[i];
    for (int jj = 0; jj < numneigh[i]; jj++) {
      const int j = jlist[jj] & NEIGHMASK;
      if (j >= nrows) continue;    // a ghost with newton off: never written
      range.first = std::min(range.first, j);
      range.second = std::max(range.second, j + 1);
    }
  }
  while (t + 1 < nthreads) shared_start[++t] = placed;
  buffered_atoms = {nrows, 0};
  for (t = 1; t < nthreads; t++) {
    buffered_atoms.first = std::min(buffered_atoms.first, shared_atoms[t].first);
    buffered_atoms.second = std::max(buffered_atoms.second, shared_atoms[t].second);
  }

  planned_threads = nthreads;
  planned_inum = inum;
  planned_in_setup = update->setupflag != 0;
}

/* ---------------------------------------------------------------------- */

double PairGranLudingOMP::memory_usage()
{
  const double per_thread_row = 3.0 + (any_tangential ? 3.0 : 0.0);
  const double plan_bytes = (double) (plan_rows.capacity() + owner.capacity() +
                                      shared_rows.capacity()) * sizeof(int) +
      (double) row_costs.capacity() * sizeof(bigint);
  return PairGranLuding::memory_usage() +
      (double) (comm->nthreads - 1) * atom->nmax * per_thread_row * sizeof(double) + plan_bytes;
}
