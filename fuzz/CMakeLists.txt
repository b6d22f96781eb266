# libFuzzer targets (configure with CXX=clang++ -DSEMFIELD_FUZZ=ON). Run e.g.
#   ./build-fuzz/fuzz/npz_fuzzer -max_total_time=60 fuzz/corpus
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "SEMFIELD_FUZZ needs clang (libFuzzer); configure with CXX=clang++")
endif()
add_executable(npz_fuzzer npz_fuzzer.cpp)
target_link_libraries(npz_fuzzer PRIVATE semfield_io)
target_compile_options(npz_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_options(npz_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
