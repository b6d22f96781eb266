semfield_add_module(pipeline
  SOURCES reconstruct.cpp reconstruction_outputs.cpp
  DEPS semfield_core semfield_io semfield_geometry semfield_train semfield_mesh
       nlohmann_json::nlohmann_json spdlog::spdlog fmt::fmt)
