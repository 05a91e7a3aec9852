/* ----------------------------------------------------------------------
   mesocontact: pair_style gran/luding, the setup of a run
   pair_coeff, mixing and derived constants, init_style(), neighbour cutoffs,
   the contact-history layout and its fix, the time-step and radius checks
------------------------------------------------------------------------- */

#include "pair_gran_luding.h"

#include "luding_coeffs.h"
#include "luding_warnings.h"
#include "fix_luding_companion.h"
#include "luding_lammps_compat.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "fix.h"
#include "force.h"
#include "memory.h"
#include "modify.h"
#include "neighbor.h"
#include "update.h"
#include "utils.h"

#include <cmath>
#include <cstring>
#include <limits>
#include <mpi.h>

using namespace LAMMPS_NS;
using namespace Luding;

/* ---------------------------------------------------------------------- */

void PairGranLuding::allocate()
{
  allocated = 1;
  const int n = atom->ntypes;
  stride = n + 1;

  memory->create(setflag, n + 1, n + 1, "pair:setflag");
  for (int i = 1; i <= n; i++)
    for (int j = i; j <= n; j++) setflag[i][j] = 0;
  memory->create(cutsq, n + 1, n + 1, "pair:cutsq");

  given.assign((size_t) stride * stride, Coeffs());
  table.assign((size_t) stride * stride, Coeffs());
  extracted.assign(NFIELDS, nullptr);
  for (int k = 0; k < NFIELDS; k++) {
    memory->create(extracted[k], n + 1, n + 1, "pair:coeff");
    for (int i = 0; i <= n; i++)
      for (int j = 0; j <= n; j++) extracted[k][i][j] = 0.0;
  }
  maxrad_dynamic.assign(n + 1, 0.0);
  maxrad_frozen.assign(n + 1, 0.0);
}

/* ---------------------------------------------------------------------- */

void PairGranLuding::settings(int narg, char **arg)
{
  if (narg > 0)
    error->all(FLERR,
               "pair_style gran/luding takes no arguments (got '{}'); contact parameters go in "
               "pair_coeff I J k1 kp kc phi_f [keywords]",
               arg[0]);
}

/* ----------------------------------------------------------------------
   pair_coeff I J <the coefficient words of luding_coeffs.h>
------------------------------------------------------------------------- */

void PairGranLuding::coeff(int narg, char **arg)
{
  if (!allocated) allocate();

  int ilo, ihi, jlo, jhi;
  if (narg < 2)
    error->all(FLERR, "pair_coeff gran/luding: expected I J k1 kp kc phi_f [keywords]");
  utils::bounds(FLERR, arg[0], 1, atom->ntypes, ilo, ihi, error);
  utils::bounds(FLERR, arg[1], 1, atom->ntypes, jlo, jhi, error);

  const Coeffs c = Luding::parse_coeffs(error, "pair_coeff gran/luding",
                                        "after the two atom types", narg - 2, arg + 2);

  int count = 0;
  for (int i = ilo; i <= ihi; i++) {
    for (int j = MAX(jlo, i); j <= jhi; j++) {
      given[i * stride + j] = c;
      setflag[i][j] = 1;
      count++;
    }
  }
  if (count == 0) error->all(FLERR, "pair_coeff gran/luding: no type pair in {} {}", arg[0], arg[1]);
}

/* ----------------------------------------------------------------------
   mix unset I != J pairs (docs/model.md sec. 2.2) and derive the kernel table
------------------------------------------------------------------------- */

