semfield_add_module(train
  SOURCES schedule.cpp losses.cpp training_options.cpp training_views.cpp model.cpp
          model_rendering.cpp trainer.cpp predicted_shadows.cpp solid_prior.cpp settings_table.cpp
  DEPS semfield_core semfield_io semfield_field semfield_physics semfield_geometry semfield_render
       nlohmann_json::nlohmann_json fmt::fmt)
