# The report page's viewer: web/viewer.js bundled with three.js from npm (web/package.json,
# installed by scripts/install-deps.sh) by esbuild into one script, which the library embeds.
set(web "${PROJECT_SOURCE_DIR}/web")
set(esbuild "${web}/node_modules/.bin/esbuild")
if(NOT EXISTS "${esbuild}" OR NOT EXISTS "${web}/node_modules/three/package.json")
  message(FATAL_ERROR "${web}/node_modules lacks esbuild or three: run scripts/install-deps.sh "
                      "(it runs 'npm ci' in web/)")
endif()
set(bundle "${CMAKE_CURRENT_BINARY_DIR}/viewer.bundle.js")
set(embedded "${CMAKE_CURRENT_BINARY_DIR}/viewer_script.cpp")
add_custom_command(
  OUTPUT "${embedded}"
  COMMAND "${esbuild}" "${web}/viewer.js" --bundle --minify --format=iife --target=es2020
          --legal-comments=eof --log-level=warning "--outfile=${bundle}"
  COMMAND "${CMAKE_COMMAND}" "-DINPUT=${bundle}" "-DOUTPUT=${embedded}" -DSYMBOL=kViewerScript
          -P "${PROJECT_SOURCE_DIR}/cmake/EmbedText.cmake"
  DEPENDS "${web}/viewer.js" "${web}/package-lock.json" "${PROJECT_SOURCE_DIR}/cmake/EmbedText.cmake"
  COMMENT "Bundling the report's 3D viewer (three.js) with esbuild"
  VERBATIM)

semfield_add_module(report
  SOURCES report.cpp report_page.cpp "${embedded}"
  DEPS semfield_core semfield_io semfield_plot semfield_physics semfield_geometry semfield_mesh
       semfield_measure semfield_pipeline ${OpenCV_LIBS} nlohmann_json::nlohmann_json
       spdlog::spdlog fmt::fmt OpenMP::OpenMP_CXX)