void PairGranLuding::mix_and_derive()
{
  const int n = atom->ntypes;
  any_adhesion = any_jumpin = any_damping = any_tangential = any_rolling = any_twisting = 0;
  used.assign((size_t) stride * stride, 0);
  const bool sub_style = force->pair && force->pair != this && force->pair->setflag;

  for (int i = 1; i <= n; i++) {
    for (int j = i; j <= n; j++) {
      // under pair_style hybrid a type pair may belong to another style:
      // ours when set here, or when hybrid leaves it unset and mixes it
      // from I I and J J, both set here
      const bool assigned_elsewhere = sub_style && force->pair->setflag[i][j];
      if (!setflag[i][j] && !(setflag[i][i] && setflag[j][j] && !assigned_elsewhere)) {
        Coeffs none = Coeffs();
        derive(none);
        table[i * stride + j] = table[j * stride + i] = none;
        continue;
      }
      used[i * stride + j] = used[j * stride + i] = 1;
      Coeffs c;
      if (setflag[i][j] || adapted[i * stride + j]) {
        c = given[i * stride + j];
      } else {
        const Coeffs &a = given[i * stride + i];
        const Coeffs &b = given[j * stride + j];
        auto must_agree = [&](int ma, int mb, const char *what, const char *na, const char *nb) {
          if (ma != mb)
            error->all(FLERR,
                       "pair gran/luding: types {} and {} use different {} ({} and {}) and "
                       "cannot be mixed; set 'pair_coeff {} {} ...' explicitly",
                       i, j, what, na, nb, i, j);
        };
        must_agree(a.unloading, b.unloading, "unloading rules", unloading_name(a.unloading),
                   unloading_name(b.unloading));
        must_agree(a.adhesion, b.adhesion, "adhesion modes", adhesion_name(a.adhesion),
                   adhesion_name(b.adhesion));
        must_agree(a.tangential, b.tangential, "tangential settings",
                   a.tangential ? "tangential" : "none", b.tangential ? "tangential" : "none");
        must_agree(a.rolling, b.rolling, "rolling settings", a.rolling ? "rolling" : "none",
                   b.rolling ? "rolling" : "none");
        must_agree(a.twisting, b.twisting, "twisting settings", a.twisting ? "twisting" : "none",
                   b.twisting ? "twisting" : "none");
        c = a;
        for (const Field &fld : FIELDS) c.*fld.member = mix(fld.mixing, a.*fld.member, b.*fld.member);
      }
      derive(c);
      table[i * stride + j] = table[j * stride + i] = c;
      for (int k = 0; k < NFIELDS; k++)
        extracted[k][i][j] = extracted[k][j][i] = c.*FIELDS[k].member;

      if (c.adhesion != NONE) any_adhesion = 1;
      if (c.adhesion == JUMPIN) any_jumpin = 1;
      // one flag for every viscous term: normal, tangential, rolling, twisting
      if (c.gamma_n > 0.0 || (c.tangential && c.gamma_t > 0.0) ||
          (c.rolling && c.gamma_r > 0.0) || (c.twisting && c.gamma_o > 0.0))
        any_damping = 1;
      if (c.tangential) any_tangential = 1;
      if (c.rolling) any_rolling = 1;
      if (c.twisting) any_twisting = 1;
    }
  }

  // one set of coefficients for every pair this style computes?
  first_used = -1;
  for (int k = 0; k < stride * stride && first_used < 0; k++)
    if (used[k]) first_used = k;
  uniform = (first_used >= 0);
  const Coeffs &first = table[first_used >= 0 ? first_used : 0];
  for (int i = 1; i <= n; i++)
    for (int j = i; j <= n; j++) {
      if (!pair_used(i, j)) continue;
      const Coeffs &c = table[i * stride + j];
      for (const Field &fld : FIELDS)
        if (c.*fld.member != first.*fld.member) uniform = 0;
      if (c.unloading != first.unloading || c.adhesion != first.adhesion ||
          c.tangential != first.tangential || c.rolling != first.rolling ||
          c.twisting != first.twisting)
        uniform = 0;
    }
}

/* ---------------------------------------------------------------------- */

