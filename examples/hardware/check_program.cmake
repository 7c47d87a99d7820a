# Runs a hardware example and checks it (used by this directory's CTest tests).
#   -DEXE=<program> -DARGS=<arguments separated by |> -DEXPECT_CODE=<exit code>
#   [-DEXPECT=<regex that the output must match>] [-DREJECT=<regex it must not match>]
# stdout and stderr are checked together.
string(REPLACE "|" ";" args "${ARGS}")
execute_process(COMMAND "${EXE}" ${args} RESULT_VARIABLE code OUTPUT_VARIABLE out
                ERROR_VARIABLE err TIMEOUT 25)
set(all "${out}${err}")
if(NOT code STREQUAL "${EXPECT_CODE}")
  message(FATAL_ERROR "expected exit code ${EXPECT_CODE}, got '${code}'\n${all}")
endif()
if(DEFINED EXPECT AND NOT all MATCHES "${EXPECT}")
  message(FATAL_ERROR "output does not match '${EXPECT}':\n${all}")
endif()
if(DEFINED REJECT AND all MATCHES "${REJECT}")
  message(FATAL_ERROR "output matches '${REJECT}', which it must not:\n${all}")
endif()
message(STATUS "${all}")
