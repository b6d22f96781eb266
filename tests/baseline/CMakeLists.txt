# eval comes after baseline in the module order: the closed-loop tests score with it.
semfield_add_test(baseline_test
  SOURCES frankot_chellappa_test.cpp photometric_stereo_test.cpp surface_integration_test.cpp tsdf_fusion_test.cpp
          se_shading_test.cpp
          simulated_baselines_test.cpp)
