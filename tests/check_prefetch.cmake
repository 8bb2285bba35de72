# Compiles prefetch_hints.cpp to assembly with the build's compiler and flags and fails unless
# every rlpg_hint_* function in it issues a prefetch instruction (x86 prefetch*, Arm prfm),
# itself or in the rlpg functions it calls, which the assembly holds where they are not inlined.
#   cmake -DCOMPILER=... -DFLAGS="..." -DINCLUDE=... -DSOURCE=... -P check_prefetch.cmake
separate_arguments(flags UNIX_COMMAND "${FLAGS}")
execute_process(
  COMMAND ${COMPILER} ${flags} -std=c++17 -O2 -DNDEBUG -I${INCLUDE} -S -o - ${SOURCE}
  OUTPUT_VARIABLE assembly ERROR_VARIABLE errors RESULT_VARIABLE status)
if(NOT status EQUAL 0)
  message(FATAL_ERROR "could not compile ${SOURCE}:\n${errors}")
endif()

# Whether `symbol`'s body, or that of an rlpg function it calls (`depth` calls deep at most),
# holds a prefetch.
function(prefetches symbol depth result)
  set(${result} FALSE PARENT_SCOPE)
  string(FIND "${assembly}" "\n${symbol}:" begin)
  if(begin EQUAL -1)
    return()
  endif()
  string(SUBSTRING "${assembly}" ${begin} -1 rest)
  string(FIND "${rest}" ".cfi_endproc" end)
  string(SUBSTRING "${rest}" 0 ${end} body)
  if(body MATCHES "prefetch|prfm")
    set(${result} TRUE PARENT_SCOPE)
    return()
  endif()
  if(depth GREATER 0)
    math(EXPR deeper "${depth} - 1")
    string(REGEX MATCHALL "(call[a-z]*|jmp|bl|b)[ \t]+_Z[A-Za-z0-9_]*4rlpg[A-Za-z0-9_]*" calls "${body}")
    foreach(call IN LISTS calls)
      string(REGEX REPLACE ".*[ \t]" "" callee "${call}")
      prefetches(${callee} ${deeper} found)
      if(found)
        set(${result} TRUE PARENT_SCOPE)
        return()
      endif()
    endforeach()
  endif()
endfunction()

string(REGEX MATCHALL "\nrlpg_hint_[a-z_]+:" labels "${assembly}")
list(LENGTH labels count)
if(NOT count EQUAL 5)
  message(FATAL_ERROR "expected 5 rlpg_hint_* functions in the assembly, found ${count}")
endif()
foreach(label IN LISTS labels)
  string(REGEX REPLACE "[\n:]" "" name "${label}")
  prefetches(${name} 3 found)
  if(NOT found)
    message(FATAL_ERROR "${name} issues no prefetch: the compiler deleted the hint")
  endif()
  message(STATUS "${name} keeps its prefetch")
endforeach()
