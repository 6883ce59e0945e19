# Writes OUT (a header defining RHEOD_COMMIT: the source tree's commit, "-dirty" when its
# code differs from it, "unknown" outside a git checkout) only when the text changes, so
# that a build after a commit names that commit and an unchanged tree rebuilds nothing.
# Run at every build: cmake -DSRC=... -DOUT=... -P commit.cmake
execute_process(COMMAND git -C "${SRC}" rev-parse --short=12 HEAD
                OUTPUT_VARIABLE commit OUTPUT_STRIP_TRAILING_WHITESPACE
                RESULT_VARIABLE rc ERROR_QUIET)
if(NOT rc EQUAL 0 OR commit STREQUAL "")
  set(commit "unknown")
else()
  # campaigns keep their state under docs/ and campaigns/: those do not make a build dirty
  execute_process(COMMAND git -C "${SRC}" diff --quiet HEAD -- . ":!docs" ":!campaigns"
                  RESULT_VARIABLE dirty ERROR_QUIET)
  if(NOT dirty EQUAL 0)
    set(commit "${commit}-dirty")
  endif()
endif()
set(text "#define RHEOD_COMMIT \"${commit}\"\n")
if(EXISTS "${OUT}")
  file(READ "${OUT}" old)
endif()
if(NOT old STREQUAL text)
  file(WRITE "${OUT}" "${text}")
endif()
