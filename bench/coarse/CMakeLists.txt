# Not a Google Benchmark: one measurement of a whole stage on a dataset, run by hand
# (bench/README.md, "Coarse geometry").
add_executable(pose_refinement_bench pose_refinement_bench.cpp)
target_link_libraries(pose_refinement_bench PRIVATE semfield)
