# Modules in dependency order: each one may use only those listed before it.
set(SEMFIELD_MODULE_ORDER core io field physics sim render train mesh baseline eval)
foreach(module IN LISTS SEMFIELD_MODULE_ORDER)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt")
    add_subdirectory(${module})
  endif()
endforeach()

get_property(modules GLOBAL PROPERTY SEMFIELD_MODULES)
add_library(semfield INTERFACE)
target_link_libraries(semfield INTERFACE ${modules})
