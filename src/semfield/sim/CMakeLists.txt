semfield_add_module(sim
  SOURCES specimens.cpp view_synthesis.cpp simulated_coarse.cpp simulate.cpp
  DEPS semfield_core semfield_io semfield_physics semfield_geometry OpenMP::OpenMP_CXX
       nlohmann_json::nlohmann_json spdlog::spdlog)
