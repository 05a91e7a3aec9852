/* -*- c++ -*- ----------------------------------------------------------
   mesocontact: fix wall/gran/luding, the constants its three source files
   share (fix_wall_gran_luding.cpp, _contact.cpp, _history.cpp)
------------------------------------------------------------------------- */

#ifndef LMP_FIX_WALL_GRAN_LUDING_INTERNAL_H
#define LMP_FIX_WALL_GRAN_LUDING_INTERNAL_H

namespace LAMMPS_NS {
namespace WallGranLuding {

  inline const char *const COMMAND = "fix wall/gran/luding";
  const int NCONTACT_COLS = 5;    // delta dmax k2 branch fn

}    // namespace WallGranLuding
}    // namespace LAMMPS_NS

#endif
