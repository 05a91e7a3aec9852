/* -*- c++ -*- ----------------------------------------------------------
   mesocontact: fix wall/gran/luding, what its source files share
   (fix_wall_gran_luding.cpp, _contact.cpp, _history.cpp, _mesh.cpp): the
   command's name, a number argument, the packing of a grain's history slots
------------------------------------------------------------------------- */

#ifndef LMP_FIX_WALL_GRAN_LUDING_INTERNAL_H
#define LMP_FIX_WALL_GRAN_LUDING_INTERNAL_H

#include "error.h"
#include "utils.h"

#include <cmath>
#include <cstdlib>

namespace LAMMPS_NS {
namespace WallGranLuding {

  inline const char *const COMMAND = "fix wall/gran/luding";
  const int NCONTACT_COLS = 5;    // delta dmax k2 branch fn

  // a finite number argument; `name` says which in the messages
  inline double parse_finite(Error *error, const char *name, const char *word)
  {
    if (!utils::is_double(word))
      error->all(FLERR, "{}: {} must be a number, got '{}'", COMMAND, name, word);
    const double value = std::strtod(word, nullptr);
    if (!std::isfinite(value))
      error->all(FLERR, "{}: {} must be finite, got '{}'", COMMAND, name, word);
    return value;
  }

  // A grain's used slots come first, packed; slot_of[ic] is the slot of
  // contact ic (-1: none).  Free the used slots no contact took: the last
  // used slot moves into each gap (slot_of follows it).
  inline void free_untaken_slots(double *slots, int slot_size, int &nused, int *slot_of, int nc)
  {
    for (int s = 0; s < nused;) {
      bool taken = false;
      for (int ic = 0; ic < nc; ic++) taken |= (slot_of[ic] == s);
      if (taken) {
        s++;
        continue;
      }
      const int last = --nused;
      for (int k = 0; k < slot_size; k++) {
        slots[s * slot_size + k] = slots[last * slot_size + k];
        slots[last * slot_size + k] = 0.0;
      }
      for (int ic = 0; ic < nc; ic++)
        if (slot_of[ic] == last) slot_of[ic] = s;
    }
  }

}    // namespace WallGranLuding
}    // namespace LAMMPS_NS

#endif
