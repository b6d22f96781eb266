semfield_add_test(physics_test
  SOURCES bse_model_test.cpp detector_test.cpp se_model_test.cpp
  DEPS nlohmann_json::nlohmann_json)
