/* -*- c++ -*- ----------------------------------------------------------
   mesocontact: the styles the plugin registers, listed once.

   The plugin is two libraries (docs/install.md, how the plugin loads):
   ludingplugin.so, which LAMMPS loads, checks through LAMMPS's C library
   interface alone that this LAMMPS is the one it was built for, and only
   then loads luding_styles.so, the styles themselves.  Both register the
   styles of this list: luding_styles.so with their creators, the checker
   (when the check fails) with creators that stop with the reason.

   X(kind, name, class, info): kind is pair or fix.
------------------------------------------------------------------------- */

#ifndef LMP_LUDING_STYLES_H
#define LMP_LUDING_STYLES_H

#define LUDING_STYLES(X)                                                                 \
  X(pair, "gran/luding", PairGranLuding,                                                 \
    "gran/luding: adhesive elasto-plastic contacts (Singh, Magnanimo & Luding 2014)")    \
  X(fix, "wall/gran/luding", FixWallGranLuding,                                          \
    "wall/gran/luding: walls with the gran/luding contact law")                          \
  X(fix, "GRAN_LUDING_COMPANION", FixLudingCompanion,                                    \
    "GRAN_LUDING_COMPANION: internal companion of pair gran/luding")                     \
  X(pair, "gran/luding/omp", PairGranLudingOMP,                                          \
    "gran/luding/omp: gran/luding on OpenMP threads")                                    \
  X(fix, "wall/gran/luding/omp", FixWallGranLudingOMP,                                   \
    "wall/gran/luding/omp: wall/gran/luding on OpenMP threads")

#define LUDING_PLUGIN_AUTHOR "mesocontact developers"
#define LUDING_STYLES_LIBRARY "luding_styles.so"

// in luding_styles.so: registers every style of LUDING_STYLES with its creator
extern "C" void luding_register_styles(void *lmp, void *handle, void *regfunc,
                                       const char *built_for);

#endif
