/* -*- c++ -*- ----------------------------------------------------------
   mesocontact: the two LAMMPS interfaces the PyPI wheel does not ship.

   Inside a LAMMPS source tree (or with -DLAMMPS_SOURCE_DIR) the real
   headers are found and used.  Otherwise we declare the smallest subset we
   need, written for exactly one LAMMPS version (LUDING_LAMMPS_VERSION, set
   by CMakeLists.txt from the wheel's LAMMPS config); the pair style refuses
   to run under any other version, because these layouts may change.
------------------------------------------------------------------------- */

#ifndef LMP_LUDING_LAMMPS_COMPAT_H
#define LMP_LUDING_LAMMPS_COMPAT_H

#include "fix.h"

#if defined(__has_include)
#if __has_include("fix_neigh_history.h")
#include "fix_neigh_history.h"
#define LUDING_HAVE_FIX_NEIGH_HISTORY_H 1
#endif
#if __has_include("lammpsplugin.h")
#include "lammpsplugin.h"
#define LUDING_HAVE_LAMMPSPLUGIN_H 1
#endif
#if __has_include("version.h")
#include "version.h"
#endif
#endif

// the LAMMPS version these declarations (or the real headers) belong to
#if defined(LAMMPS_VERSION)
#define LUDING_BUILT_FOR LAMMPS_VERSION
#elif defined(LUDING_LAMMPS_VERSION)
#define LUDING_BUILT_FOR LUDING_LAMMPS_VERSION
#else
#error "define LUDING_LAMMPS_VERSION (e.g. \"22 Jul 2025\") or build with the LAMMPS headers"
#endif

#ifndef LUDING_HAVE_FIX_NEIGH_HISTORY_H
namespace LAMMPS_NS {
// Leading public data members of FixNeighHistory in LAMMPS 22 Jul 2025
// (src/fix_neigh_history.h).  Never constructed here: we only read the
// members of the instance LAMMPS creates from "fix ID all NEIGH_HISTORY n".
class FixNeighHistory : public Fix {
 public:
  int nlocal_neigh;
  int nall_neigh;
  int use_bit_flag;
  int **firstflag;       // per neighbour: 1 if the pair carries history
  double **firstvalue;   // per neighbour: dnum history values
  class Pair *pair;      // pair style that owns the history
  FixNeighHistory() = delete;
};
}    // namespace LAMMPS_NS
#endif

#ifndef LUDING_HAVE_LAMMPSPLUGIN_H
// src/lammpsplugin.h of LAMMPS 22 Jul 2025: the C entry point of a plugin
extern "C" {
typedef void *(lammpsplugin_factory1)(void *);
typedef void *(lammpsplugin_factory2)(void *, int, char **);
typedef struct {
  const char *version;
  const char *style;
  const char *name;
  const char *info;
  const char *author;
  union {
    lammpsplugin_factory1 *v1;
    lammpsplugin_factory2 *v2;
  } creator;
  void *handle;
} lammpsplugin_t;
typedef void (*lammpsplugin_regfunc)(lammpsplugin_t *, void *);
void lammpsplugin_init(void *, void *, void *);
}
#endif

#endif
