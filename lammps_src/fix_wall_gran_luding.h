/* -*- c++ -*- ----------------------------------------------------------
   mesocontact: fix wall/gran/luding
   Walls that touch grains with the gran/luding law: a wall is a grain of
   infinite mass and signed curvature radius (docs/model.md sec. 11).  The
   law is in luding_contact.h, the coefficient words in luding_coeffs.h;
   this class is the wall plumbing: geometry, wall motion, per-grain contact
   history, tallies, restarts.  Its members are defined by job:
   fix_wall_gran_luding.cpp (parsing, init, checks, wall motion),
   fix_wall_gran_luding_contact.cpp (the contact path: post_force(), apply<>();
   touch<>() is in fix_wall_gran_luding_touch.h), fix_wall_gran_luding_history.cpp
   (per-grain history, restarts, outputs), fix_wall_gran_luding_mesh.cpp (the
   mesh wall style: its file, motion, near-triangle lists and contacts);
   fix_wall_gran_luding_omp.cpp runs the kernels on threads.
------------------------------------------------------------------------- */

#ifdef FIX_CLASS
// clang-format off
FixStyle(wall/gran/luding,FixWallGranLuding);
// clang-format on
#else

#ifndef LMP_FIX_WALL_GRAN_LUDING_H
#define LMP_FIX_WALL_GRAN_LUDING_H

#include "fix.h"

#include "luding_contact.h"

#include <string>
#include <vector>

namespace LAMMPS_NS {

struct MeshWall;    // the mesh wall style's state (fix_wall_gran_luding_mesh.h)

class FixWallGranLuding : public Fix {
 public:
  FixWallGranLuding(class LAMMPS *, int, char **);
  ~FixWallGranLuding() override;
  int setmask() override;
  void init() override;
  void setup(int) override;
  void post_force(int) override;
  void post_run() override;
  double compute_scalar() override;
  double compute_vector(int) override;
  double memory_usage() override;

  // take the kernel for these template arguments (Luding::dispatch_kernel)
  template <int UNLOAD, int ADH, int DAMP, int TANG> void select();

  void grow_arrays(int) override;
  void copy_arrays(int, int, int) override;
  void set_arrays(int) override;
  int pack_exchange(int, double *) override;
  int unpack_exchange(int, double *) override;
  int pack_restart(int, double *) override;
  void unpack_restart(int, int) override;
  int size_restart(int) override;
  int maxsize_restart() override;
  void write_restart(FILE *) override;
  void restart(char *) override;

 protected:
  Luding::Coeffs coeffs;    // parsed, validated and derived once

  // the wall: planes xplane|yplane|zplane (dim 0, 1, 2), zcylinder, region, mesh
  enum WallStyle { XPLANE = 0, YPLANE = 1, ZPLANE = 2, ZCYLINDER = 3, REGION = 4, MESH = 5 };
  int wallstyle;
  // a plane's lo or hi side: absent (NULL), a number, or v_name
  enum BoundKind { ABSENT, CONSTANT, VARIABLE };
  struct Bound {
    int kind;
    double value;
    std::string var;
    int ivar;
    // a variable's values at the last two steps it was evaluated: its rate is
    // then right also when it reads the system's state (a compute, x[id])
    bigint seen_step[2];
    double seen_value[2];
  };
  static constexpr bigint NOT_SEEN = -(bigint(1) << 62);    // no step is ever this
  // first value of the global restart entry (a wiggle origin is >= 0)
  static constexpr double RESTART_MARK = -3.0;
  Bound bound[2];
  double cylradius;
  std::string region_id;
  class Region *region;
  MeshWall *mesh;    // the mesh wall style (nullptr for the others)

  // wall motion: wiggle (amplitude A, angular frequency) or shear, along axis
  int wiggle, shear, axis;
  double amplitude, period, angular, vshear;
  bigint time_origin;    // wiggle phase origin, kept in restarts

  // per grain: one history slot per wall surface it can touch (lo and hi
  // of planes; one for a cylinder; region->cmax for a region, each slot then
  // led by its surface's ID + 1, 0 if free; a fixed number for a mesh, each
  // led by 1 if used and the contact's normal in the mesh's frame), each
  // dmax [touched] [xi 3] [xi_r 3] [xi_o]
  int hsize, touched_slot, xi_slot, roll_slot, twist_slot;
  int nslots, slot_size;
  double **history;

  int contacts_flag;    // keyword contacts: the per-atom array is filled