void PairGranLuding::init_style()
{
  if (!atom->radius_flag || !atom->rmass_flag)
    error->all(FLERR, "pair gran/luding requires per-atom radius and rmass (use atom_style sphere)");
  if (!atom->tag_enable)
    error->all(FLERR, "pair gran/luding requires atom IDs to keep contact history "
               "(do not use atom_modify id no)");
  if (comm->ghost_velocity == 0)
    error->all(FLERR, "pair gran/luding requires ghost atoms to store velocities: add "
               "'comm_modify vel yes' to the input");

  adapted.assign((size_t) stride * stride, 0);    // each run mixes unset pairs afresh
  mix_and_derive();
  // under hybrid this style's special factors are in place only in compute()
  sub_style_special = atom->molecular != Atom::ATOMIC && force->pair != this;
  if (!sub_style_special) check_special_bonds();

  // under hybrid only the types this style computes need a radius
  std::vector<char> type_used(atom->ntypes + 1, 0);
  for (int i = 1; i <= atom->ntypes; i++)
    for (int j = 1; j <= atom->ntypes; j++)
      if (pair_used(i, j)) type_used[i] = 1;
  double smallest = INFINITY;
  for (int i = 0; i < atom->nlocal; i++)
    if (type_used[atom->type[i]]) smallest = MIN(smallest, atom->radius[i]);
  require_positive_radii(error, world, "pair gran/luding", "", smallest);
  if (any_tangential && (!atom->omega_flag || !atom->torque_flag))
    error->all(FLERR, "pair gran/luding: tangential friction requires per-atom omega and torque "
               "(use atom_style sphere)");

  // beyond-contact adhesion needs pairs up to a_i + a_j + |delta_a|: a
  // type-based list (a size list only holds pairs within a_i + a_j + skin)
  // whose history fix neigh/history keeps beyond contact
  beyond_contact = any_adhesion;
  int flags = NeighConst::REQ_HISTORY;
  if (!any_adhesion) flags |= NeighConst::REQ_SIZE;
  neighbor->add_request(this, flags);

  create_history_fix();
  choose_kernel();
  find_max_radii();
  inserting = !modify->get_fix_by_style("^pour").empty() ||
      !modify->get_fix_by_style("^deposit").empty();
  radii_may_grow = !modify->get_fix_by_style("^adapt").empty();
  grown_warned = 0;
  dt_warned = overlap_warned = 0;
  deep_seen = 0;
  // at the start of a run, not in the system init of write_restart or write_data
  if (update->whichflag != 0) check_timestep();
}

/* ----------------------------------------------------------------------
   largest radius per type, of grains present and announced by pour/deposit
------------------------------------------------------------------------- */

void PairGranLuding::find_max_radii()
{
  freeze_group_bit = 0;
  for (auto *ifix : modify->get_fix_by_style("^freeze")) freeze_group_bit |= ifix->groupbit;

  largest_radii_present(maxrad_dynamic, maxrad_frozen);
  for (int i = 1; i <= atom->ntypes; i++) {
    for (const char *inserter : {"^pour", "^deposit"}) {
      for (auto *ifix : modify->get_fix_by_style(inserter)) {
        int itype = i;
        auto *maxrad = (double *) ifix->extract("radius", itype);
        if (maxrad && *maxrad > maxrad_dynamic[i]) maxrad_dynamic[i] = *maxrad;
      }
    }
  }
}

/* ----------------------------------------------------------------------
   collective: the largest radius per type of the grains present, mobile
   and held by fix freeze (freeze_group_bit) apart
------------------------------------------------------------------------- */

void PairGranLuding::largest_radii_present(std::vector<double> &dynamic,
                                           std::vector<double> &frozen) const
{
  const int n = atom->ntypes;
  std::vector<double> local(2 * (n + 1), 0.0), all(2 * (n + 1));
  for (int i = 0; i < atom->nlocal; i++) {
    const int t = atom->type[i];
    double &slot = (atom->mask[i] & freeze_group_bit) ? local[n + 1 + t] : local[t];
    slot = MAX(slot, atom->radius[i]);
  }
  MPI_Allreduce(local.data(), all.data(), 2 * (n + 1), MPI_DOUBLE, MPI_MAX, world);
  dynamic.assign(all.begin(), all.begin() + n + 1);
  frozen.assign(all.begin() + n + 1, all.end());
}

/* ----------------------------------------------------------------------
   fix NEIGH_HISTORY with 1 value per contact (dmax), +1 with jump-in
   adhesion (touched), +3 with friction (xi), +3 with rolling (xi_r), +1
   with twisting (xi_o) resistance; its ID is stable so restarts find it
------------------------------------------------------------------------- */

