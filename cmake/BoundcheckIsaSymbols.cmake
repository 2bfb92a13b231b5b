# cmake -DNM=nm -DOBJECTS="a.o;b.o" -P cmake/BoundcheckIsaSymbols.cmake: fails unless every
# symbol the x86-64-v4 lane-kernel objects (cmake/BoundcheckArch.cmake) define for the
# linker is in their namespace isa_v4. Anything else (an inline function, a template
# instantiation of std or Eigen) would be merged with the x86-64-v3 objects' copy, and
# the linker could then hand AVX-512 code to the code that runs on every CPU; -fno-weak
# makes such copies local. Data the compiler emits as common symbols (empty objects such
# as std::ranges' function objects) and the exception-handling personality's pointer
# (DW.ref.__gxx_personality_v0) hold no code and are allowed. The ctest
# "lib: the x86-64-v4 objects define only their own symbols" runs it.
if(NOT OBJECTS)
  message(FATAL_ERROR "no objects given")
endif()
set(_bad "")
set(_own 0)
foreach(_obj ${OBJECTS})
  execute_process(COMMAND ${NM} -C --defined-only ${_obj} OUTPUT_VARIABLE _out RESULT_VARIABLE _rc)
  if(NOT _rc EQUAL 0)
    message(FATAL_ERROR "${NM} failed on ${_obj}")
  endif()
  string(REPLACE "\n" ";" _lines "${_out}")
  foreach(_line ${_lines})
    # "<address> <type> <name>": upper-case types (and u, i, v, w) are visible to the linker.
    if(_line MATCHES "^[0-9a-f]+ ([A-Zuivw]) (.*)$")
      set(_type ${CMAKE_MATCH_1})
      set(_name "${CMAKE_MATCH_2}")
      if(_name MATCHES "::isa_v4::")
        math(EXPR _own "${_own} + 1")
      elseif(NOT _type STREQUAL "C" AND NOT _name MATCHES "^DW\\.ref\\.")  # DW.ref.*: the EH personality's pointer
        list(APPEND _bad "${_obj}: ${_type} ${_name}")
      endif()
    endif()
  endforeach()
endforeach()
if(_bad)
  list(LENGTH _bad _n)
  string(REPLACE ";" "\n  " _text "${_bad}")
  message(FATAL_ERROR "${_n} symbols of the x86-64-v4 objects are outside namespace isa_v4:\n  ${_text}")
endif()
if(_own EQUAL 0)
  message(FATAL_ERROR "no isa_v4 symbols found: not the x86-64-v4 objects?")
endif()
message(STATUS "${_own} symbols, all in namespace isa_v4")
