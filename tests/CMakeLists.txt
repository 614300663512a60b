find_package(GTest REQUIRED)
include(GoogleTest)

# One test executable per *_test.cc (so a helper adding a test touches no
# list), all sharing one small support library.
file(GLOB ABICAL_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
add_library(abical_test_support STATIC test_support.cc)
target_link_libraries(abical_test_support PUBLIC abical::abical GTest::gtest)
target_compile_definitions(abical_test_support PUBLIC
  ABICAL_CLI="$<TARGET_FILE:abical_cli>"
  ABICAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  ABICAL_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")
# The registry's PostgreSQL tests run against a throw-away cluster: a ctest
# fixture starts it (initdb into this build folder, unix socket only) and
# stops it; without Debian's postgresql package they skip with the reason.
set(ABICAL_PG_DIR ${CMAKE_CURRENT_BINARY_DIR}/pg_cluster)
add_test(NAME pg_cluster_start
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/pg_cluster.sh start ${ABICAL_PG_DIR})
add_test(NAME pg_cluster_stop
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/pg_cluster.sh stop ${ABICAL_PG_DIR})
set_tests_properties(pg_cluster_start PROPERTIES FIXTURES_SETUP pg_cluster)
set_tests_properties(pg_cluster_stop PROPERTIES FIXTURES_CLEANUP pg_cluster)

foreach(src ${ABICAL_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE abical_test_support GTest::gtest_main)
  if(name STREQUAL "json_output_test" OR name STREQUAL "export_test")  # read JSON (and YAML)
    target_link_libraries(${name} PRIVATE yaml-cpp nlohmann_json::nlohmann_json)
  endif()
  add_dependencies(${name} abical_cli)
  if(name MATCHES "^registry")  # the calibration registry: SQLite and the PostgreSQL fixture
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600
      FIXTURES_REQUIRED pg_cluster ENVIRONMENT "ABICAL_TEST_PG_DIR=${ABICAL_PG_DIR}")
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
  endif()
endforeach()

# The README's library example, built and run with the tests so that it keeps compiling.
add_executable(calibrate_example ${PROJECT_SOURCE_DIR}/docs/examples/calibrate_example.cc)
target_link_libraries(calibrate_example PRIVATE abical::abical)
add_test(NAME calibrate_example
  COMMAND calibrate_example ${PROJECT_SOURCE_DIR}/configs/eight_position.yaml
          ${PROJECT_SOURCE_DIR}/datasets/abi_eight.csv)

# Every installed header includes only installed headers (never src/lib's).
add_test(NAME public_headers
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
          -P ${PROJECT_SOURCE_DIR}/cmake/check_public_headers.cmake)

# cmake --install into a temporary prefix: LICENSE, share/abical/ examples, man pages,
# bash completion, and a calibration by the installed executable.
add_test(NAME install_layout COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${PROJECT_BINARY_DIR})
# scripts/check-docs finds planted problems (issue numbers, ../shared, sizes, links) by file:line.
add_test(NAME check_docs_script
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_docs_test.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(check_docs_script PROPERTIES TIMEOUT 60)

# The JSON results validate against docs/result.schema.json (python3-jsonschema).
if(NOT Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)  # Debian's, where python3-jsonschema is
endif()
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME result_schema
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/validate_results.py
            $<TARGET_FILE:abical_cli> ${PROJECT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/../shared)
endif()

# The Python module (python/): its unittest suite against the CLI's numbers.
if(ABICAL_PYTHON AND Python3_Interpreter_FOUND)
  add_test(NAME python_module
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/python/test_abical.py)
  set_tests_properties(python_module PROPERTIES ENVIRONMENT
    "PYTHONPATH=${ABICAL_PYTHON_PATH};ABICAL_CLI=$<TARGET_FILE:abical_cli>;ABICAL_SOURCE_DIR=${PROJECT_SOURCE_DIR};ABICAL_SHARED_DIR=${PROJECT_SOURCE_DIR}/../shared")
  # pyproject.toml: pip install --no-build-isolation . into a throw-away venv, import, one
  # call (builds abical_python in this tree: no new configure). Skips without venv/pip.
  add_test(NAME python_pip_install
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/pip_install_test.sh ${PROJECT_BINARY_DIR}
            ${PROJECT_SOURCE_DIR} ${Python3_EXECUTABLE})
  # The lock: the pip build may relink build/python's module while python_module imports it.
  set_tests_properties(python_pip_install PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600
    RESOURCE_LOCK abical_python_module)
  set_tests_properties(python_module PROPERTIES RESOURCE_LOCK abical_python_module)
endif()
