# Runs the semfield program itself, as a user would.
semfield_add_test(cli_test SOURCES cli_test.cpp ../io/sample_dataset.cpp)
target_include_directories(cli_test PRIVATE "${PROJECT_SOURCE_DIR}/tests/io")
target_compile_definitions(cli_test PRIVATE SEMFIELD_CLI="$<TARGET_FILE:semfield_cli>")
add_dependencies(cli_test semfield_cli)

semfield_add_test(cli_baseline_test SOURCES cli_baseline_test.cpp DEPS nlohmann_json::nlohmann_json)
target_compile_definitions(cli_baseline_test PRIVATE SEMFIELD_CLI="$<TARGET_FILE:semfield_cli>")
add_dependencies(cli_baseline_test semfield_cli)

semfield_add_test(cli_reliability_test SOURCES cli_reliability_test.cpp)
target_compile_definitions(cli_reliability_test PRIVATE SEMFIELD_CLI="$<TARGET_FILE:semfield_cli>")
add_dependencies(cli_reliability_test semfield_cli)

semfield_add_test(cli_workflow_test SOURCES cli_workflow_test.cpp DEPS nlohmann_json::nlohmann_json)
target_compile_definitions(cli_workflow_test PRIVATE SEMFIELD_CLI="$<TARGET_FILE:semfield_cli>")
add_dependencies(cli_workflow_test semfield_cli)
