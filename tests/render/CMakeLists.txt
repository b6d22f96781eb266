semfield_add_test(render_test SOURCES neus_test.cpp compositing_test.cpp occupancy_test.cpp
                  ray_marcher_test.cpp DEPS nlohmann_json::nlohmann_json)
