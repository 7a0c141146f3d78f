# Run at every build (the target sedem_commit_stamp of the top-level CMakeLists.txt): writes OUTPUT, a header that
# defines SEDEM_COMMIT as the checkout's short commit, with "-dirty" when tracked files differ from it ("unknown"
# outside a git checkout). The file is rewritten only when that text changes, so a build of the same commit
# recompiles nothing, and a new commit recompiles only the files that include it. (Taken at configure time, the
# commit of an old configure was stamped into the summaries of every later build.)
execute_process(COMMAND git rev-parse --short HEAD WORKING_DIRECTORY ${SOURCE_DIR} OUTPUT_VARIABLE commit
                OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE status)
if(NOT status EQUAL 0 OR NOT commit)
  set(commit "unknown")
else()
  # git diff compares contents (diff-index would count a file whose time stamp alone changed).
  execute_process(COMMAND git diff --quiet HEAD -- WORKING_DIRECTORY ${SOURCE_DIR} RESULT_VARIABLE dirty
                  ERROR_QUIET)
  if(NOT dirty EQUAL 0)
    string(APPEND commit "-dirty")
  endif()
endif()
set(text "// Written by cmake/commit_stamp.cmake at build time.\n#pragma once\n#define SEDEM_COMMIT \"${commit}\"\n")
if(EXISTS ${OUTPUT})
  file(READ ${OUTPUT} old)
else()
  set(old "")
endif()
if(NOT old STREQUAL text)
  file(WRITE ${OUTPUT} "${text}")
endif()
