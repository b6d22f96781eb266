# cmake -DCOMPILER=... -DINCLUDE=<a module's include folder> -DHEADER=semfield/<m>/<h>.h
#       -DEXPECT=found|missing -DWORK=<folder> -P compile_probe.cmake
# Compiles `#include "HEADER"` (preprocessing only) with nothing but INCLUDE on the include
# path. EXPECT=missing: it must fail because HEADER is not found; EXPECT=found: HEADER must be
# found (what it includes in turn, e.g. Eigen, may be missing: only its own lookup counts).
file(MAKE_DIRECTORY "${WORK}")
string(MAKE_C_IDENTIFIER "${HEADER}" name)
set(source "${WORK}/${name}.cpp")
file(WRITE "${source}" "#include \"${HEADER}\"\n")
execute_process(COMMAND "${COMPILER}" -std=c++20 -E -I "${INCLUDE}" "${source}"
                RESULT_VARIABLE status OUTPUT_QUIET ERROR_VARIABLE err)
string(FIND "${err}" "${HEADER}: No such file" not_found)
if(EXPECT STREQUAL "found" AND NOT not_found EQUAL -1)
  message(FATAL_ERROR "${HEADER} is not visible through ${INCLUDE}:\n${err}")
elseif(EXPECT STREQUAL "missing" AND not_found EQUAL -1)
  message(FATAL_ERROR "${HEADER} is visible through ${INCLUDE}: an upward include was not "
                      "refused (status ${status})\n${err}")
endif()
