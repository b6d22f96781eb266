semfield_add_benchmark(sim_bench SOURCES sim_bench.cpp DEPS ${OpenCV_LIBS} nanoflann::nanoflann)
