/* ----------------------------------------------------------------------
   mesocontact: ludingplugin.so, the file LAMMPS loads (plugin load, or
   LAMMPS_PLUGIN_PATH).  It checks that this LAMMPS is the one the plugin
   was built for, and only then loads the styles (luding_styles.so, next to
   this file) and lets them register.

   A plugin reads LAMMPS's classes with the layout of the headers it was
   compiled against, and calls its C++ functions by their mangled names; in
   another LAMMPS version, with other integer sizes, another MPI or the
   other C++ string ABI, that reads wrong memory or fails to load with an
   undefined symbol.  So this file touches LAMMPS only through its C
   library interface (lammps_version(), lammps_extract_setting(), ...),
   which every LAMMPS since 2 Aug 2023 has, and through dlsym().  When the
   check fails, the styles are registered with creators that stop with the
   reason, naming both versions (docs/install.md).

   Compiled only for the plugin (CMakeLists.txt defines LUDING_PLUGIN):
   inside a LAMMPS tree this file is inert.
------------------------------------------------------------------------- */

#ifdef LUDING_PLUGIN

#include "luding_lammps_compat.h"
#include "luding_styles.h"

#include "exceptions.h"
#include "library.h"
#include "lmptype.h"

#include <mpi.h>

#include <dlfcn.h>

#include <cstdio>
#include <cstdlib>
#include <string>

