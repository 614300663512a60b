# ctest public_headers: every installed header (include/abical) includes only
# the standard library, Eigen and other installed abical headers, never the
# library's internals (the module folders of src/lib), so that what
# `cmake --install` puts in include/abical compiles on its own.
# Usage: cmake -DSOURCE_DIR=... -P check_public_headers.cmake
file(GLOB headers ${SOURCE_DIR}/include/abical/*.h)
set(problems "")
foreach(h ${headers})
  file(STRINGS ${h} lines REGEX "^#include \"")
  get_filename_component(name ${h} NAME)
  foreach(line ${lines})
    string(REGEX REPLACE "^#include \"([^\"]+)\".*" "\\1" inc "${line}")
    if(inc STREQUAL "abical/version.h")
      continue()  # generated at build time, installed beside the others
    endif()
    if(NOT inc MATCHES "^abical/")
      list(APPEND problems "${name}: includes \"${inc}\", which is not an installed header")
    elseif(NOT EXISTS ${SOURCE_DIR}/include/${inc})
      list(APPEND problems "${name}: includes \"${inc}\", which is not in include/abical")
    endif()
  endforeach()
endforeach()
if(problems)
  string(REPLACE ";" "\n" msg "${problems}")
  message(FATAL_ERROR "public headers reach internals:\n${msg}")
endif()
list(LENGTH headers n)
message(STATUS "${n} public headers include only public headers")
