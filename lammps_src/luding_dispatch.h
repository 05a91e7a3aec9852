/* -*- c++ -*- ----------------------------------------------------------
   mesocontact: from the modes a run uses to the compiled kernel

   Each optional term of the law is a template argument of the loops in
   pair_gran_luding.cpp and fix_wall_gran_luding_contact.cpp, so a term that is off
   has no code in the loop.  This header turns the modes of a run into those
   template arguments, once per run: it calls
     visitor.template select<UNLOAD, ADH, DAMP, FRIC>()
   for the run-time values, where FRIC holds the Friction bits of
   luding_contact.h.  PER_PAIR_MODES allows Luding::PER_PAIR for unloading
   and adhesion (type pairs that differ, pair style only).
------------------------------------------------------------------------- */

#ifndef LMP_LUDING_DISPATCH_H
#define LMP_LUDING_DISPATCH_H

#include "luding_contact.h"

namespace LAMMPS_NS {
namespace Luding {

  // the friction template argument for these switches
  inline int friction_bits(bool tangential, bool rolling, bool twisting)
  {
    if (!tangential) return FRICTION_OFF;
    return TANGENTIAL_ON | (rolling ? ROLLING_ON : 0) | (twisting ? TWISTING_ON : 0);
  }

  namespace detail {
    template <int U, int A, int D, class V> void by_friction(int fric, V &visitor)
    {
      switch (fric) {
        case FRICTION_OFF: visitor.template select<U, A, D, FRICTION_OFF>(); break;
        case TANGENTIAL_ON: visitor.template select<U, A, D, TANGENTIAL_ON>(); break;
        case TANGENTIAL_ON | ROLLING_ON:
          visitor.template select<U, A, D, TANGENTIAL_ON | ROLLING_ON>();
          break;
        case TANGENTIAL_ON | TWISTING_ON:
          visitor.template select<U, A, D, TANGENTIAL_ON | TWISTING_ON>();
          break;
        default: visitor.template select<U, A, D, TANGENTIAL_ON | ROLLING_ON | TWISTING_ON>();
      }
    }

    template <int U, int A, class V> void by_damping(bool damp, int fric, V &visitor)
    {
      if (damp)
        by_friction<U, A, 1>(fric, visitor);
      else
        by_friction<U, A, 0>(fric, visitor);
    }

    template <bool PER_PAIR_MODES, int U, class V>
    void by_adhesion(int adhesion, bool damp, int fric, V &visitor)
    {
      switch (adhesion) {
        case NONE: by_damping<U, NONE>(damp, fric, visitor); break;
        case REVERSIBLE: by_damping<U, REVERSIBLE>(damp, fric, visitor); break;
        case JUMPIN: by_damping<U, JUMPIN>(damp, fric, visitor); break;
        default:
          if constexpr (PER_PAIR_MODES) by_damping<U, PER_PAIR>(damp, fric, visitor);
      }
    }
  }    // namespace detail

  template <bool PER_PAIR_MODES, class V>
  void dispatch_kernel(int unloading, int adhesion, bool damp, int fric, V &visitor)
  {
#ifdef LUDING_NORMAL_ONLY
    // benchmark build: the one kernel of a plain scene, nothing else compiled
    // (the callers refuse other modes first)
    (void) unloading, (void) adhesion, (void) damp, (void) fric;
    visitor.template select<LINEAR, NONE, 0, FRICTION_OFF>();
#else
    switch (unloading) {
      case LINEAR:
        detail::by_adhesion<PER_PAIR_MODES, LINEAR>(adhesion, damp, fric, visitor);
        break;
      case SQRT: detail::by_adhesion<PER_PAIR_MODES, SQRT>(adhesion, damp, fric, visitor); break;
      default:
        if constexpr (PER_PAIR_MODES)
          detail::by_adhesion<PER_PAIR_MODES, PER_PAIR>(adhesion, damp, fric, visitor);
    }
#endif
  }

}    // namespace Luding
}    // namespace LAMMPS_NS

#endif