namespace {
const char *const MONTHS[] = {"Jan", "Feb", "Mar", "Apr", "May", "Jun",
                              "Jul", "Aug", "Sep", "Oct", "Nov", "Dec"};

// mangled LAMMPS_NS::utils::trim(const std::string &), in every LAMMPS
// since 2020: which of the two tells the host's C++ string ABI
const char *const TRIM_NEW_ABI =
    "_ZN9LAMMPS_NS5utils4trimERKNSt7__cxx1112basic_stringIcSt11char_traitsIcESaIcEEE";
const char *const TRIM_OLD_ABI = "_ZN9LAMMPS_NS5utils4trimERKSs";

#if _GLIBCXX_USE_CXX11_ABI
const int OUR_ABI = 1;
#else
const int OUR_ABI = 0;
#endif

#if defined(MPI_STUBS)
const char *const OUR_MPI = "no MPI (MPI stubs)";
#elif defined(OPEN_MPI)
const char *const OUR_MPI = "Open MPI";
#else
const char *const OUR_MPI = "an MPICH-ABI MPI";
#endif

std::string date_of(int number)
{
  const int month = number / 100 % 100;
  if (month < 1 || month > 12) return std::to_string(number);
  return std::to_string(number % 100) + " " + MONTHS[month - 1] + " " +
      std::to_string(number / 10000);
}

// 1 new ABI, 0 old, -1 unknown (the marker is not visible)
int host_string_abi()
{
  if (dlsym(RTLD_DEFAULT, TRIM_NEW_ABI)) return 1;
  if (dlsym(RTLD_DEFAULT, TRIM_OLD_ABI)) return 0;
  return -1;
}

const char *abi_name(int abi)
{
  return abi ? "the C++11 std::string ABI" : "the old std::string ABI "
                                             "(_GLIBCXX_USE_CXX11_ABI=0)";
}

#if !defined(MPI_STUBS)
std::string host_mpi_library()
{
  using Query = int (*)(char *, int *);
  auto query = (Query) dlsym(RTLD_DEFAULT, "MPI_Get_library_version");
  if (!query) return "";
  static char text[16384];
  int length = 0;
  text[0] = '\0';
  query(text, &length);
  return text;
}
#endif

// "" when this LAMMPS is one we can run in, else what differs
std::string mismatch(void *lmp)
{
  if (lammps_version(lmp) != LUDING_LAMMPS_VERSION_NUMBER)
    return "a plugin runs only in the LAMMPS version it was built for";

  std::string sizes;
  auto compare = [&](const char *type, int ours) {
    const int theirs = lammps_extract_setting(lmp, type);
    if (theirs != ours)
      sizes += std::string(sizes.empty() ? "" : ", ") + type + " has " +
          std::to_string(8 * theirs) + " bits here, " + std::to_string(8 * ours) +
          " in the plugin";
  };
  compare("bigint", sizeof(LAMMPS_NS::bigint));
  compare("tagint", sizeof(LAMMPS_NS::tagint));
  compare("imageint", sizeof(LAMMPS_NS::imageint));
  if (!sizes.empty())
    return "other integer sizes (" + sizes + "): build it with the -DLAMMPS_SIZES of this LAMMPS";

  const int host_has_mpi = lammps_config_has_mpi_support();
#if defined(MPI_STUBS)
  if (host_has_mpi)
    return "it was built against the MPI stubs of a serial LAMMPS, and this LAMMPS uses MPI";
#else
  if (!host_has_mpi) return std::string("it was built for ") + OUR_MPI +
        " and this LAMMPS is serial (MPI stubs): build it with -DBUILD_MPI=off";
  const std::string library = host_mpi_library();
  const bool host_open_mpi = library.find("Open MPI") != std::string::npos;
#if defined(OPEN_MPI)
  const bool ours_open_mpi = true;
#else
  const bool ours_open_mpi = false;
#endif
  if (!library.empty() && host_open_mpi != ours_open_mpi)
    return std::string("it was built for ") + OUR_MPI + " but this LAMMPS runs with " +
        library.substr(0, library.find_first_of("\n,")) +
        ": build it with the MPI (mpicxx) of this LAMMPS";
#endif

  const int host_abi = host_string_abi();
  if (host_abi >= 0 && host_abi != OUR_ABI)
    return std::string("it was compiled with ") + abi_name(OUR_ABI) + " and this LAMMPS with " +
        abi_name(host_abi) + ": build it with the compiler of this LAMMPS";
  return "";
}

// where this file is: luding_styles.so sits next to it
std::string styles_library()
{
  Dl_info info;
  if (!dladdr((void *) &mismatch, &info) || !info.dli_fname) return LUDING_STYLES_LIBRARY;
  std::string path = info.dli_fname;
  const auto slash = path.rfind('/');
  return (slash == std::string::npos ? std::string() : path.substr(0, slash + 1)) +
      LUDING_STYLES_LIBRARY;
}

// ------------------------------------------- the creators of a refused plugin
std::string refusal;    // the whole message, set once when the check fails

#if _GLIBCXX_USE_CXX11_ABI
const char *const LOGMESG =
    "_ZN9LAMMPS_NS5utils7logmesgEPNS_6LAMMPSERKNSt7__cxx1112basic_stringIcSt11char_traitsIcESaIcEEE";
#else
const char *const LOGMESG = "_ZN9LAMMPS_NS5utils7logmesgEPNS_6LAMMPSERKSs";
#endif

// Stop the command as a LAMMPS error does: the message on screen and in the
// log from rank 0, then a LAMMPSException (lammps_error() with
// LMP_ERROR_ALL would end the process, also a Python one).  Our
// std::string is only LAMMPS's when both use the same string ABI; with a
// host of the other ABI the message goes out as a warning and LAMMPS's own
// code throws (utils::numeric() of a word that is not a number).
[[noreturn]] void refuse(void *lmp)
{
  const bool rank0 = lammps_extract_setting(lmp, "world_rank") == 0;
  if (host_string_abi() != 1 - OUR_ABI) {
    using Logmesg = void (*)(void *, const std::string &);
    auto logmesg = (Logmesg) dlsym(RTLD_DEFAULT, LOGMESG);
    const std::string text = "ERROR: " + refusal + "\n";
    if (rank0 && logmesg) logmesg(lmp, text);
    throw LAMMPS_NS::LAMMPSException(text);
  }
  if (rank0) lammps_error(lmp, LMP_ERROR_WARNING, refusal.c_str());
  using Numeric = double (*)(const char *, int, const char *, bool, void *);
  auto numeric = (Numeric) dlsym(RTLD_DEFAULT, "_ZN9LAMMPS_NS5utils7numericEPKciS2_bPNS_6LAMMPSE");
  if (numeric) numeric("ludingplugin.so", 0, "mesocontact plugin refused: see the warning above",
                       false, lmp);
  fprintf(stderr, "%s\n", refusal.c_str());
  exit(1);
}

void *refuse_pair(void *lmp)
{
  refuse(lmp);
}

void *refuse_fix(void *lmp, int, char **)
{
  refuse(lmp);
}

void set_pair(lammpsplugin_t &plugin)
{
  plugin.creator.v1 = &refuse_pair;
}

void set_fix(lammpsplugin_t &plugin)
{
  plugin.creator.v2 = &refuse_fix;
}

void register_refusals(void *lmp, void *handle, lammpsplugin_regfunc register_plugin,
                       const std::string &reason)
{
  // both versions first: LAMMPS's Python module before 2025 keeps only the
  // first 99 characters of an error message
  refusal = "mesocontact plugin for LAMMPS '" LUDING_LAMMPS_VERSION
            "' cannot run in this LAMMPS '" +
      date_of(lammps_version(lmp)) + "': " + reason +
      ". Build the plugin for this LAMMPS: reinstall mesocontact in its Python environment "
      "(pip install --no-build-isolation <mesocontact>), or build it with cmake "
      "-DLAMMPS_SOURCE_DIR=<this LAMMPS's src/> (docs/install.md)";
  lammpsplugin_t plugin;
  plugin.version = LUDING_BUILT_FOR;
  plugin.author = LUDING_PLUGIN_AUTHOR;
  plugin.handle = handle;
#define LUDING_REFUSE(kind, style_name, Class, description) \
  plugin.style = #kind;                                     \
  plugin.name = style_name;                                 \
  plugin.info = description " (refused: see its error)";    \
  set_##kind(plugin);                                       \
  (*register_plugin)(&plugin, lmp);
  LUDING_STYLES(LUDING_REFUSE)
#undef LUDING_REFUSE
}
}    // namespace

extern "C" void lammpsplugin_init(void *lmp, void *handle, void *regfunc)
{
  auto register_plugin = (lammpsplugin_regfunc) regfunc;
  std::string reason = mismatch(lmp);
  if (reason.empty()) {
    const std::string path = styles_library();
    void *styles = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    using Register = void (*)(void *, void *, void *, const char *);
    auto register_styles = styles ? (Register) dlsym(styles, "luding_register_styles") : nullptr;
    if (register_styles) {
      register_styles(lmp, handle, regfunc, LUDING_BUILT_FOR);
      return;
    }
    const char *why = dlerror();
    reason = "loading " + path + " failed (" + (why ? why : "no luding_register_styles") + ")";
  }
  register_refusals(lmp, handle, register_plugin, reason);
}

#endif
