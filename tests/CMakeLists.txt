find_package(GTest REQUIRED)
include(GoogleTest)

# semfield_add_test(NAME SOURCES ... [DEPS ...]): one GoogleTest program, registered with
# ctest test by test. Test data (tests/data) is found through SEMFIELD_TEST_DATA_DIR.
function(semfield_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE semfield semfield_test_support ${ARG_DEPS} GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    SEMFIELD_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data")
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST
    PROPERTIES ENVIRONMENT "OMP_NUM_THREADS=2")
endfunction()

add_library(semfield_test_support STATIC support/temp_dir.cpp support/small_terrace.cpp
            support/small_pollen.cpp)
target_include_directories(semfield_test_support PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(semfield_test_support PUBLIC semfield GTest::gtest)

set(SEMFIELD_TEST_MODULES layering core io plot acquisition field physics geometry sim render train mesh baseline coarse eval measure pipeline report workflow apps python batch)
foreach(module IN LISTS SEMFIELD_TEST_MODULES)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt")
    add_subdirectory(${module})
  endif()
endforeach()
