# Fuzz targets, one per parser of untrusted input: <name>_fuzzer.cpp defines
# LLVMFuzzerTestOneInput. Each is always built as a replay driver (replay_main.cpp) that runs
# the corpus in corpus/<name>/ once, with any compiler; ctest runs them as Fuzz.<name>. With
# clang and SEMFIELD_FUZZ=ON each is also a libFuzzer binary <name>_fuzzer:
# scripts/fuzz.sh builds them and fuzzes each for a bounded time (docs/reliability.md).
set(SEMFIELD_FUZZ_TARGETS npz png manifest config mesh parameters checkpoint tiff cameras views_csv
    photometric export)
set(checkpoint_extra_sources ${PROJECT_SOURCE_DIR}/tests/io/sample_dataset.cpp)
set(checkpoint_extra_includes ${PROJECT_SOURCE_DIR}/tests/io)
foreach(name views_csv photometric)
  set(${name}_extra_sources ${checkpoint_extra_sources})
  set(${name}_extra_includes ${checkpoint_extra_includes})
endforeach()

function(semfield_add_fuzz_target name kind)
  set(target ${name}_${kind})
  if(kind STREQUAL "replay")
    add_executable(${target} ${name}_fuzzer.cpp replay_main.cpp ${${name}_extra_sources})
  else()
    add_executable(${target} ${name}_fuzzer.cpp ${${name}_extra_sources})
    target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  endif()
  target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}
                                               ${${name}_extra_includes})
  target_link_libraries(${target} PRIVATE semfield semfield_flags yaml-cpp fmt::fmt)
endfunction()

foreach(name IN LISTS SEMFIELD_FUZZ_TARGETS)
  if(SEMFIELD_FUZZ)
    if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
      message(FATAL_ERROR "SEMFIELD_FUZZ needs clang (libFuzzer); configure with CXX=clang++")
    endif()
    semfield_add_fuzz_target(${name} fuzzer)
  endif()
  if(SEMFIELD_BUILD_TESTS)
    semfield_add_fuzz_target(${name} replay)
    add_test(NAME Fuzz.${name} COMMAND ${name}_replay ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
    set_tests_properties(Fuzz.${name} PROPERTIES ENVIRONMENT "OMP_NUM_THREADS=2")
  endif()
endforeach()
