semfield_add_test(sim_test SOURCES view_synthesis_test.cpp simulate_test.cpp)
semfield_add_test(mesh_io_test SOURCES mesh_io_test.cpp)
