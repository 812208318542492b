# targets: executables per platform. targets/linux: the onboard planner daemon (xdiffuserd) and
# the vehicle-simulator node (xd_vehicle_sim), both over SocketCAN. targets/common: the C task
# runner shared by the host C example (targets/c_example) and the Cortex-M7 firmware
# (targets/cortex-m7, its own CMake project, built from here as an ExternalProject).
include(XdCTargets.cmake)
xd_add_plan_tasks_library(xd_plan_tasks_lib ${CMAKE_CURRENT_SOURCE_DIR}/common)
add_subdirectory(c_example)
add_subdirectory(cpp_example)
if(CMAKE_SYSTEM_NAME STREQUAL "Linux")
  add_subdirectory(linux)
endif()
add_subdirectory(cortex-m7/host)
