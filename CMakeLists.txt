# Builds ludingplugin.so (pair_style gran/luding) against the LAMMPS that
# Python sees: the PyPI wheel lammps[mpi]==2025.7.22.4.0 with the mpich
# wheel's MPI.  `pip install .` runs this through scikit-build-core and
# installs the plugin inside the mesocontact package.
#
# Options:
#   -DLAMMPS_SOURCE_DIR=<lammps/src>  use the real headers of a LAMMPS tree
#                                     (fix_neigh_history.h, lammpsplugin.h)
cmake_minimum_required(VERSION 3.20)
project(mesocontact LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

set(LAMMPS_SOURCE_DIR "" CACHE PATH "optional LAMMPS src/ tree whose headers replace our declarations")
option(LUDING_NORMAL_ONLY "benchmark build: compile only the plain normal-force kernel" OFF)
option(LUDING_OPENMP "threads for the /omp styles on the process's OpenMP runtime" ON)

# --- where the wheels are (also inside pip's isolated build environment) ---
find_package(Python COMPONENTS Interpreter REQUIRED)
execute_process(
  COMMAND "${Python_EXECUTABLE}" "${CMAKE_CURRENT_SOURCE_DIR}/cmake/locate_lammps.py"
  OUTPUT_VARIABLE _located RESULT_VARIABLE _located_rc ERROR_VARIABLE _located_err
  OUTPUT_STRIP_TRAILING_WHITESPACE)
if(NOT _located_rc EQUAL 0)
  message(FATAL_ERROR "could not locate the lammps and mpich wheels with ${Python_EXECUTABLE}:\n"
                      "${_located_err}\ninstall them first: pip install 'lammps[mpi]==2025.7.22.4.0'")
endif()
string(REPLACE "\n" ";" _located "${_located}")
foreach(_line IN LISTS _located)
  if(_line MATCHES "^([A-Z_]+)=(.*)$")
    set(${CMAKE_MATCH_1} "${CMAKE_MATCH_2}")
  endif()
endforeach()

# --- the wheel's own LAMMPS config: version, headers, compile definitions ---
# The wheel keeps its config in lammps/cmake/LAMMPS/, but the config locates
# the package three directories up, as if it sat in <prefix>/lib/cmake/LAMMPS.
# Stage a copy in that shape, with the prefix entries linked to the wheel.
get_filename_component(_wheel_root "${LAMMPS_CMAKE_DIR}/../.." ABSOLUTE)
set(_stage "${CMAKE_CURRENT_BINARY_DIR}/lammps-wheel-prefix")
file(MAKE_DIRECTORY "${_stage}/lib/cmake")
file(COPY "${LAMMPS_CMAKE_DIR}" DESTINATION "${_stage}/lib/cmake")
foreach(_entry lmp phana liblammps.so.0 include)
  file(CREATE_LINK "${_wheel_root}/${_entry}" "${_stage}/${_entry}" SYMBOLIC)
endforeach()
# its config asks for MPI; point FindMPI at the mpich wheel's compiler wrapper
set(MPI_CXX_COMPILER "${MPICH_MPICXX}" CACHE FILEPATH "mpich wheel's mpicxx")
find_package(LAMMPS CONFIG REQUIRED PATHS "${_stage}/lib/cmake/LAMMPS" NO_DEFAULT_PATH)
message(STATUS "LAMMPS ${LAMMPS_VERSION} from ${LAMMPS_CMAKE_DIR}")

# "2025.7.22.4" -> "22 Jul 2025", the string LAMMPS reports as lmp->version
string(REPLACE "." ";" _v "${LAMMPS_VERSION}")
list(GET _v 0 _year)
list(GET _v 1 _month)
list(GET _v 2 _day)
set(_months Jan Feb Mar Apr May Jun Jul Aug Sep Oct Nov Dec)
math(EXPR _month_index "${_month} - 1")
list(GET _months ${_month_index} _month_name)
set(LUDING_LAMMPS_VERSION "${_day} ${_month_name} ${_year}")
message(STATUS "gran/luding is built for LAMMPS version '${LUDING_LAMMPS_VERSION}'")

add_library(ludingplugin MODULE
  lammps_src/luding_plugin.cpp
  lammps_src/luding_coeffs.cpp
  lammps_src/pair_gran_luding.cpp
  lammps_src/pair_gran_luding_setup.cpp
  lammps_src/pair_gran_luding_restart.cpp
  lammps_src/fix_luding_companion.cpp
  lammps_src/fix_wall_gran_luding.cpp
  lammps_src/fix_wall_gran_luding_contact.cpp
  lammps_src/fix_wall_gran_luding_history.cpp
  lammps_src/luding_threads.cpp
  lammps_src/pair_gran_luding_omp.cpp
  lammps_src/fix_wall_gran_luding_omp.cpp)
set_target_properties(ludingplugin PROPERTIES PREFIX "" SUFFIX ".so")
target_compile_definitions(ludingplugin PRIVATE
  $<$<BOOL:${LUDING_NORMAL_ONLY}>:LUDING_NORMAL_ONLY>
  LUDING_LAMMPS_VERSION="${LUDING_LAMMPS_VERSION}"
  $<TARGET_PROPERTY:LAMMPS::lammps,INTERFACE_COMPILE_DEFINITIONS>)
if(LAMMPS_SOURCE_DIR)
  if(NOT EXISTS "${LAMMPS_SOURCE_DIR}/fix_neigh_history.h")
    message(FATAL_ERROR "LAMMPS_SOURCE_DIR=${LAMMPS_SOURCE_DIR} has no fix_neigh_history.h")
  endif()
  target_include_directories(ludingplugin PRIVATE "${LAMMPS_SOURCE_DIR}")
endif()
# the wheel's headers sit in include/lammps/ and include each other by bare name
get_target_property(_lammps_include LAMMPS::lammps INTERFACE_INCLUDE_DIRECTORIES)
target_include_directories(ludingplugin PRIVATE
  lammps_src
  "${_lammps_include}/lammps"
  "${MPICH_INCLUDE}")
# LAMMPS and MPI symbols resolve from the process that loads the plugin
# (lmp or liblammps.so opened by Python), so we link neither
target_compile_options(ludingplugin PRIVATE -Wall -Wextra -Wno-unused-parameter)
# Release flags, measured on the chute benchmark (BENCHMARKS.md):
# -O2 after CMake's -O3, and no straight-line (SLP) vectorisation: packing the
# contact code's 3-vectors into SIMD pairs adds shuffles and stack spills, and
# -O3 ran ~18% more instructions in the friction kernel; -fno-math-errno
# (nothing here reads errno) lets sqrt compile to one instruction without a
# library-call fallback.  Together ~8% less Pair time with friction.
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU")
  target_compile_options(ludingplugin PRIVATE
    "$<$<CONFIG:Release>:-O2;-fno-tree-slp-vectorize;-fno-math-errno>")
elseif(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  target_compile_options(ludingplugin PRIVATE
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

install(TARGETS ludingplugin LIBRARY DESTINATION mesocontact/plugins)
