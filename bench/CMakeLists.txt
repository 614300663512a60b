# One benchmark executable from every *_bench.cc; run by scripts/bench.
file(GLOB ABICAL_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cc)
add_executable(abical_bench ${ABICAL_BENCH_SOURCES})
target_link_libraries(abical_bench PRIVATE abical::abical benchmark::benchmark benchmark::benchmark_main)
target_compile_definitions(abical_bench PRIVATE ABICAL_CLI="$<TARGET_FILE:abical_cli>"
  ABICAL_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")
