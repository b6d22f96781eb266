semfield_add_module(acquisition
  SOURCES tiff_file.cpp vendor_metadata.cpp import.cpp vendor_tiffs.cpp colmap_model.cpp
  DEPS semfield_core semfield_io TIFF::TIFF nlohmann_json::nlohmann_json fmt::fmt)