PairGranLuding::HistoryLayout PairGranLuding::needed_layout() const
{
  HistoryLayout need{1, -1, -1, -1, -1};
  if (any_jumpin) need.touched = need.size++;
  if (any_tangential) {
    need.xi = need.size;
    need.size += 3;
  }
  if (any_rolling) {
    need.roll = need.size;
    need.size += 3;
  }
  if (any_twisting) need.twist = need.size++;
  return need;
}

// a slot the coefficients need that the layout does not have: "jump-in",
// "tangential", or nullptr if none is missing
const char *PairGranLuding::missing_slot(const HistoryLayout &have, const HistoryLayout &need)
{
  if (need.touched >= 0 && have.touched < 0) return "jump-in";
  if (need.xi >= 0 && have.xi < 0) return "tangential";
  if (need.roll >= 0 && have.roll < 0) return "rolling";
  if (need.twist >= 0 && have.twist < 0) return "twisting";
  return nullptr;
}

void PairGranLuding::create_history_fix()
{
  HistoryLayout need = needed_layout();
  if (layout_restart.size > 0) {
    // the stored layout decides what the restarted history means
    if (const char *missing = missing_slot(layout_restart, need))
      error->all(FLERR,
                 "pair gran/luding: the restart file keeps no {} history, which these pair "
                 "coefficients need; start such runs from a data file instead",
                 missing);
    need = layout_restart;
  }

  // the restart's layout holds for the history it brought, i.e. for the
  // first run after read_restart only
  layout_restart.size = 0;

  const std::string &id = history_id;
  const std::string cmd = fmt::format("{} all NEIGH_HISTORY {}", id, need.size);
  if (fix_history == nullptr) {
    auto *companion = static_cast<FixLudingCompanion *>(modify->replace_fix(
        companion_id() + "_DUMMY", companion_id() + " all GRAN_LUDING_COMPANION", 0));
    companion->pair = this;
    modify->replace_fix(history_id + "_DUMMY", cmd, 0);
    layout = need;
  } else if (missing_slot(layout, need)) {
    // pair_coeff switched jump-in or friction on between runs: the layout
    // grows.  LAMMPS replaces a fix only under a new ID: go through a
    // placeholder so that the history fix keeps its ID and its place
    modify->replace_fix(id, id + "_DUMMY all DUMMY", 0);
    modify->replace_fix(id + "_DUMMY", cmd, 0);
    layout = need;
    if (comm->me == 0)
      error->warning(FLERR, "pair gran/luding: jump-in adhesion, friction, rolling or twisting "
                     "resistance was switched on between runs; contact history was reset");
  }

  Fix *fix = modify->get_fix_by_id(id);
  if (!fix || strcmp(fix->style, "NEIGH_HISTORY") != 0)
    error->all(FLERR, "pair gran/luding: could not find its history fix {}", id);
  fix_history = static_cast<FixNeighHistory *>(fix);
  fix_history->pair = this;
}

/* ----------------------------------------------------------------------
   warn (once per run, rank 0) when dt is unsafe for the stiffest branch of
   the lightest grains: Luding::shortest_contact_time() (luding_coeffs.h)
   with mr = m_i m_j / (m_i + m_j) between mobile grains and mr = m_i
   against a frozen one.  Types without grains yet (fix pour, fix deposit)
   are checked when their first grains arrive (collective_checks()).
------------------------------------------------------------------------- */

