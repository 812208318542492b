# C targets of targets/: strict C11 with warnings as errors (the C++ warning set of
# xd_target_defaults has C++-only flags).
function(xd_c_target_defaults target)
  set_target_properties(${target} PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wshadow -Wstrict-prototypes -Wpedantic -Werror)
endfunction()

# The OGBench task runner over the C API (targets/common), for the host and the firmware.
function(xd_add_plan_tasks_library name common_dir)
  add_library(${name} STATIC ${common_dir}/plan_tasks.c ${common_dir}/ogbench_tasks.c)
  xd_c_target_defaults(${name})
  target_include_directories(${name} PUBLIC ${common_dir})
  target_link_libraries(${name} PUBLIC xd_planners)
endfunction()
