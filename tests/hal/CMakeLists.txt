# hal tests: protocol codec, DBC consistency, candump format, VehicleLink over SimBus, and the
# real-vcan HIL tests in a QEMU VM (vcan/).
xd_add_test(hal_protocol_test
  SOURCES can_protocol_test.cc can_drone_test.cc can_car_test.cc dbc_test.cc
  LIBS xd_can_protocol LABELS "hal;asan")
target_compile_definitions(hal_protocol_test PRIVATE
  XD_DBC_PATH="${PROJECT_SOURCE_DIR}/hal/can/xdiffuser.dbc"
  XD_CAN_CORPUS_DIR="${PROJECT_SOURCE_DIR}/tests/fuzz/corpus/fuzz_can_decoder")

# The DBC against the encoder through candied, an independent DBC parser (npm, installed into the
# build tree on first run): every message kind's frame decoded from the DBC gives the encoder's
# inputs. Skipped (77) without node/npm, failed then under XD_REQUIRE_NODE=1.
add_executable(xd_can_vectors dbc_interop/can_vectors.cc)
xd_target_defaults(xd_can_vectors)
target_link_libraries(xd_can_vectors PRIVATE xd_can_protocol)
add_test(NAME hal_dbc_interop
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/dbc_interop/run_dbc_interop.sh $<TARGET_FILE:xd_can_vectors>
          ${PROJECT_SOURCE_DIR}/hal/can/xdiffuser.dbc ${CMAKE_CURRENT_BINARY_DIR}/dbc-check)
set_tests_properties(hal_dbc_interop PROPERTIES LABELS hal SKIP_RETURN_CODE 77 TIMEOUT 300)

xd_add_test(hal_link_test
  SOURCES vehicle_link_test.cc
  LIBS xd_vehicle_link LABELS "hal;noheap;asan")

xd_add_test(hal_candump_test
  SOURCES candump_format_test.cc
  LIBS xd_hal LABELS "hal;asan")

if(CMAKE_SYSTEM_NAME STREQUAL "Linux")
  add_subdirectory(vcan)
endif()

# The onboard daemon and the vehicle simulator in closed loop on the SimBus (targets/linux),
# with every fault case; the daemon's steps are heap-counted.
if(TARGET xd_daemon_core AND TARGET xd_learn)
  xd_add_test(hal_daemon_test
    SOURCES daemon_test.cc plan_thread_test.cc wire_golden_test.cc ${PROJECT_SOURCE_DIR}/tests/planners/synthetic_pack.cc
    LIBS xd_daemon_core xd_plan_thread xd_vehicle_sim_core xd_learn xd_hal LABELS "hal;noheap;asan")
  target_include_directories(hal_daemon_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/planners)
endif()

# VehicleSession, the per-vehicle supervisor the three cores share, piece by piece on the SimBus:
# command rules, the safety rule's stop and bound accounting, the resume rule, plan adoption.
if(TARGET xd_daemon_core)
  xd_add_test(hal_session_test
    SOURCES session_test.cc
    LIBS xd_daemon_core xd_hal LABELS "hal;noheap;asan")
endif()

# FleetCore (xdiffuserd --vehicles N) and the two-vehicle simulator on SimBus links, with the
# shipped medium pack: joint plans, per-vehicle safe stop, joint replan; steps heap-counted.
if(TARGET xd_daemon_core)
  xd_add_test(hal_fleet_test
    SOURCES fleet_test.cc
    LIBS xd_daemon_core xd_vehicle_sim_core xd_hal xd_host LABELS "hal;noheap;packs")
  target_compile_definitions(hal_fleet_test PRIVATE XD_PACK_DIR="${PROJECT_SOURCE_DIR}/packs")
endif()

# DaemonCore with the car pack (xdiffuserd's car mode) and CarSimCore (xd_vehicle_sim --world car)
# on the SimBus: a short large-maze problem reached with no wall contact, the car's stop and
# resume, the car's own hold; daemon steps heap-counted.
if(TARGET xd_daemon_core)
  xd_add_test(hal_car_daemon_test
    SOURCES car_daemon_test.cc
    LIBS xd_daemon_core xd_vehicle_sim_core xd_hal xd_host LABELS "hal;car;noheap;packs")
  target_compile_definitions(hal_car_daemon_test PRIVATE XD_PACK_DIR="${PROJECT_SOURCE_DIR}/packs")
endif()

# DroneSimCore (xd_vehicle_sim --world drone) on the SimBus: setpoint frames move the drone.
if(TARGET xd_drone_sim_core)
  xd_add_test(hal_drone_sim_test
    SOURCES drone_sim_test.cc
    LIBS xd_drone_sim_core xd_hal LABELS "hal;drone;noheap")
endif()

# MavlinkDroneSimCore (xd_vehicle_sim --world drone --link mavlink) over UDP on loopback.
if(TARGET xd_drone_sim_core)
  xd_add_test(hal_mavlink_drone_sim_test
    SOURCES mavlink_drone_sim_test.cc
    LIBS xd_drone_sim_core xd_hal LABELS "hal;drone")
endif()

