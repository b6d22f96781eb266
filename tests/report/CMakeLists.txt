semfield_add_test(report_test SOURCES report_test.cpp DEPS nlohmann_json::nlohmann_json)

# The report page in Debian's chromium (headless), driven by Playwright-core from web/.
find_program(SEMFIELD_NODE node REQUIRED)
add_test(NAME report.browser
         COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/browser_test.sh" "$<TARGET_FILE:semfield_cli>"
                 "${CMAKE_CURRENT_BINARY_DIR}/browser")
set_tests_properties(report.browser PROPERTIES ENVIRONMENT "OMP_NUM_THREADS=2" TIMEOUT 600)
