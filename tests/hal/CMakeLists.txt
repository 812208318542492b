# hal tests: protocol codec, DBC consistency, candump format, VehicleLink over SimBus, and the
# real-vcan HIL tests in a QEMU VM (vcan/).
xd_add_test(hal_protocol_test
  SOURCES can_protocol_test.cc dbc_test.cc
  LIBS xd_can_protocol LABELS hal)
target_compile_definitions(hal_protocol_test PRIVATE
  XD_DBC_PATH="${PROJECT_SOURCE_DIR}/hal/can/xdiffuser.dbc")

xd_add_test(hal_link_test
  SOURCES vehicle_link_test.cc
  LIBS xd_vehicle_link LABELS "hal;noheap")

xd_add_test(hal_candump_test
  SOURCES candump_format_test.cc
  LIBS xd_hal LABELS hal)

if(CMAKE_SYSTEM_NAME STREQUAL "Linux")
  add_subdirectory(vcan)
endif()
