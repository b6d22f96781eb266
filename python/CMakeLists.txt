# The Python package `semfield` (pybind11): the extension _semfield and the package's .py and
# .pyi files, laid out in ${PROJECT_BINARY_DIR}/python/semfield so that
# PYTHONPATH=build/python imports it; `cmake --install` puts it into SEMFIELD_PYTHON_DIR.
find_package(pybind11 CONFIG REQUIRED)
set(package_dir "${PROJECT_BINARY_DIR}/python/semfield")
pybind11_add_module(_semfield bindings.cpp)
target_link_libraries(_semfield PRIVATE semfield nlohmann_json::nlohmann_json fmt::fmt)
set_target_properties(_semfield PROPERTIES LIBRARY_OUTPUT_DIRECTORY "${package_dir}")
set(package_files semfield/__init__.py semfield/_semfield.pyi semfield/py.typed)
foreach(file IN LISTS package_files)
  configure_file("${file}" "${PROJECT_BINARY_DIR}/python/${file}" COPYONLY)
endforeach()

# Relative to the install prefix: where the interpreter looks under it (Debian's python
# reads PREFIX/lib/python3.X/dist-packages for /usr/local; others site-packages).
if(NOT SEMFIELD_PYTHON_DIR)
  execute_process(
    COMMAND "${Python3_EXECUTABLE}" -c
            "import sysconfig; local = 'posix_local' in sysconfig.get_scheme_names(); print(sysconfig.get_path('platlib', 'posix_local' if local else 'posix_prefix', vars={'base': '', 'platbase': ''}).lstrip('/').removeprefix('local/'))"
    OUTPUT_VARIABLE SEMFIELD_PYTHON_DIR OUTPUT_STRIP_TRAILING_WHITESPACE)
endif()
install(TARGETS _semfield LIBRARY DESTINATION "${SEMFIELD_PYTHON_DIR}/semfield")
install(FILES ${package_files} DESTINATION "${SEMFIELD_PYTHON_DIR}/semfield")
