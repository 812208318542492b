# hal: the vehicle link (CAN protocol, SocketCAN and simulated backends) and platform clocks.
#
#   xd_can_protocol (xd::can_protocol)  portable, real-time: frame type, codec + validating
#                                       decoder, candump line format. Builds everywhere, fuzzed.
#   xd_vehicle_link (xd::vehicle_link)  portable, real-time: CanTransport, VehicleLink,
#                                       the in-process SimBus with fault injection.
#   xd_mavlink      (xd::mavlink)       portable, real-time: the MAVLink 2 codec and stream parser
#                                       (SHA-256 signing), the MAVLink drone link. Fuzzed.
#   xd_hal          (xd::hal)           host: PosixClock, and on Linux the SocketCAN backend and
#                                       the candump log writer; the UDP transport of the MAVLink
#                                       link (POSIX). Files: host/ (xd_host).

xd_add_library(xd_can_protocol STATIC ALIAS can_protocol
  src/can_protocol.cc
  src/candump_format.cc)
xd_realtime_target(xd_can_protocol)
target_include_directories(xd_can_protocol PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(xd_can_protocol PUBLIC xd_rtcore)

xd_add_library(xd_vehicle_link STATIC ALIAS vehicle_link
  src/vehicle_link.cc
  src/sim_bus.cc)
xd_realtime_target(xd_vehicle_link)
target_link_libraries(xd_vehicle_link PUBLIC xd_can_protocol)

xd_add_library(xd_mavlink STATIC ALIAS mavlink
  src/sha256.cc
  src/mavlink.cc
  src/mavlink_link.cc)
xd_realtime_target(xd_mavlink)
target_include_directories(xd_mavlink PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(xd_mavlink PUBLIC xd_vehicle_link)

xd_add_library(xd_hal STATIC ALIAS hal
  src/posix_clock.cc
  src/candump_log.cc)
if(CMAKE_SYSTEM_NAME STREQUAL "Linux")
  target_sources(xd_hal PRIVATE src/socketcan.cc)
endif()
if(UNIX)
  target_sources(xd_hal PRIVATE src/udp_transport.cc)
endif()
xd_target_defaults(xd_hal)
target_include_directories(xd_hal PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(xd_hal PUBLIC xd_rtcore xd_vehicle_link xd_mavlink)

install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES can/xdiffuser.dbc DESTINATION ${CMAKE_INSTALL_DATADIR}/xdiffuser)
