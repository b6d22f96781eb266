semfield_add_test(sim_test SOURCES view_synthesis_test.cpp simulate_test.cpp)