void PairGranLuding::check_timestep()
{
  const int n = atom->ntypes;
  const double none = std::numeric_limits<double>::max();
  // per type: the lightest mobile grain, and (as 1 - x) whether any is frozen
  std::vector<double> local(2 * (n + 1), none), all(2 * (n + 1));
  std::vector<int> count(n + 1, 0), mobile_count(n + 1, 0);
  for (int i = 0; i < atom->nlocal; i++) {
    const int t = atom->type[i];
    if (atom->mask[i] & freeze_group_bit) {
      local[n + 1 + t] = 0.0;
    } else {
      local[t] = MIN(local[t], atom->rmass[i]);
      count[t]++;
    }
  }
  MPI_Allreduce(local.data(), all.data(), 2 * (n + 1), MPI_DOUBLE, MPI_MIN, world);
  MPI_Allreduce(count.data(), mobile_count.data(), n + 1, MPI_INT, MPI_SUM, world);
  const double *lightest = all.data();
  auto frozen = [&](int t) { return all[n + 1 + t] == 0.0; };
  auto mobile = [&](int t) { return lightest[t] != none; };
  // two mobile grains of one type can meet only if the type has two
  auto pair_of_mobiles = [&](int i, int j) {
    return mobile(i) && mobile(j) && (i != j || mobile_count[i] > 1 || inserting);
  };

  double tmin = none;
  timestep_pending = 0;
  for (int i = 1; i <= n; i++) {
    if (!mobile(i) && !frozen(i)) timestep_pending = inserting;
    for (int j = i; j <= n; j++) {
      if (!pair_used(i, j)) continue;
      const Coeffs &c = coeffs(i, j);
      const double mi = lightest[i], mj = lightest[j];
      if (pair_of_mobiles(i, j)) tmin = MIN(tmin, shortest_contact_time(c, mi * mj / (mi + mj)));
      if (mobile(i) && frozen(j)) tmin = MIN(tmin, shortest_contact_time(c, mi));
      if (frozen(i) && mobile(j)) tmin = MIN(tmin, shortest_contact_time(c, mj));
    }
  }
  if (tmin == none || dt_warned) return;
  dt_warned = warn_unsafe_timestep(error, comm->me, "pair gran/luding",
                                   "stiffest branch, lightest grains", update->dt, tmin);
}

/* ----------------------------------------------------------------------
   on every rank, on re-neighbouring steps and at the end of a run (one
   reduction, not one every step): report a deep overlap flagged on any rank
   once, from rank 0; check the time step for grains that have arrived
------------------------------------------------------------------------- */

void PairGranLuding::collective_checks()
{
  report_deep_overlap(error, world, comm->me,
                      "pair gran/luding: an overlap exceeds half the smaller grain radius",
                      (long) update->ntimestep, deep_seen, overlap_warned);
  if (timestep_pending && !dt_warned) check_timestep();
  if (radii_may_grow && !grown_warned) check_radii();
}

/* ----------------------------------------------------------------------
   the neighbour cutoff of each type pair was built from the largest radii
   at the start of the run: a grain grown past them (fix adapt diameter)
   can miss contacts, with adhesion (a type-based list) as soon as it grows,
   without (a size list) once it has eaten half the skin
------------------------------------------------------------------------- */

void PairGranLuding::check_special_bonds()
{
  // bonded grains (special_bonds): a partner either touches or does not; a
  // fraction of a hysteretic contact force has no meaning.  Under hybrid the
  // factors of this sub-style are in force->special_lj only during compute()
  if (atom->molecular == Atom::ATOMIC) return;
  for (int k = 1; k <= 3; k++)
    if (force->special_lj[k] != 0.0 && force->special_lj[k] != 1.0)
      error->all(FLERR, "pair gran/luding: special_bonds lj factor {} ({}) must be 0 (bonded "
                 "grains do not touch) or 1 (they touch like any pair)", k, force->special_lj[k]);
}

void PairGranLuding::check_radii()
{
  std::vector<double> dynamic, frozen;
  largest_radii_present(dynamic, frozen);
  const double slack = beyond_contact ? 0.0 : 0.5 * neighbor->skin;
  for (int t = 1; t <= atom->ntypes; t++) {
    // mobile and frozen grains enter different cutoffs (init_one)
    const bool mobile_grew = dynamic[t] > maxrad_dynamic[t] + slack;
    const double built = mobile_grew ? maxrad_dynamic[t] : maxrad_frozen[t];
    const double now = mobile_grew ? dynamic[t] : frozen[t];
    if (now > built + slack) {
      grown_warned = 1;
      if (comm->me == 0)
        error->warning(FLERR,
                       "pair gran/luding: grains of type {} grew to radius {:.6g}, past the {:.6g} "
                       "the neighbour cutoff was built for at the start of the run: contacts "
                       "may be missed; grow them in shorter runs (each run rebuilds the cutoff)",
                       t, now, built);
      return;
    }
  }
}

/* ---------------------------------------------------------------------- */

