# Builds ludingplugin.so (pair_style gran/luding, fix wall/gran/luding) for
# one LAMMPS, located in one of two ways (docs/install.md):
#
#   wheel route (default): the PyPI `lammps` wheel that Python sees
#     (2023.8.2.x, 2024.8.29.x or 2025.7.22.x), with the `mpich` wheel's
#     mpi.h.  `pip install .` runs this through scikit-build-core and
#     installs the plugin inside the mesocontact package.
#   source route: -DLAMMPS_SOURCE_DIR=<lammps>/src, the tree a LAMMPS was
#     built from (2 Aug 2023 or later); no Python, no wheel.  Its version.h
#     gives the version, find_package(MPI) the MPI (or -DBUILD_MPI=off for
#     a serial LAMMPS: the tree's MPI stubs), -DLAMMPS_SIZES its integer
#     sizes.  Use the same C++ compiler and MPI as that LAMMPS.
#
# The plugin checks at load time that the LAMMPS it is loaded into has the
# version, integer sizes and MPI family it was built for (luding_plugin.cpp).
#
# Compiling the styles into LAMMPS itself needs none of this: copy
# lammps_src/ into the tree's src/ (docs/install.md, in-tree route); then
# -DLUDING_BUILD_PLUGIN=OFF installs the Python package without a plugin.
cmake_minimum_required(VERSION 3.20)
project(mesocontact LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

set(LAMMPS_SOURCE_DIR "" CACHE PATH "src/ of the LAMMPS tree to build against (source route)")
option(LUDING_BUILD_PLUGIN "build the plugin; off: the Python package alone, for a LAMMPS with the styles compiled in (in-tree route)" ON)
option(LUDING_NORMAL_ONLY "benchmark build: compile only the plain normal-force kernel" OFF)
option(LUDING_OPENMP "threads for the /omp styles on the process's OpenMP runtime" ON)
if(NOT LUDING_BUILD_PLUGIN)
  message(STATUS "LUDING_BUILD_PLUGIN=OFF: no plugin; the LAMMPS used must have gran/luding compiled in")
  return()
endif()
set(_months Jan Feb Mar Apr May Jun Jul Aug Sep Oct Nov Dec)

if(LAMMPS_SOURCE_DIR)
  # ------------------------------------------------------------ source route
  get_filename_component(LAMMPS_SOURCE_DIR "${LAMMPS_SOURCE_DIR}" ABSOLUTE)
  foreach(_header version.h pair.h fix_neigh_history.h lammpsplugin.h)
    if(NOT EXISTS "${LAMMPS_SOURCE_DIR}/${_header}")
      message(FATAL_ERROR "LAMMPS_SOURCE_DIR=${LAMMPS_SOURCE_DIR} has no ${_header}: "
                          "give the src/ folder of a LAMMPS tree (2 Aug 2023 or later)")
    endif()
  endforeach()
  file(STRINGS "${LAMMPS_SOURCE_DIR}/version.h" _version_line REGEX "define LAMMPS_VERSION ")
  if(NOT _version_line MATCHES "\"([0-9]+) ([A-Za-z]+) ([0-9]+)\"")
    message(FATAL_ERROR "cannot read the version from ${LAMMPS_SOURCE_DIR}/version.h")
  endif()
  set(LAMMPS_VERSION_STRING "${CMAKE_MATCH_1} ${CMAKE_MATCH_2} ${CMAKE_MATCH_3}")
  list(FIND _months "${CMAKE_MATCH_2}" _month)
  math(EXPR LAMMPS_VERSION_NUMBER "${CMAKE_MATCH_3} * 10000 + (${_month} + 1) * 100 + ${CMAKE_MATCH_1}")
  set(LAMMPS_INCLUDE "${LAMMPS_SOURCE_DIR}")

  set(LAMMPS_SIZES "smallbig" CACHE STRING "integer sizes of that LAMMPS: smallbig (its default), bigbig or smallsmall")
  set_property(CACHE LAMMPS_SIZES PROPERTY STRINGS smallbig bigbig smallsmall)
  string(TOUPPER "${LAMMPS_SIZES}" _sizes)
  if(NOT _sizes MATCHES "^(SMALLBIG|BIGBIG|SMALLSMALL)$")
    message(FATAL_ERROR "LAMMPS_SIZES=${LAMMPS_SIZES}: use smallbig, bigbig or smallsmall (LAMMPS's -DLAMMPS_SIZES)")
  endif()
  set(LAMMPS_DEFINES "LAMMPS_${_sizes}")

  # as LAMMPS's own CMake: MPI when one is found, unless told otherwise
  set(MPI_CXX_SKIP_MPICXX TRUE)
  find_package(MPI QUIET COMPONENTS CXX)
  option(BUILD_MPI "build against MPI (off: the tree's MPI stubs, for a serial LAMMPS)" ${MPI_FOUND})
  if(BUILD_MPI)
    find_package(MPI REQUIRED COMPONENTS CXX)
    set(MPI_INCLUDE "${MPI_CXX_INCLUDE_DIRS}")
    list(APPEND LAMMPS_DEFINES ${MPI_CXX_COMPILE_DEFINITIONS})
    set(_mpi_summary "MPI ${MPI_CXX_VERSION} (${MPI_CXX_COMPILER})")
  else()
    set(MPI_INCLUDE "${LAMMPS_SOURCE_DIR}/STUBS")
    set(_mpi_summary "no MPI (the tree's STUBS)")
  endif()
  set(_from "${LAMMPS_SOURCE_DIR}, ${_mpi_summary}, ${LAMMPS_SIZES}")
else()
  # ------------------------------------------------------------- wheel route
  find_package(Python COMPONENTS Interpreter REQUIRED)
  execute_process(
    COMMAND "${Python_EXECUTABLE}" "${CMAKE_CURRENT_SOURCE_DIR}/cmake/locate_lammps.py"
    OUTPUT_VARIABLE _located RESULT_VARIABLE _located_rc ERROR_VARIABLE _located_err
    OUTPUT_STRIP_TRAILING_WHITESPACE)
  if(NOT _located_rc EQUAL 0)
    message(FATAL_ERROR "no LAMMPS wheel to build against in ${Python_EXECUTABLE}:\n"
                        "${_located_err}\n"
                        "Install one (pip install 'lammps[mpi]==2025.7.22.4.0' mpich), or build "
                        "against a LAMMPS source tree with -DLAMMPS_SOURCE_DIR=<lammps>/src "
                        "(docs/install.md)")
  endif()
  string(REPLACE "\n" ";" _located "${_located}")
  foreach(_line IN LISTS _located)
    if(_line MATCHES "^([A-Z0-9_]+)=(.*)$")
      set(${CMAKE_MATCH_1} "${CMAKE_MATCH_2}")
    endif()
  endforeach()
  # the wheel's headers include each other by bare name and need its defines
  set(LAMMPS_DEFINES "${LAMMPS_DEFINES};_GLIBCXX_USE_CXX11_ABI=${LAMMPS_CXX11_ABI}")
  set(_from "the lammps wheel of ${Python_EXECUTABLE}, MPICH ABI, C++11 string ABI ${LAMMPS_CXX11_ABI}")
endif()
message(STATUS "gran/luding is built for LAMMPS '${LAMMPS_VERSION_STRING}' "
               "(${LAMMPS_VERSION_NUMBER}) from ${_from}")

# ludingplugin.so, the file LAMMPS loads, checks that this LAMMPS is the
# one we were built for and only then loads luding_styles.so, the styles
# (lammps_src/luding_plugin.cpp, luding_styles.h)
add_library(ludingplugin MODULE lammps_src/luding_plugin.cpp)
add_library(luding_styles MODULE
  lammps_src/luding_styles.cpp
  lammps_src/luding_coeffs.cpp
  lammps_src/pair_gran_luding.cpp
  lammps_src/pair_gran_luding_setup.cpp
  lammps_src/pair_gran_luding_restart.cpp
  lammps_src/fix_luding_companion.cpp
  lammps_src/fix_wall_gran_luding.cpp
  lammps_src/fix_wall_gran_luding_contact.cpp
  lammps_src/fix_wall_gran_luding_history.cpp
  lammps_src/fix_wall_gran_luding_mesh.cpp
  lammps_src/luding_mesh.cpp
  lammps_src/luding_stl.cpp
  lammps_src/luding_threads.cpp
  lammps_src/pair_gran_luding_omp.cpp
  lammps_src/fix_wall_gran_luding_omp.cpp)
foreach(_target ludingplugin luding_styles)
  set_target_properties(${_target} PROPERTIES PREFIX "" SUFFIX ".so")
  target_compile_definitions(${_target} PRIVATE
    LUDING_PLUGIN
    LUDING_LAMMPS_VERSION="${LAMMPS_VERSION_STRING}"
    LUDING_LAMMPS_VERSION_NUMBER=${LAMMPS_VERSION_NUMBER}
    ${LAMMPS_DEFINES})
  target_include_directories(${_target} PRIVATE lammps_src "${LAMMPS_INCLUDE}" ${MPI_INCLUDE})
  # LAMMPS and MPI symbols resolve from the process that loads the plugin
  # (lmp, or liblammps.so opened by Python), so we link neither
  target_compile_options(${_target} PRIVATE -Wall -Wextra -Wno-unused-parameter)
endforeach()
target_link_libraries(ludingplugin PRIVATE ${CMAKE_DL_LIBS})
target_compile_definitions(luding_styles PRIVATE $<$<BOOL:${LUDING_NORMAL_ONLY}>:LUDING_NORMAL_ONLY>)
# Release flags, measured on the chute benchmark (BENCHMARKS.md):
# -O2 after CMake's -O3, and no straight-line (SLP) vectorisation: packing the
# contact code's 3-vectors into SIMD pairs adds shuffles and stack spills, and
# -O3 ran ~18% more instructions in the friction kernel; -fno-math-errno
# (nothing here reads errno) lets sqrt compile to one instruction without a
# library-call fallback.  Together ~8% less Pair time with friction.
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU")
  target_compile_options(luding_styles PRIVATE
    "$<$<CONFIG:Release>:-O2;-fno-tree-slp-vectorize;-fno-math-errno>")
elseif(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  target_compile_options(luding_styles PRIVATE
    "$<$<CONFIG:Release>:-O2;-fno-slp-vectorize;-fno-math-errno>")
endif()

# OpenMP for luding_threads.cpp alone, compiled with it but not linked to a
# runtime: its calls into the runtime are weak and resolve from the process
# (LAMMPS's OPENMP package brings one), so the plugin never loads a second
# one; without OpenMP the /omp styles run on one thread (luding_threads.h)
if(LUDING_OPENMP)
  find_package(OpenMP COMPONENTS CXX)
endif()
if(LUDING_OPENMP AND OpenMP_CXX_FOUND)
  separate_arguments(_omp_flags NATIVE_COMMAND "${OpenMP_CXX_FLAGS}")
  set_source_files_properties(lammps_src/luding_threads.cpp PROPERTIES COMPILE_OPTIONS "${_omp_flags}")
  message(STATUS "/omp styles: threads on the process's OpenMP runtime (${OpenMP_CXX_FLAGS})")
else()
  message(STATUS "/omp styles: no OpenMP, they run on one thread")
endif()

# what the Python package needs to know about the plugin it carries
file(WRITE "${CMAKE_CURRENT_BINARY_DIR}/built_for.txt"
     "${LAMMPS_VERSION_NUMBER} ${LAMMPS_VERSION_STRING}\n")
install(TARGETS ludingplugin luding_styles LIBRARY DESTINATION mesocontact/plugins)
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/built_for.txt" DESTINATION mesocontact/plugins)
