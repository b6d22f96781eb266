semfield_add_benchmark(field_bench SOURCES field_bench.cpp DEPS OpenMP::OpenMP_CXX)

# The same model in LibTorch's CPU autograd, for comparison (SPEC §12). Built only where
# LibTorch is installed, so that neither the tests nor CI need it.
find_package(Torch QUIET)
if(Torch_FOUND)
  semfield_add_benchmark(field_torch_bench SOURCES field_torch_bench.cpp DEPS ${TORCH_LIBRARIES})
endif()
