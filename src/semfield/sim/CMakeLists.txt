semfield_add_module(sim
  SOURCES ray_caster.cpp specimens.cpp shadows.cpp view_renderer.cpp coarse_geometry.cpp
          simulate.cpp
  DEPS semfield_core semfield_io semfield_physics embree OpenMP::OpenMP_CXX
       nlohmann_json::nlohmann_json spdlog::spdlog)
