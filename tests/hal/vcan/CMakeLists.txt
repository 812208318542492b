# Hardware-in-loop tests on a real vcan bus, in a QEMU VM running Debian's generic kernel.
# Each test boots one VM (label vcan). Without qemu or the cached kernel they skip (77);
# XD_REQUIRE_VCAN=1 in the environment turns the skip into a failure.

# Static: the VM's initramfs has no libc of ours.
add_executable(xd_socketcan_selftest socketcan_selftest.cc)
xd_target_defaults(xd_socketcan_selftest)
target_link_libraries(xd_socketcan_selftest PRIVATE xd_hal)
target_link_options(xd_socketcan_selftest PRIVATE -static -pthread)

# The closed-loop scenarios: the orchestrator + fault proxy (static), and the two programs it
# runs (dynamic; build_initramfs.sh copies their shared libraries).
set(xd_vcan_binaries $<TARGET_FILE:xd_socketcan_selftest>)
set(xd_vcan_deps xd_socketcan_selftest)
if(TARGET xdiffuserd AND TARGET xd_vehicle_sim)
  add_executable(xd_hil_scenario hil_scenario.cc)
  xd_target_defaults(xd_hil_scenario)
  target_link_libraries(xd_hil_scenario PRIVATE xd_hal)
  target_link_options(xd_hil_scenario PRIVATE -static -pthread)
  list(APPEND xd_vcan_binaries $<TARGET_FILE:xd_hil_scenario> $<TARGET_FILE:xdiffuserd>
       $<TARGET_FILE:xd_vehicle_sim>)
  list(APPEND xd_vcan_deps xd_hil_scenario xdiffuserd xd_vehicle_sim)
endif()

set(XD_VCAN_INITRAMFS ${CMAKE_CURRENT_BINARY_DIR}/vcan_base.cpio)
add_custom_command(OUTPUT ${XD_VCAN_INITRAMFS}
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/build_initramfs.sh ${XD_VCAN_INITRAMFS}
          ${CMAKE_CURRENT_SOURCE_DIR}/init.sh ${xd_vcan_binaries}
  DEPENDS ${xd_vcan_deps} ${CMAKE_CURRENT_SOURCE_DIR}/init.sh
          ${CMAKE_CURRENT_SOURCE_DIR}/build_initramfs.sh
  COMMENT "vcan test initramfs (busybox, can-utils, static test binaries)"
  VERBATIM)
add_custom_target(xd_vcan_initramfs ALL DEPENDS ${XD_VCAN_INITRAMFS})

# xd_add_vcan_test(name BINARY ARGS...): boots the VM and runs /bin/BINARY ARGS inside.
# RUN_SERIAL: the VM has one TCG vCPU, and with another test beside it on a 2-core host its
# loop stalled past the 100 ms state timeout (a CI run: the drone mission safe-stopped 7 times,
# loop gaps to 111 ms; once a delayed-bus frame read stale). Alone, the timing checks hold.
# Host files the test needs go in with xd_vcan_test_files(name FILE...): they appear as
# /data/<basename> in the VM; a missing one makes the test skip (see run_vcan_test.sh).
function(xd_add_vcan_test name binary)
  add_test(NAME ${name}
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_vcan_test.sh ${XD_VCAN_INITRAMFS} ${binary} ${ARGN})
  set_tests_properties(${name} PROPERTIES
    LABELS vcan SKIP_RETURN_CODE 77 TIMEOUT 300 RUN_SERIAL TRUE
    ENVIRONMENT "XD_HIL_LOG_DIR=${CMAKE_BINARY_DIR}/hil-logs;XD_HIL_LOG_NAME=${name}")
endfunction()
function(xd_vcan_test_files name)
  list(JOIN ARGN ":" files)
  set_property(TEST ${name} APPEND PROPERTY ENVIRONMENT "XD_VCAN_FILES=${files}")
endfunction()

xd_add_vcan_test(vcan_socketcan_selftest xd_socketcan_selftest vcan0 1000 /tmp/burst.candump.log)

