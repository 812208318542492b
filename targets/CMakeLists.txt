# targets: executables per platform. targets/linux: the onboard planner daemon (xdiffuserd) and
# the vehicle-simulator node (xd_vehicle_sim), both over SocketCAN.
if(CMAKE_SYSTEM_NAME STREQUAL "Linux")
  add_subdirectory(linux)
endif()