double PairGranLuding::init_one(int i, int j)
{
  // hybrid re-initialises its sub-styles for fix adapt through init_one alone
  if (force->pair != this) absorb_adapted_values();

  // cutoff = sum of the largest radii of the two types, for dynamic/dynamic
  // and dynamic/frozen pairs (not frozen/frozen), plus the adhesion range
  double cutoff = maxrad_dynamic[i] + maxrad_dynamic[j];
  cutoff = MAX(cutoff, maxrad_frozen[i] + maxrad_dynamic[j]);
  cutoff = MAX(cutoff, maxrad_dynamic[i] + maxrad_frozen[j]);

  // two types of frozen grains only never interact: no neighbours at all
  if (maxrad_dynamic[i] == 0.0 && maxrad_dynamic[j] == 0.0 &&
      (maxrad_frozen[i] > 0.0 || maxrad_frozen[j] > 0.0))
    return 0.0;

  // no grains of these types yet (e.g. a later fix pour): use the largest
  // radius of any type, since a zero cutoff would break neighbour binning
  if (cutoff == 0.0) {
    double maxrad = 0.0;
    for (int k = 1; k <= atom->ntypes; k++)
      maxrad = MAX(maxrad, MAX(maxrad_dynamic[k], maxrad_frozen[k]));
    cutoff = 2.0 * maxrad;
  }
  return cutoff + coeffs(i, j).range;
}

/* ----------------------------------------------------------------------
   fix adapt wrote new values into arrays that extract() handed out: take
   them as the coefficients of their type pairs (an unset pair keeps being
   mixed unless adapted itself), check them with the pair_coeff rules, and
   derive the kernel table again; the contact history is kept
------------------------------------------------------------------------- */

void PairGranLuding::reinit()
{
  absorb_adapted_values();
  Pair::reinit();    // cutoffs, unchanged: the adhesion range is fixed
}

/* ----------------------------------------------------------------------
   take the values fix adapt wrote into the extract() arrays: validated by
   the pair_coeff rules, then mixed and dispatched again.  Called by
   reinit() and, since pair_style hybrid re-initialises its sub-styles
   through init_one() only, by init_one(); a no-op when nothing changed
------------------------------------------------------------------------- */

void PairGranLuding::absorb_adapted_values()
{
  bool any_change = false;
  const char *command = "fix adapt on pair gran/luding";
  const int n = atom->ntypes;
  for (int i = 1; i <= n; i++) {
    for (int j = i; j <= n; j++) {
      if (!pair_used(i, j)) continue;
      const Coeffs &now = table[i * stride + j];
      Coeffs c = (setflag[i][j] || adapted[i * stride + j]) ? given[i * stride + j] : now;
      bool changed = false;
      for (int k = 0; k < NFIELDS; k++) {
        const double value = extracted[k][i][j];
        if (value == now.*FIELDS[k].member) continue;
        const std::string name = FIELDS[k].name;
        if (name == "fa" || name == "kca")
          error->all(FLERR, "{}: {} of types {} {} cannot change during a run: it sets the "
                     "adhesion range and so the neighbour cutoff", command, name, i, j);
        const struct {
          int on;
          const char *what, *names[3];
        } optional[] = {{c.tangential, "tangential friction", {"kt", "mu", "gamma_t"}},
                        {c.rolling, "rolling resistance", {"kr", "mu_r", "gamma_r"}},
                        {c.twisting, "twisting resistance", {"ko", "mu_o", "gamma_o"}}};
        for (const auto &term : optional)
          for (const char *param : term.names)
            if (!term.on && name == param)
              error->all(FLERR, "{}: types {} {} have no {}, so no {} to adapt", command, i, j,
                         term.what, name);
        c.*FIELDS[k].member = value;
        changed = true;
      }
      if (!changed) continue;
      any_change = true;
      validate_coeffs(error, fmt::format("{} (types {} {})", command, i, j), c);
      // an unset pair keeps its adapted values until the next run's init mixes it
      // again (as LAMMPS's own styles do), without becoming a set pair
      given[i * stride + j] = c;
      if (!setflag[i][j]) adapted[i * stride + j] = 1;
    }
  }
  if (!any_change) return;
  mix_and_derive();
  choose_kernel();
}
