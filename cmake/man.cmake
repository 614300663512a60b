# Runs help2man on one command: -DCLI=path/to/abical -DCMD=calibrate (or
# empty for the top-level page) -DABOUT="one line" -DVERSION=x -DOUT=file.1.
# The page is the command's own --help, so it cannot drift from the program.
if(CMD STREQUAL "")
  set(prog "${CLI}")
  set(name "abical")
else()
  set(prog "${CLI} ${CMD}")
  set(name "abical-${CMD}")
endif()
execute_process(
  COMMAND ${HELP2MAN} --no-info --no-discard-stderr --version-string=${VERSION}
          --name=${ABOUT} --output=${OUT} ${prog}
  RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "help2man failed for ${name}")
endif()
