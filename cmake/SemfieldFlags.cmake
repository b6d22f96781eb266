# Compiler flags shared by every target of the project.
add_library(semfield_flags INTERFACE)
target_compile_options(semfield_flags INTERFACE -Wall -Wextra -Wno-unused-parameter
  # GCC 12 reports false -Wrestrict positives inside std::string at -O3 (GCC bug 105329).
  $<$<CXX_COMPILER_ID:GNU>:-Wno-restrict>)
if(SEMFIELD_ARCH)
  target_compile_options(semfield_flags INTERFACE -march=${SEMFIELD_ARCH})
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
