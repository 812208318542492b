# Shared compile settings for every xdiffuser target.

# The project's own code builds with warnings as errors.
function(xd_target_defaults target)
  target_compile_options(${target} PRIVATE
    -Wall -Wextra -Wshadow -Wnon-virtual-dtor -Wcast-align -Wnull-dereference -Werror)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    # GCC 12 reports this from inside Eigen's GEMV even for a system header.
    target_compile_options(${target} PRIVATE -Wno-aggressive-loop-optimizations)
  endif()
endfunction()

# The real-time core: no exceptions, no RTTI, no contraction of a*b+c into FMA
# (so float results are bit-identical across x86 and Cortex-M), no errno from math.
function(xd_realtime_target target)
  xd_target_defaults(${target})
  target_compile_options(${target} PRIVATE
    $<$<COMPILE_LANGUAGE:CXX>:-fno-exceptions -fno-rtti -fno-threadsafe-statics>
    -ffp-contract=off -fno-math-errno)
endfunction()

# A library target with an xd:: alias, exported into the installable package.
function(xd_add_library name)
  cmake_parse_arguments(ARG "" "ALIAS" "" ${ARGN})
  add_library(${name} ${ARG_UNPARSED_ARGUMENTS})
  add_library(xd::${ARG_ALIAS} ALIAS ${name})
  set_target_properties(${name} PROPERTIES EXPORT_NAME ${ARG_ALIAS})
  install(TARGETS ${name} EXPORT xdiffuserTargets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
    RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
    INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endfunction()
