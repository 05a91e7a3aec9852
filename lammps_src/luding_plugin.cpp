/* ----------------------------------------------------------------------
   mesocontact: registers pair_style gran/luding and fix wall/gran/luding
   with LAMMPS when this library is loaded as a plugin (plugin load, or
   LAMMPS_PLUGIN_PATH).
------------------------------------------------------------------------- */

#include "luding_lammps_compat.h"
#include "fix_luding_companion.h"
#include "fix_wall_gran_luding.h"
#include "fix_wall_gran_luding_omp.h"
#include "pair_gran_luding.h"
#include "pair_gran_luding_omp.h"

using namespace LAMMPS_NS;

static Pair *gran_luding_creator(LAMMPS *lmp)
{
  return new PairGranLuding(lmp);
}

static Fix *wall_gran_luding_creator(LAMMPS *lmp, int argc, char **argv)
{
  return new FixWallGranLuding(lmp, argc, argv);
}

static Pair *gran_luding_omp_creator(LAMMPS *lmp)
{
  return new PairGranLudingOMP(lmp);
}

static Fix *wall_gran_luding_omp_creator(LAMMPS *lmp, int argc, char **argv)
{
  return new FixWallGranLudingOMP(lmp, argc, argv);
}

static Fix *companion_creator(LAMMPS *lmp, int argc, char **argv)
{
  return new FixLudingCompanion(lmp, argc, argv);
}

extern "C" void lammpsplugin_init(void *lmp, void *handle, void *regfunc)
{
  lammpsplugin_t plugin;
  auto register_plugin = (lammpsplugin_regfunc) regfunc;

  plugin.version = LUDING_BUILT_FOR;
  plugin.style = "pair";
  plugin.name = "gran/luding";
  plugin.info = "gran/luding: adhesive elasto-plastic contacts (Singh, Magnanimo & Luding 2014)";
  plugin.author = "mesocontact developers";
  plugin.creator.v1 = (lammpsplugin_factory1 *) &gran_luding_creator;
  plugin.handle = handle;
  (*register_plugin)(&plugin, lmp);

  plugin.style = "fix";
  plugin.name = "wall/gran/luding";
  plugin.info = "wall/gran/luding: walls with the gran/luding contact law";
  plugin.creator.v2 = (lammpsplugin_factory2 *) &wall_gran_luding_creator;
  (*register_plugin)(&plugin, lmp);

  // the threaded styles (-sf omp / suffix omp with package omp N)
  plugin.style = "pair";
  plugin.name = "gran/luding/omp";
  plugin.info = "gran/luding/omp: gran/luding on OpenMP threads";
  plugin.creator.v1 = (lammpsplugin_factory1 *) &gran_luding_omp_creator;
  (*register_plugin)(&plugin, lmp);

  plugin.style = "fix";
  plugin.name = "wall/gran/luding/omp";
  plugin.info = "wall/gran/luding/omp: wall/gran/luding on OpenMP threads";
  plugin.creator.v2 = (lammpsplugin_factory2 *) &wall_gran_luding_omp_creator;
  (*register_plugin)(&plugin, lmp);

  // internal to pair gran/luding (fix_luding_companion.h)
  plugin.name = "GRAN_LUDING_COMPANION";
  plugin.info = "GRAN_LUDING_COMPANION: internal companion of pair gran/luding";
  plugin.creator.v2 = (lammpsplugin_factory2 *) &companion_creator;
  (*register_plugin)(&plugin, lmp);
}