# Closed loop: xdiffuserd <-> fault proxy <-> xd_vehicle_sim over vcan0/vcan1 (hil_scenario.cc).
if(TARGET xd_hil_scenario AND TARGET xd_learn)
  add_executable(xd_make_test_pack make_test_pack.cc ${PROJECT_SOURCE_DIR}/tests/planners/synthetic_pack.cc)
  xd_target_defaults(xd_make_test_pack)
  target_include_directories(xd_make_test_pack PRIVATE ${PROJECT_SOURCE_DIR}/tests/planners ${PROJECT_SOURCE_DIR}/tests/support)
  target_link_libraries(xd_make_test_pack PRIVATE xd_learn)
  set(xd_test_pack ${CMAKE_CURRENT_BINARY_DIR}/hil_open_square.xdp)
  add_custom_command(OUTPUT ${xd_test_pack} COMMAND xd_make_test_pack ${xd_test_pack} DEPENDS xd_make_test_pack
    COMMENT "synthetic planner pack for the HIL fault scenarios" VERBATIM)
  add_custom_target(xd_hil_test_pack ALL DEPENDS ${xd_test_pack})

  # The trained giant pack (tools/learn/reproduce_packs.sh); the test skips while it is absent.
  xd_add_vcan_test(vcan_closed_loop_reach xd_hil_scenario reach /data/pointmaze-giant-stitch.xdp)
  xd_vcan_test_files(vcan_closed_loop_reach ${PROJECT_SOURCE_DIR}/packs/pointmaze-giant-stitch.xdp)
  # One xdiffuserd --vehicles 2 and one xd_vehicle_sim --vehicles 2, crossing paths on the
  # trained medium pack (docs/hil.md, docs/multi-agent.md).
  xd_add_vcan_test(vcan_multi_cross xd_hil_scenario multi /data/pointmaze-medium-stitch.xdp)
  xd_vcan_test_files(vcan_multi_cross ${PROJECT_SOURCE_DIR}/packs/pointmaze-medium-stitch.xdp)
  # The same with vehicle 1's uplink cut mid-mission: its safe stop, the other going on around it.
  xd_add_vcan_test(vcan_multi_silent xd_hil_scenario multi_silent /data/pointmaze-medium-stitch.xdp)
  xd_vcan_test_files(vcan_multi_silent ${PROJECT_SOURCE_DIR}/packs/pointmaze-medium-stitch.xdp)
  foreach(scenario clean drop corrupt delay silent restart)
    xd_add_vcan_test(vcan_fault_${scenario} xd_hil_scenario ${scenario} /data/hil_open_square.xdp)
    xd_vcan_test_files(vcan_fault_${scenario} ${xd_test_pack})
  endforeach()
endif()

# The drone flies an 8-POI inspection mission over the bus: xdiffuserd --mission and
# xd_vehicle_sim --world drone (hil_scenario.cc, drone). The mission file (about 10 KB) is built
# here from the shipped drone pack by `xdtool mission --pack` (CGAL viewpoints, in xdtool's one
# CGAL translation unit) with its defaults: viewpoints sampled around the POIs, which the daemon
# inserts into the pack graph onboard (every POI has a viewpoint group); POI seed 6, as the
# MAVLink loopback test's (drone_daemon_test.cc, kSampledPoiSeed).
set(xd_drone_pack ${PROJECT_SOURCE_DIR}/packs/drone/drone-bridge-s1.xdp)
if(TARGET xd_hil_scenario AND TARGET xdtool AND EXISTS ${xd_drone_pack})
  set(xd_hil_drone_mission ${CMAKE_CURRENT_BINARY_DIR}/hil_drone8.xdim)
  add_custom_command(OUTPUT ${xd_hil_drone_mission}
    COMMAND xdtool mission --pack ${xd_drone_pack} --pois 8 --seed 6 --out ${CMAKE_CURRENT_BINARY_DIR}/hil_drone8
    DEPENDS xdtool ${xd_drone_pack}
    COMMENT "8-POI inspection mission on the drone pack's graph for the HIL drone scenario" VERBATIM)
  add_custom_target(xd_hil_drone_mission ALL DEPENDS ${xd_hil_drone_mission})
  xd_add_vcan_test(vcan_drone_inspect xd_hil_scenario drone /data/drone-bridge-s1.xdp /data/hil_drone8.xdim)
  xd_vcan_test_files(vcan_drone_inspect ${xd_drone_pack} ${xd_hil_drone_mission})
endif()

# The car drives one short large-maze problem over the bus: xdiffuserd on the car pack (its car
# mode) and xd_vehicle_sim --world car (hil_scenario.cc, car); goal reached, no wall contact.
set(xd_car_pack ${PROJECT_SOURCE_DIR}/packs/car/carmaze-large-stitch.xdp)
if(TARGET xd_hil_scenario)
  xd_add_vcan_test(vcan_car_reach xd_hil_scenario car /data/carmaze-large-stitch.xdp)
  xd_vcan_test_files(vcan_car_reach ${xd_car_pack})
endif()

# The skip/fail contract of the runner itself (no VM): runs everywhere, label hal.
add_test(NAME vcan_runner_skip_contract COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/runner_skip_test.sh)
set_tests_properties(vcan_runner_skip_contract PROPERTIES LABELS hal TIMEOUT 60)
