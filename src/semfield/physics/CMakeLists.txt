semfield_add_module(physics
  SOURCES bse_model.cpp detector.cpp se_model.cpp
  DEPS semfield_core)
