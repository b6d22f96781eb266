semfield_add_module(coarse
  SOURCES features.cpp bundle_adjustment.cpp stereo.cpp segment_azimuths.cpp coarse_geometry.cpp
          tilt_estimation.cpp
  DEPS semfield_core semfield_io semfield_geometry semfield_sim semfield_baseline ${OpenCV_LIBS}
       Ceres::ceres spdlog::spdlog fmt::fmt OpenMP::OpenMP_CXX)
