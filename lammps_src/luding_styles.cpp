/* ----------------------------------------------------------------------
   mesocontact: luding_styles.so, the styles of the plugin.  Loaded by
   ludingplugin.so (luding_plugin.cpp) once it has checked that this LAMMPS
   is the one we were built for; registers each style of LUDING_STYLES.
   Compiled only for the plugin: inside a LAMMPS tree the style headers
   register the styles themselves.
------------------------------------------------------------------------- */

#ifdef LUDING_PLUGIN

#include "luding_lammps_compat.h"
#include "luding_styles.h"

#include "fix_luding_companion.h"
#include "fix_wall_gran_luding.h"
#include "fix_wall_gran_luding_omp.h"
#include "pair_gran_luding.h"
#include "pair_gran_luding_omp.h"

using namespace LAMMPS_NS;

namespace {
template <class T> void *create_pair(void *lmp)
{
  return new T(static_cast<LAMMPS *>(lmp));
}

template <class T> void *create_fix(void *lmp, int narg, char **arg)
{
  return new T(static_cast<LAMMPS *>(lmp), narg, arg);
}

void set_pair(lammpsplugin_t &plugin, lammpsplugin_factory1 *creator)
{
  plugin.creator.v1 = creator;
}

void set_fix(lammpsplugin_t &plugin, lammpsplugin_factory2 *creator)
{
  plugin.creator.v2 = creator;
}
}    // namespace

extern "C" void luding_register_styles(void *lmp, void *handle, void *regfunc,
                                       const char *built_for)
{
  auto register_plugin = (lammpsplugin_regfunc) regfunc;
  lammpsplugin_t plugin;
  plugin.version = built_for;
  plugin.author = LUDING_PLUGIN_AUTHOR;
  plugin.handle = handle;
#define LUDING_REGISTER(kind, style_name, Class, description) \
  plugin.style = #kind;                                       \
  plugin.name = style_name;                                   \
  plugin.info = description;                                  \
  set_##kind(plugin, &create_##kind<Class>);                  \
  (*register_plugin)(&plugin, lmp);
  LUDING_STYLES(LUDING_REGISTER)
#undef LUDING_REGISTER
}

#endif
