# hal: the vehicle link (CAN protocol, SocketCAN and simulated backends) and platform clocks.
xd_add_library(xd_hal STATIC ALIAS hal
  src/posix_clock.cc)
xd_target_defaults(xd_hal)
target_include_directories(xd_hal PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(xd_hal PUBLIC xd_rtcore)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
