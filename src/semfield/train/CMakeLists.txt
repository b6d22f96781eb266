semfield_add_module(train
  SOURCES schedule.cpp losses.cpp reconstruction_options.cpp training_views.cpp trainer.cpp view_renderer.cpp
  DEPS semfield_core semfield_io semfield_field semfield_physics semfield_sim semfield_render
       nlohmann_json::nlohmann_json)
