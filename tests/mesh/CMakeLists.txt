semfield_add_test(mesh_test SOURCES extract_test.cpp)
