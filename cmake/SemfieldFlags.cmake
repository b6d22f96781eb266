# Compiler flags shared by every target of the project.
add_library(semfield_flags INTERFACE)
target_compile_options(semfield_flags INTERFACE -Wall -Wextra -Wno-unused-parameter
  # GCC 12 reports false -Wrestrict positives inside std::string at -O3 (GCC bug 105329).
  $<$<CXX_COMPILER_ID:GNU>:-Wno-restrict>)
set(semfield_march "${SEMFIELD_ARCH}")
if(semfield_march STREQUAL "auto")
  set(semfield_march "x86-64-v3")
  if(NOT CMAKE_CROSSCOMPILING AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
    try_run(semfield_level_ran semfield_level_built SOURCE_FROM_CONTENT x86_level.cpp [=[
#include <cstdio>
int main() {
  __builtin_cpu_init();
  std::puts(__builtin_cpu_supports("x86-64-v4") ? "x86-64-v4"
            : __builtin_cpu_supports("x86-64-v3") ? "x86-64-v3" : "");
}
]=] RUN_OUTPUT_VARIABLE semfield_level)
    if(semfield_level_built AND semfield_level_ran EQUAL 0)
      string(STRIP "${semfield_level}" semfield_march)
    endif()
  endif()
  message(STATUS "semfield: -march=${semfield_march} (SEMFIELD_ARCH=auto: the build machine's level)")
endif()
if(semfield_march)
  target_compile_options(semfield_flags INTERFACE -march=${semfield_march})
endif()
if(CMAKE_BUILD_TYPE STREQUAL "Release")
  # -O3 rather than CMake's default -O2 for Release; no -ffast-math: the gradient checks
  # and NaN handling (depth maps use NaN for "no data") need IEEE semantics.
  target_compile_options(semfield_flags INTERFACE -O3)
endif()
if(SEMFIELD_SANITIZE)
  target_compile_options(semfield_flags INTERFACE -fsanitize=${SEMFIELD_SANITIZE}
                                                  -fno-omit-frame-pointer -fno-sanitize-recover=all)
  target_link_options(semfield_flags INTERFACE -fsanitize=${SEMFIELD_SANITIZE})
endif()
