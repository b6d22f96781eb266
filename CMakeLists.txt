cmake_minimum_required(VERSION 3.25)
project(semfield VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SEMFIELD_BUILD_TESTS "Build the GoogleTest suite" ON)
option(SEMFIELD_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(SEMFIELD_FUZZ "Build libFuzzer targets (needs clang)" OFF)
option(SEMFIELD_BUILD_PYTHON "Build the Python package (pybind11)" ON)
set(SEMFIELD_SANITIZE "" CACHE STRING "Comma-separated sanitizers, e.g. address,undefined")
# "auto": the highest x86-64 level the build machine runs, x86-64-v4 (AVX-512) or x86-64-v3
# (AVX2 + FMA; Haswell / Zen 1 and later), as GROMACS picks its SIMD level; the field's
# kernels are faster with AVX-512 (bench/README.md "Field"). A binary runs only on machines
# of that level: set a level (or "" for the compiler's default) to build for others.
set(SEMFIELD_ARCH "auto" CACHE STRING "Value of -march (auto: the build machine's x86-64 level; empty: compiler default)")

if(SEMFIELD_BUILD_PYTHON)
  # The static libraries go into the extension module too: position-independent code, and
  # no semantic interposition, so that calls within the library stay direct and inlinable
  # as in the executables (bench/README.md "Field" measures the field built so).
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
  add_compile_options(-fno-semantic-interposition)
  # Debian's interpreter, whose numpy, pytest and matplotlib the package is tested with
  # (another python3 may come first on PATH).
  if(NOT Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3)
  endif()
  find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
endif()
list(APPEND CMAKE_MODULE_PATH "${PROJECT_SOURCE_DIR}/cmake")
include(SemfieldFlags)
include(SemfieldDependencies)

# Modules in dependency order. A module sees the headers of itself and of the modules before
# it, and no others: semfield_add_module gives each module an include folder of links to
# exactly those (build/module_include/<module>), so that an upward include fails to compile,
# and refuses a dependency on a later module (tests/layering probes it).
set(SEMFIELD_MODULE_ORDER core io plot field physics geometry render mesh sim train baseline coarse acquisition eval measure
                          pipeline report workflow)
add_subdirectory(src/semfield)
add_subdirectory(apps/semfield)
if(SEMFIELD_BUILD_PYTHON)
  add_subdirectory(python)
endif()
if(SEMFIELD_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SEMFIELD_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(SEMFIELD_FUZZ OR SEMFIELD_BUILD_TESTS)
  add_subdirectory(fuzz)
endif()
