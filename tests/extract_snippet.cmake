# Copies the first ```cpp block of INPUT into OUTPUT, so the documented code is the tested code.
file(READ ${INPUT} text)
string(REGEX MATCH "```cpp\n(.*)" _ "${text}")
string(FIND "${CMAKE_MATCH_1}" "```" end)
if(end LESS 0)
  message(FATAL_ERROR "${INPUT} has no ```cpp block")
endif()
string(SUBSTRING "${CMAKE_MATCH_1}" 0 ${end} snippet)
file(WRITE ${OUTPUT} "${snippet}")
