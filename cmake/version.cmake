# Writes version.h with the current git commit; run at every build (the
# file is only rewritten when its content changes, so nothing recompiles
# needlessly). Inputs: SRC_DIR, IN, OUT, PROJECT_VERSION{,_MAJOR,_MINOR,_PATCH}.
set(ABICAL_GIT_HASH "unknown")
find_package(Git QUIET)
if(GIT_FOUND)
  execute_process(COMMAND ${GIT_EXECUTABLE} rev-parse --short=12 HEAD
                  WORKING_DIRECTORY ${SRC_DIR} OUTPUT_VARIABLE hash
                  RESULT_VARIABLE rc OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  if(rc EQUAL 0 AND hash)
    set(ABICAL_GIT_HASH "${hash}")
    execute_process(COMMAND ${GIT_EXECUTABLE} diff --quiet HEAD --
                    WORKING_DIRECTORY ${SRC_DIR} RESULT_VARIABLE dirty ERROR_QUIET)
    if(NOT dirty EQUAL 0)
      set(ABICAL_GIT_HASH "${ABICAL_GIT_HASH}-dirty")
    endif()
  endif()
endif()
configure_file(${IN} ${OUT} @ONLY)
