semfield_add_module(pipeline
  SOURCES reconstruct.cpp reconstruction_outputs.cpp settings.cpp evaluation.cpp result_folder.cpp
          depth_drift.cpp
  DEPS semfield_core semfield_io semfield_geometry semfield_train semfield_mesh
       semfield_eval nlohmann_json::nlohmann_json yaml-cpp spdlog::spdlog fmt::fmt)
