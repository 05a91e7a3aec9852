/* -*- c++ -*- ----------------------------------------------------------
   mesocontact: fix wall/gran/luding, the state of the mesh wall style

     mesh FILE [scale S] [move linear VX VY VZ | move rotate PX PY PZ AX AY AZ PERIOD]

   The mesh is kept in its own frame, as read; a moving mesh is a rigid
   motion of that frame, x_lab = R (x_mesh - P) + P + V t, so its bins never
   change.  Each grain has a near-triangle list, built from the bins when
   LAMMPS re-neighbours (the grains moved by up to half the skin) or the
   mesh has moved by more than half the skin since the last build.
------------------------------------------------------------------------- */

#ifndef LMP_FIX_WALL_GRAN_LUDING_MESH_H
#define LMP_FIX_WALL_GRAN_LUDING_MESH_H

#include "luding_mesh.h"
#include "lmptype.h"

#include <string>
#include <vector>

namespace LAMMPS_NS {

struct MeshWall {
  std::string file;
  double scale = 1.0;
  enum Motion { STILL, LINEAR, ROTATE };
  int motion = STILL;
  Luding::Vec3 velocity = {0.0, 0.0, 0.0};    // move linear
  Luding::Vec3 point = {0.0, 0.0, 0.0};       // move rotate: P, the unit axis, 2 pi / period
  Luding::Vec3 axis = {0.0, 0.0, 1.0};
  double period = 0.0, omega = 0.0;

  Luding::TriangleMesh mesh;
  int nfacets = 0, ndegenerate = 0, nreversed = 0;
  double reach_of_axis = 0.0;    // farthest vertex from the rotation axis

  // the pose this step: x_lab = rot (x_mesh - point) + point + shift
  double elapsed = 0.0;
  double rot[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  Luding::Vec3 shift = {0.0, 0.0, 0.0};

  // near-triangle lists of the local grains (compressed rows), and the grains
  // the step visits: those with a list or with history still to clear
  std::vector<int> near_start, near_tri, active;
  std::vector<unsigned> stamp;
  unsigned mark = 0;
  bool built = false;
  bigint built_call = -1;     // neighbor->lastcall at the build
  int built_nlocal = -1;
  double built_elapsed = 0.0;
  double margin = 0.0;        // the skin the lists were built with

  int dropped = 0;            // contacts beyond the slots since the last report
  int dropped_warned = 0;

  Luding::Vec3 to_mesh(const double *x) const
  {
    const Luding::Vec3 d = {x[0] - point.x - shift.x, x[1] - point.y - shift.y,
                            x[2] - point.z - shift.z};
    // rot^T d + point
    return {rot[0][0] * d.x + rot[1][0] * d.y + rot[2][0] * d.z + point.x,
            rot[0][1] * d.x + rot[1][1] * d.y + rot[2][1] * d.z + point.y,
            rot[0][2] * d.x + rot[1][2] * d.y + rot[2][2] * d.z + point.z};
  }
  Luding::Vec3 turn(const Luding::Vec3 &v) const
  {
    return {rot[0][0] * v.x + rot[0][1] * v.y + rot[0][2] * v.z,
            rot[1][0] * v.x + rot[1][1] * v.y + rot[1][2] * v.z,
            rot[2][0] * v.x + rot[2][1] * v.y + rot[2][2] * v.z};
  }
  Luding::Vec3 to_lab(const Luding::Vec3 &c) const
  {
    return turn(c - point) + point + shift;
  }
};

}    // namespace LAMMPS_NS

#endif
