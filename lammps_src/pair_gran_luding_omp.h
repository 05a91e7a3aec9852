/* -*- c++ -*- ----------------------------------------------------------
   mesocontact: pair_style gran/luding/omp
   pair gran/luding with its neighbour loop shared among threads, picked up
   by -sf omp / suffix omp with package omp N like LAMMPS's own /omp styles.
   The same syntax, history and numbers (to round-off: forces on a grain are
   summed in another order); the thread count is comm->nthreads, which
   package omp sets (1 without it: the serial loop).
------------------------------------------------------------------------- */

#ifdef PAIR_CLASS
// clang-format off
PairStyle(gran/luding/omp,PairGranLudingOMP);
// clang-format on
#else

#ifndef LMP_PAIR_GRAN_LUDING_OMP_H
#define LMP_PAIR_GRAN_LUDING_OMP_H

#include "pair_gran_luding.h"

#include "luding_threads.h"

#include <vector>

namespace LAMMPS_NS {

class PairGranLudingOMP : public PairGranLuding {
 public:
  PairGranLudingOMP(class LAMMPS *);

  void compute(int, int) override;
  void init_style() override;
  double memory_usage() override;

 protected:
  // threads 1.. add forces, torques and per-atom tallies here (thread 0
  // into LAMMPS's arrays)
  Luding::RowBuffers forces, torques, atom_energies, atom_virials;
  std::vector<Step> steps;    // one per thread, kept between steps

  // the rows in the order the threads run them (plan()): thread t's own
  // rows at [own_start[t], own_start[t + 1]), its shared ones at
  // [shared_start[t], shared_start[t + 1]), which write only atoms in
  // shared_atoms[t] = [first, last)
  std::vector<int> plan_rows, own_start, shared_start;
  std::vector<std::pair<int, int>> shared_atoms;
  std::pair<int, int> buffered_atoms;    // what threads 1.. wrote: their union
  std::vector<int> owner, shared_rows;    // scratch of plan()
  std::vector<bigint> row_costs;
  int planned_threads, planned_inum;
  bool planned_in_setup;

  int unthreaded_warned;
  void compute_threaded(int nthreads);
  void plan(int nthreads, int nrows);
};

}    // namespace LAMMPS_NS

#endif
#endif
