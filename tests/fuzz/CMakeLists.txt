# libFuzzer targets for the file readers. Built only with -DABICAL_BUILD_FUZZ=ON
# and clang (scripts/fuzz does both); the library is then instrumented for
# coverage, and everything runs under ASan + UBSan.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "ABICAL_BUILD_FUZZ needs clang (CXX=clang++): libFuzzer is part of clang")
endif()

set(ABICAL_FUZZ_FLAGS -fsanitize=address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
target_compile_options(abical PRIVATE -fsanitize=fuzzer-no-link ${ABICAL_FUZZ_FLAGS})

file(GLOB ABICAL_FUZZ_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_fuzz.cc)
foreach(src ${ABICAL_FUZZ_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE abical::abical)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer ${ABICAL_FUZZ_FLAGS})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer ${ABICAL_FUZZ_FLAGS})
endforeach()
