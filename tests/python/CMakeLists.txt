# The Python package's tests (pytest from Debian, against the build tree's package), one
# ctest entry per file so that they run side by side.
if(NOT SEMFIELD_BUILD_PYTHON)
  return()
endif()
foreach(name dataset reconstruct model evaluate workflows docs)
  add_test(NAME python.${name}
           COMMAND "${Python3_EXECUTABLE}" -m pytest -q -p no:cacheprovider
                   "${CMAKE_CURRENT_SOURCE_DIR}/test_${name}.py")
  set_tests_properties(python.${name} PROPERTIES
    ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;SEMFIELD_CLI=$<TARGET_FILE:semfield_cli>;OMP_NUM_THREADS=2;MPLBACKEND=Agg"
    TIMEOUT 900)
endforeach()
