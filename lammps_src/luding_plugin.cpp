/* ----------------------------------------------------------------------
   mesocontact: registers pair_style gran/luding with LAMMPS when this
   library is loaded as a plugin (plugin load, or LAMMPS_PLUGIN_PATH).
------------------------------------------------------------------------- */

#include "luding_lammps_compat.h"
#include "pair_gran_luding.h"

using namespace LAMMPS_NS;

static Pair *gran_luding_creator(LAMMPS *lmp)
{
  return new PairGranLuding(lmp);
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
}
