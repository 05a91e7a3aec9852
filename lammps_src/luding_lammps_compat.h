/* -*- c++ -*- ----------------------------------------------------------
   mesocontact: what differs between the LAMMPS versions we build against
   (2 Aug 2023 to 4 Jul 2026), in one place.

   The PyPI wheels ship 41 public headers but not fix_neigh_history.h nor
   lammpsplugin.h.  Inside a LAMMPS source tree (in-tree build, or the
   plugin built with -DLAMMPS_SOURCE_DIR) the real headers are used.  Built
   against a wheel we declare the small subset we need; it is the same in
   every supported version (checked against the trees of 4 Feb 2025 and
   4 Jul 2026 and by the test runs on the 2023, 2024 and 2025 wheels,
   docs/install.md).  The plugin refuses to run in a LAMMPS other than the
   one it was built for (luding_plugin.cpp), because layouts may change.

   Apart from these declarations the styles use only API present in every
   supported version, so nothing else needs bridging here.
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
#error "define LUDING_LAMMPS_VERSION (e.g. \"22 Jul 2025\") or build inside a LAMMPS tree"
#endif

#ifndef LUDING_HAVE_FIX_NEIGH_HISTORY_H
namespace LAMMPS_NS {
// Leading public data members of FixNeighHistory (src/fix_neigh_history.h),
// unchanged from 2 Aug 2023 to 4 Jul 2026.  Never constructed here: we only read the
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
// src/lammpsplugin.h (unchanged since 2021): the C entry point of a plugin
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
