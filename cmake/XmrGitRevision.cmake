# Script mode (cmake -DSRC=<source dir> -DOUT=<header> -P XmrGitRevision.cmake), run at every
# build: writes the source's git revision (with -dirty for uncommitted changes) into OUT, and
# touches OUT only when the revision changed, so that nothing recompiles otherwise.
execute_process(COMMAND git -C "${SRC}" describe --always --dirty --abbrev=12
                OUTPUT_VARIABLE rev OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET
                RESULT_VARIABLE rc)
if(NOT rc EQUAL 0 OR rev STREQUAL "")
  set(rev "unknown (not a git checkout)")
endif()
set(text "#pragma once\n#define XMR_GIT_REVISION \"${rev}\"\n")
if(EXISTS "${OUT}")
  file(READ "${OUT}" old)
endif()
if(NOT old STREQUAL text)
  file(WRITE "${OUT}" "${text}")
endif()
