semfield_add_module(acquisition
  SOURCES tiff_file.cpp image_files.cpp vendor_metadata.cpp import.cpp vendor_tiffs.cpp
          calibrated_cameras.cpp
  DEPS semfield_core semfield_io semfield_coarse TIFF::TIFF ${OpenCV_LIBS} pugixml::pugixml
       nlohmann_json::nlohmann_json fmt::fmt)
