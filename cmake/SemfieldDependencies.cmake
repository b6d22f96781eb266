# All dependencies come from Debian 12 packages (see README.md for the apt-get line).
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(embree 3 REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(libzip REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(spdlog REQUIRED)
find_package(fmt REQUIRED)
find_package(nanoflann REQUIRED)
find_package(Threads REQUIRED)

# OpenVDB ships a find-module (not a config) in lib/<multiarch>/cmake/OpenVDB.
if(CMAKE_LIBRARY_ARCHITECTURE)
  list(APPEND CMAKE_MODULE_PATH "/usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/cmake/OpenVDB")
endif()
list(APPEND CMAKE_MODULE_PATH "/usr/lib/cmake/OpenVDB" "/usr/local/lib/cmake/OpenVDB")
find_package(OpenVDB QUIET)

# semfield_add_module(NAME SOURCES ... DEPS ...): one static library per module of src/.
function(semfield_add_module name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_library(semfield_${name} STATIC ${ARG_SOURCES})
  target_include_directories(semfield_${name} PUBLIC "${PROJECT_SOURCE_DIR}/src")
  target_link_libraries(semfield_${name} PUBLIC semfield_flags ${ARG_DEPS})
  set_property(GLOBAL APPEND PROPERTY SEMFIELD_MODULES semfield_${name})
endfunction()
