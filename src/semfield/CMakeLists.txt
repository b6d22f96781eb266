# The modules, in SEMFIELD_MODULE_ORDER (the top-level CMakeLists.txt).
foreach(module IN LISTS SEMFIELD_MODULE_ORDER)
  add_subdirectory(${module})
endforeach()

get_property(modules GLOBAL PROPERTY SEMFIELD_MODULES)
# What the CLI, the tests and the benchmarks link: every module, every header.
add_library(semfield INTERFACE)
list(GET SEMFIELD_MODULE_ORDER -1 top)
target_include_directories(semfield INTERFACE "${PROJECT_BINARY_DIR}/module_include/${top}")
target_link_libraries(semfield INTERFACE ${modules})
