cmake_minimum_required(VERSION 3.16)
project(abical VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(ABICAL_TOP_LEVEL OFF)
if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  set(ABICAL_TOP_LEVEL ON)
endif()
option(ABICAL_BUILD_TESTS "Build the tests" ${ABICAL_TOP_LEVEL})
option(ABICAL_BUILD_BENCH "Build the benchmarks (needs Google Benchmark)" ${ABICAL_TOP_LEVEL})
option(ABICAL_BUILD_FUZZ "Build the libFuzzer targets (needs clang)" OFF)
option(ABICAL_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Ceres 2.0 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)  # --format json (header-only; Debian's nlohmann-json3-dev)
find_package(Threads REQUIRED)
# abical run's table protocols: reply patterns are PCRE2 regular expressions with
# named groups (Debian's libpcre2-dev), found through pkg-config (PCRE2 ships no CMake config).
find_package(PkgConfig REQUIRED)
pkg_check_modules(PCRE2 REQUIRED IMPORTED_TARGET libpcre2-8)
# The calibration registry (docs/registry.md): SQLite always (libsqlite3-dev),
# PostgreSQL when libpq (libpq-dev) is found.
find_package(SQLite3 REQUIRED)
# SHA-256 of provenance by OpenSSL's EVP (libssl-dev): the CPU's SHA extensions.
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
find_path(ABICAL_LIBPQ_INCLUDE_DIR libpq-fe.h PATH_SUFFIXES postgresql)
find_library(ABICAL_LIBPQ_LIBRARY pq)
if(ABICAL_LIBPQ_INCLUDE_DIR AND ABICAL_LIBPQ_LIBRARY)
  set(ABICAL_HAVE_POSTGRES ON)
  message(STATUS "libpq: ${ABICAL_LIBPQ_LIBRARY} (the registry speaks PostgreSQL)")
else()
  set(ABICAL_HAVE_POSTGRES OFF)
  message(STATUS "libpq not found: the registry is built without PostgreSQL")
endif()

if(ABICAL_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
  # Under ASan, Eigen switches to its own aligned malloc (Memory.h tests
  # __SANITIZE_ADDRESS__), but the prebuilt static libceres.a does not: mixed
  # inline instantiations then free() what Eigen's aligned malloc returned.
  # glibc's and ASan's malloc both align to 16 on x86-64, so keep plain malloc.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
endif()

# abical/version.h: the version and the git commit, regenerated at every
# build (rewritten only when it changes).
set(ABICAL_GENERATED_INCLUDE ${PROJECT_BINARY_DIR}/generated/include)
add_custom_target(abical_version
  COMMAND ${CMAKE_COMMAND} -DSRC_DIR=${PROJECT_SOURCE_DIR}
          -DIN=${PROJECT_SOURCE_DIR}/cmake/version.h.in
          -DOUT=${ABICAL_GENERATED_INCLUDE}/abical/version.h
          -DPROJECT_VERSION=${PROJECT_VERSION} -DPROJECT_VERSION_MAJOR=${PROJECT_VERSION_MAJOR}
          -DPROJECT_VERSION_MINOR=${PROJECT_VERSION_MINOR}
          -DPROJECT_VERSION_PATCH=${PROJECT_VERSION_PATCH}
          -P ${PROJECT_SOURCE_DIR}/cmake/version.cmake
  BYPRODUCTS ${ABICAL_GENERATED_INCLUDE}/abical/version.h
  COMMENT "abical/version.h")

# The library: every .cc of the module folders of src/lib (docs/architecture.md).
file(GLOB ABICAL_LIB_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/lib/*/*.cc)
add_library(abical ${ABICAL_LIB_SOURCES})
add_library(abical::abical ALIAS abical)
add_dependencies(abical abical_version)
# include/abical is the public API (installed); src/lib holds the module
# folders with their internal headers (#include "estimation/fit.h"), which the
# library, the tests and the benchmarks reach in the build tree and which are
# never installed (the CLI uses the public API only: scripts/check-layers).
target_include_directories(abical PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${ABICAL_GENERATED_INCLUDE}>
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src/lib>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(abical
  PUBLIC Eigen3::Eigen Threads::Threads
  PRIVATE Ceres::ceres yaml-cpp nlohmann_json::nlohmann_json)
target_compile_options(abical PRIVATE -Wall -Wextra)
target_link_libraries(abical PRIVATE SQLite::SQLite3 OpenSSL::Crypto)
target_link_libraries(abical PRIVATE PkgConfig::PCRE2)
if(ABICAL_HAVE_POSTGRES)
  # Only the PostgreSQL backend sees libpq (the other sources' flags stay as they are).
  set_source_files_properties(${PROJECT_SOURCE_DIR}/src/lib/registry/postgres_backend.cc
    PROPERTIES COMPILE_DEFINITIONS ABICAL_HAVE_POSTGRES=1
               INCLUDE_DIRECTORIES ${ABICAL_LIBPQ_INCLUDE_DIR})
  target_link_libraries(abical PRIVATE ${ABICAL_LIBPQ_LIBRARY})
endif()
set_target_properties(abical PROPERTIES POSITION_INDEPENDENT_CODE ON)

# The command-line tool: every .cc under src/cli.
file(GLOB ABICAL_CLI_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/cli/*.cc)
add_executable(abical_cli ${ABICAL_CLI_SOURCES})
set_target_properties(abical_cli PROPERTIES OUTPUT_NAME abical)
target_link_libraries(abical_cli PRIVATE abical::abical)
# main.cc silences glog (Ceres' logger) once; glog::glog comes with Ceres' config.
target_link_libraries(abical_cli PRIVATE glog::glog)
target_compile_options(abical_cli PRIVATE -Wall -Wextra)
# CLI11 (libcli11-dev, header-only) parses the flags behind src/cli/cli.h.
find_package(CLI11 CONFIG QUIET)
if(CLI11_FOUND)
  target_link_libraries(abical_cli PRIVATE CLI11::CLI11)
elseif(NOT EXISTS /usr/include/CLI/CLI.hpp)
  message(FATAL_ERROR "CLI11 not found (Debian: libcli11-dev)")
endif()
# BUILD_SHARED_LIBS=ON: the installed executable finds the installed libabical.so.
include(GNUInstallDirs)
if(BUILD_SHARED_LIBS)
  set_target_properties(abical_cli PROPERTIES INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
endif()

# Install with an exported config so that find_package(abical) works.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
install(TARGETS abical abical_cli EXPORT abicalTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/abical DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES ${ABICAL_GENERATED_INCLUDE}/abical/version.h
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/abical)
install(EXPORT abicalTargets NAMESPACE abical:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/abical)
configure_package_config_file(cmake/abicalConfig.cmake.in
  ${PROJECT_BINARY_DIR}/abicalConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/abical)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/abicalConfigVersion.cmake
  COMPATIBILITY SameMajorVersion)
install(FILES ${PROJECT_BINARY_DIR}/abicalConfig.cmake ${PROJECT_BINARY_DIR}/abicalConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/abical)

add_subdirectory(python)
include(cmake/packaging.cmake)  # after python/: the package depends on what is built

if(ABICAL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(ABICAL_BUILD_BENCH)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_subdirectory(bench)
  else()
    message(STATUS "Google Benchmark not found: bench/ is not built")
  endif()
endif()
if(ABICAL_BUILD_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
