/* -*- c++ -*- ----------------------------------------------------------
   mesocontact: pair_style gran/luding
   Adhesive elasto-plastic contacts of Singh, Magnanimo & Luding (2014).
   The force law is in luding_contact.h; this class is the LAMMPS plumbing:
   input parsing, mixing, neighbour lists, history, tallies, restarts.
   Its members are defined by job: pair_gran_luding.cpp (the force path:
   compute(), the kernels, single()), pair_gran_luding_setup.cpp (pair_coeff,
   mixing, init, history layout, checks), pair_gran_luding_restart.cpp
   (history hand-over, restart and data files, extract()).
------------------------------------------------------------------------- */

#ifdef PAIR_CLASS
// clang-format off
PairStyle(gran/luding,PairGranLuding);
// clang-format on
#else

#ifndef LMP_PAIR_GRAN_LUDING_H
#define LMP_PAIR_GRAN_LUDING_H

#include "pair.h"

#include "luding_contact.h"

#include <string>
#include <vector>

namespace LAMMPS_NS {

class PairGranLuding : public Pair {
 public:
  PairGranLuding(class LAMMPS *);
  ~PairGranLuding() override;

  void compute(int, int) override;
  void settings(int, char **) override;
  void coeff(int, char **) override;
  void init_style() override;
  double init_one(int, int) override;
  double single(int, int, int, int, double, double, double, double &) override;
  void transfer_history(double *, double *, int, int) override;

  void write_restart(FILE *) override;
  void read_restart(FILE *) override;
  void write_data(FILE *) override;
  void write_data_all(FILE *) override;
  void *extract(const char *, int &) override;
  double memory_usage() override;

  void reinit() override;

  // take the kernel for these template arguments (Luding::dispatch_kernel)
  template <int UNLOAD, int ADH, int DAMP, int TANG> void select();

  // called on every rank by fix GRAN_LUDING_COMPANION: before the history
  // fix writes its restart data, and at the end of a run
  void prepare_history_for_restart();
  void collective_checks();
  void check_radii();
  void check_special_bonds();
  void absorb_adapted_values();

 protected:
  // per type pair, row-major (ntypes+1)^2: the numbers as given in pair_coeff
  // (valid where setflag is set), and the mixed, derived table the kernel reads
  std::vector<Luding::Coeffs> given, table;
  int stride;
  const Luding::Coeffs &coeffs(int itype, int jtype) const { return table[itype * stride + jtype]; }
  // type pairs this style computes (under pair_style hybrid, not all of them)
  std::vector<char> used;
  int first_used;    // index of the first used type pair in table
  bool pair_used(int i, int j) const { return used[i * stride + j] != 0; }
  // unset type pairs that fix adapt changed during this run (mixed again at init)
  std::vector<char> adapted;

  // what the current run needs, decided at init
  int any_adhesion, any_jumpin, any_damping, any_tangential, any_rolling, any_twisting;
  int uniform;    // every type pair has the same coefficients

  // where each contact's values sit in fix neigh/history: dmax always at 0,
  // jump-in's touched flag and the tangential spring xi[3] only when used
  struct HistoryLayout {
    int size, touched, xi, roll, twist;    // slot offsets, -1 if absent
  };
  HistoryLayout layout;
  HistoryLayout layout_restart;    // from a restart file (size 0 if none)
  HistoryLayout needed_layout() const;
  static const char *missing_slot(const HistoryLayout &have, const HistoryLayout &need);

  class FixNeighHistory *fix_history;
  std::string history_id;    // ID of the fix NEIGH_HISTORY that keeps our history
  std::string companion_id() const { return history_id + "_COMPANION"; }

  // largest radii per type, for the cutoff (as gran/hooke/history does)
  std::vector<double> maxrad_dynamic, maxrad_frozen;

  // per-type-pair arrays handed out by extract(), one per coefficient
  std::vector<double **> extracted;

  // what interact() needs of the current step (step_setup()), and where a
  // share of the neighbour list puts its forces and tallies: LAMMPS's arrays,
  // or one thread's buffers (pair_gran_luding_omp.cpp)
  struct Step {
    bool update_history;
    int hs, touched_slot, xi_slot, roll_slot, twist_slot, nlocal, newton_pair, deep_overlap;
    double dt;
    // per-atom arrays as flat rows of 3 (LAMMPS allocates them contiguously):
    // atom i at [3 i], one dependent load less than v[i][k]
    const double *v, *omega;
    double *f, *torque;
    // tallies (ev_tally_xyz's rules): global sums, and per-atom rows of 1 and 6
    double eng_vdwl, virial[6];
    double *eatom, *vatom;
    // the neighbour list's rows in the order the kernel runs them (ilist;
    // the /omp style reorders them)
    const int *rows;
  };
  Step step_setup();
  void step_finish(const Step &);

  // kernel chosen once per run, [evflag]: the neighbour rows st.rows[begin, end)
  typedef void (PairGranLuding::*Kernel)(Step &, int begin, int end);
  Kernel kernel[2];
  template <int UNLOAD, int ADH, int DAMP, int TANG, int EVFLAG>
  void eval(Step &, int begin, int end);
  template <int UNLOAD, int ADH, int DAMP, int TANG, int EVFLAG>
  void interact(Step &, const Luding::Coeffs &, int i, int j, double radi, double radj,
                double delx, double dely, double delz, double rsq, double *history);
  void tally(Step &, int i, int j, double energy, const Luding::Vec3 &force, double delx,
             double dely, double delz) const;
  void choose_kernel();
  void clear_resistance_springs(double *history) const;

  int overlap_warned, deep_seen, dt_warned;
  int freeze_group_bit;    // grains held by fix freeze
  int inserting;           // a fix pour or fix deposit may bring grains of new types
  int timestep_pending;    // some type had no grains at the last time-step check
  int radii_may_grow;      // a fix adapt may change radii during the run
  int sub_style_special;   // bonded grains under pair_style hybrid: check at compute()
  int grown_warned;
  void allocate();
  void mix_and_derive();
  void find_max_radii();
  void largest_radii_present(std::vector<double> &dynamic, std::vector<double> &frozen) const;
  void check_timestep();
  void create_history_fix();
  std::string coeff_string(int i, int j) const;
  int history_index(int i, int j);
};

}    // namespace LAMMPS_NS

#endif
#endif
