# Runs PROGRAM and fails unless it dies by a signal (abort), not an exit status, with the
# default assertion's message on stderr.
#   cmake -DPROGRAM=... -P check_abort.cmake
execute_process(COMMAND ${PROGRAM} RESULT_VARIABLE status ERROR_VARIABLE errors)
if(status MATCHES "^[0-9]+$")
  message(FATAL_ERROR "${PROGRAM} exited with status ${status} instead of aborting:\n${errors}")
endif()
if(NOT errors MATCHES "default_assert.cpp:[0-9]+: rlpg assertion 'argc > 1' failed: the default assertion aborts")
  message(FATAL_ERROR "${PROGRAM} aborted (${status}) without the assertion's message:\n${errors}")
endif()
message(STATUS "${PROGRAM}: ${status}")
