semfield_add_test(coarse_test
  SOURCES textured_scene.cpp features_test.cpp bundle_adjustment_test.cpp stereo_test.cpp
          segment_azimuths_test.cpp tilt_estimation_test.cpp
          coarse_geometry_test.cpp
  DEPS nlohmann_json::nlohmann_json)
