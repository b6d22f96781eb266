semfield_add_test(core_test SOURCES camera_test.cpp stage_test.cpp scene_box_test.cpp memory_budget_test.cpp
  parallel_test.cpp form_removal_test.cpp)