# DroneCore (xdiffuserd --mission) and DroneSimCore on the SimBus: the shipped drone pack flies an
# 8-POI mission built as `xdtool mission --pack` builds it (xd_inspect: CGAL viewpoints); steps
# heap-counted, coverage, contact, safe stop and resume.
if(TARGET xd_daemon_core AND TARGET xd_drone_sim_core AND TARGET xd_inspect)
  xd_add_test(hal_drone_daemon_test
    SOURCES drone_daemon_test.cc
    LIBS xd_daemon_core xd_drone_sim_core xd_inspect xd_hal xd_host LABELS "hal;drone;noheap;packs")
  target_compile_definitions(hal_drone_daemon_test PRIVATE XD_PACK_DIR="${PROJECT_SOURCE_DIR}/packs")
endif()

# The MAVLink 2 codec: CRC, SHA-256 signing, truncation, resync, every refusal, no heap.
xd_add_test(hal_mavlink_test
  SOURCES mavlink_test.cc
  LIBS xd_mavlink LABELS "hal;noheap;asan")

# The MAVLink wire format against an independent implementation (npm: node-mavlink and
# mavlink-mappings, installed into the build tree on first run): both directions, signed frames
# included. Skipped (77) without node/npm, failed then under XD_REQUIRE_NODE=1.
find_package(nlohmann_json 3.10 CONFIG REQUIRED)
add_executable(xd_mavlink_vectors mavlink_interop/mavlink_vectors.cc)
xd_target_defaults(xd_mavlink_vectors)
# GCC 12 reports a -Wnull-dereference false positive from inside nlohmann/json.hpp's iterators.
target_compile_options(xd_mavlink_vectors PRIVATE -Wno-null-dereference)
target_link_libraries(xd_mavlink_vectors PRIVATE xd_mavlink nlohmann_json::nlohmann_json)
add_test(NAME hal_mavlink_interop
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mavlink_interop/run_interop.sh $<TARGET_FILE:xd_mavlink_vectors>
          ${CMAKE_CURRENT_BINARY_DIR}/mavlink-check)
set_tests_properties(hal_mavlink_interop PROPERTIES LABELS hal SKIP_RETURN_CODE 77 TIMEOUT 300)

# MavlinkLink over UDP on the loopback interface: frames, setpoints, commands and acks, health,
# signing, status; the link's read and write calls heap-counted.
xd_add_test(hal_mavlink_link_test
  SOURCES mavlink_link_test.cc
  LIBS xd_hal LABELS "hal;noheap;asan")

# The drone mission on MAVLink 2 over UDP loopback with the real programs: xdiffuserd --link
# mavlink, xd_vehicle_sim --world drone --link mavlink, and a ground station that starts it.
# The 8-POI mission is built here from the shipped pack, as the vcan drone scenario's, with
# `xdtool mission --pack`'s defaults: viewpoints sampled around the POIs, which the daemon
# inserts into the pack graph onboard before its tour; POI seed 6, whose flight keeps the widest
# margin from the parts of the seeds measured (drone_daemon_test.cc, kSampledPoiSeed).
set(xd_mavlink_drone_pack ${PROJECT_SOURCE_DIR}/packs/drone/drone-bridge-s1.xdp)
if(TARGET xdiffuserd AND TARGET xd_vehicle_sim AND TARGET xdtool AND EXISTS ${xd_mavlink_drone_pack})
  add_executable(xd_mavlink_scenario mavlink_loop/mavlink_scenario.cc)
  xd_target_defaults(xd_mavlink_scenario)
  target_link_libraries(xd_mavlink_scenario PRIVATE xd_hal)
  set(xd_mavlink_mission ${CMAKE_CURRENT_BINARY_DIR}/mavlink_drone8.xdim)
  add_custom_command(OUTPUT ${xd_mavlink_mission}
    COMMAND xdtool mission --pack ${xd_mavlink_drone_pack} --pois 8 --seed 6 --out ${CMAKE_CURRENT_BINARY_DIR}/mavlink_drone8
    DEPENDS xdtool ${xd_mavlink_drone_pack}
    COMMENT "8-POI inspection mission on the drone pack's graph for the MAVLink loopback test" VERBATIM)
  add_custom_target(xd_mavlink_drone_mission ALL DEPENDS ${xd_mavlink_mission})
  add_dependencies(xd_mavlink_scenario xd_mavlink_drone_mission xdiffuserd xd_vehicle_sim)
  add_test(NAME mavlink_drone_loopback
    COMMAND xd_mavlink_scenario $<TARGET_FILE:xdiffuserd> $<TARGET_FILE:xd_vehicle_sim> ${xd_mavlink_drone_pack}
            ${xd_mavlink_mission} ${CMAKE_CURRENT_BINARY_DIR})
  # The same, with every frame signed (--mavlink-key-file on both programs and the station).
  add_test(NAME mavlink_drone_loopback_signed
    COMMAND xd_mavlink_scenario $<TARGET_FILE:xdiffuserd> $<TARGET_FILE:xd_vehicle_sim> ${xd_mavlink_drone_pack}
            ${xd_mavlink_mission} ${CMAKE_CURRENT_BINARY_DIR} signed)
  set_tests_properties(mavlink_drone_loopback mavlink_drone_loopback_signed PROPERTIES
    LABELS "hal;drone;packs" TIMEOUT 300)
endif()
