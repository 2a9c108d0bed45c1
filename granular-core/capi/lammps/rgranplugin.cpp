/* Registers granular's pair styles with LAMMPS's `plugin load`. */
#include "lammpsplugin.h"
#include "version.h"

#include "granular.h"
#include "pair_rgran.h"

using namespace LAMMPS_NS;

static Pair *hooke_creator(LAMMPS *lmp)
{
  return new PairRGran(lmp, GRANULAR_HOOKE);
}

static Pair *hertz_creator(LAMMPS *lmp)
{
  return new PairRGran(lmp, GRANULAR_HERTZ);
}

extern "C" void lammpsplugin_init(void *lmp, void *handle, void *regfunc)
{
  lammpsplugin_t plugin;
  lammpsplugin_regfunc register_plugin = (lammpsplugin_regfunc) regfunc;
  plugin.version = LAMMPS_VERSION;
  plugin.style = "pair";
  plugin.author = "the granular developers";
  plugin.handle = handle;

  plugin.name = "rgran/hooke/history";
  plugin.info = "granular's Hooke law with history and energy ledger, through its C ABI";
  plugin.creator.v1 = (lammpsplugin_factory1 *) &hooke_creator;
  (*register_plugin)(&plugin, lmp);

  plugin.name = "rgran/hertz/history";
  plugin.info = "granular's Hertz law with history and energy ledger, through its C ABI";
  plugin.creator.v1 = (lammpsplugin_factory1 *) &hertz_creator;
  (*register_plugin)(&plugin, lmp);
}
