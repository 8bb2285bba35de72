# Runs RENDER with ARGS ('|' between them) and fails unless it exits with status 1, says
# MESSAGE (a regular expression), and rendered nothing before refusing.
#   cmake -DRENDER=... -DARGS=a|b -DMESSAGE=... -P cli_refuses.cmake
string(REPLACE "|" ";" args "${ARGS}")
execute_process(COMMAND ${RENDER} ${args} RESULT_VARIABLE status OUTPUT_VARIABLE out
                ERROR_VARIABLE err)
if(NOT status EQUAL 1)
  message(FATAL_ERROR "exit status ${status}, not 1:\n${out}${err}")
endif()
if(NOT "${out}${err}" MATCHES "${MESSAGE}")
  message(FATAL_ERROR "the refusal does not say '${MESSAGE}':\n${out}${err}")
endif()
if(out MATCHES " spp in ")
  message(FATAL_ERROR "it rendered before refusing:\n${out}${err}")
endif()