  // what the current step needs, set once per post_force() (step_setup()),
  // and what a share of the grains sums up (one per thread in the /omp fix)
  struct Step {
    bool update_history;
    double dt;
    const double *v, *omega, *radius;
    double *f, *torque;
    int evflag;
    int deep_overlap;
    int behind;    // a grain was found behind the wall (behind_wall)
    double energy;
    double force[2][3];    // force the grains exert on wall surface 0 (lo) and 1 (hi)
    double wall_torque[3];    // torque the grains exert on a mesh about its pivot
    int ncontact;
    double virial[6];
    int mesh_dropped;    // mesh contacts beyond a grain's slots (left out)
  };
  Step st;
  void step_setup();
  void step_finish();
  double tally[7];    // the global vector of the last step, summed over ranks
  int tally_reduced;

  // position and velocity of each plane side (lo, hi) this step; the
  // cylinder's translation velocity is side 0's
  double wall_pos[2];
  double side_vel[2][3];
  int deep_seen;    // a deep overlap since the last check (warn_deep_overlap)

  // The kernel: rows [begin, end) of the step's work (kernel_rows(): the
  // local grains; for a mesh, the grains its near-triangle lists hold)
  // against the wall, with the Step their sums go to.  It writes the rows of
  // those grains only (force, torque, history, outputs) and the Step, so
  // that shares of the rows can run on threads at once
  // (fix_wall_gran_luding_omp.cpp).  What writes shared state is done in a
  // serial pass first: a region's contact list (gather_region_contacts()),
  // a mesh's pose and near-triangle lists (prepare_mesh_step()).
  typedef void (FixWallGranLuding::*Kernel)(Step &, int begin, int end);
  int kernel_rows() const;
  Kernel kernel;
  template <int UNLOAD, int ADH, int DAMP, int TANG> void apply(Step &, int begin, int end);
  // what one contact put on the grain: force and torque about its centre
  struct Applied {
    Luding::Vec3 force, torque;
  };
  template <int UNLOAD, int ADH, int DAMP, int TANG>
  Applied touch(Step &, int i, int surface, double *hist, double dist, const Luding::Vec3 &n,
                double radius_w, const Luding::Vec3 &vwall, const Luding::Vec3 &wwall);
  void choose_kernel();

  // the mesh wall style (fix_wall_gran_luding_mesh.cpp)
  friend struct MeshKernelChooser;
  int parse_mesh(int iarg, int narg, char **arg);
  void init_mesh();
  void choose_mesh_kernel();
  template <int UNLOAD, int ADH, int DAMP, int TANG> void mesh_apply(Step &, int begin, int end);
  void prepare_mesh_step();
  void finish_mesh_step();
  int mesh_rows() const;
  void set_mesh_pose();
  void refresh_near_lists();
  void warn_mesh_contacts_dropped();
  int mesh_restart_length() const;
  void write_mesh_restart(FILE *fp) const;
  void read_mesh_restart(const char *entry);

  void set_wall_motion();
  void set_region_velocity_at_setup();
  int layout_code() const;
  double bound_position(const Bound &b, bigint step);
  double value_before(Bound &b, bigint now, double value_now);
  // a region surface within reach of a grain, as its kernel needs it
  struct RegionContact {
    double tag;             // surface ID + 1, as kept in the grain's slot
    double r;               // centre to surface
    double n[3];            // unit normal, wall to grain
    double radius_w;        // curvature radius (inf: flat)
    double vwall[3];        // the region's velocity at the contact point
  };
  int find_region_contacts(int i, double reach, RegionContact *found);
  template <int UNLOAD, int ADH, int DAMP, int TANG>
  void region_contacts(Step &, int i, const RegionContact *found, int nc, int *slot_of_contact);
  // found[first[k] .. first[k + 1]) are grain k's contacts, gathered for a
  // step (the /omp fix) or for one grain (first = null: the serial loop)
  std::vector<RegionContact> gathered;
  std::vector<int> gathered_first;
  bool region_gathered;
  void gather_region_contacts();
  void clear_slot(double *hist);
  void check_timestep();
  void warn_deep_overlap();
  int overlap_warned, restart_layout_mismatch, region_motion_reset;
  int wall_changed;    // the restart's wall history is of another region (ID or style) or mesh
  int mesh_changed;    // ... of another mesh
  bool same_region_as_stored(const char *entry) const;
  int dt_warned, inserting, timestep_pending;    // the time-step check (check_timestep)

  void clear_grain(int i);
  int sweep_outside_group;    // clear the history of grains outside the group (clear_grain)

  // grains whose centre lies behind a plane or outside the zcylinder feel
  // no force; each is marked by its local index (stable between
  // re-neighbourings) and the marks are counted once per run by
  // warn_behind() at the first re-neighbouring after one was set
  void behind_wall(Step &, int i, double *hist);
  void warn_behind();
  std::vector<char> behind_mark;
  int behind_seen, behind_warned;

  // a region whose style does not report the curvature of its contacts
  // (region ellipsoid) is taken flat (style_without_curvature() in
  // fix_wall_gran_luding.cpp)
  int region_curved;
  const class Region *curvature_warned_for;
};

}    // namespace LAMMPS_NS

#endif
#endif
