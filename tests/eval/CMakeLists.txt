semfield_add_test(eval_test SOURCES bse_metrics_test.cpp surface_metrics_test.cpp rigid_alignment_test.cpp view_metrics_test.cpp
  DEPS nlohmann_json::nlohmann_json)
