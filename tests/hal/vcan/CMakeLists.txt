# Hardware-in-loop tests on a real vcan bus, in a QEMU VM running Debian's generic kernel.
# Each test boots one VM (label vcan). Without qemu or the cached kernel they skip (77);
# XD_REQUIRE_VCAN=1 in the environment turns the skip into a failure.

# Static: the VM's initramfs has no libc of ours.
add_executable(xd_socketcan_selftest socketcan_selftest.cc)
xd_target_defaults(xd_socketcan_selftest)
target_link_libraries(xd_socketcan_selftest PRIVATE xd_hal)
target_link_options(xd_socketcan_selftest PRIVATE -static -pthread)

set(XD_VCAN_INITRAMFS ${CMAKE_CURRENT_BINARY_DIR}/vcan_base.cpio)
add_custom_command(OUTPUT ${XD_VCAN_INITRAMFS}
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/build_initramfs.sh ${XD_VCAN_INITRAMFS}
          ${CMAKE_CURRENT_SOURCE_DIR}/init.sh $<TARGET_FILE:xd_socketcan_selftest>
  DEPENDS xd_socketcan_selftest ${CMAKE_CURRENT_SOURCE_DIR}/init.sh
          ${CMAKE_CURRENT_SOURCE_DIR}/build_initramfs.sh
  COMMENT "vcan test initramfs (busybox, can-utils, static test binaries)"
  VERBATIM)
add_custom_target(xd_vcan_initramfs ALL DEPENDS ${XD_VCAN_INITRAMFS})

# xd_add_vcan_test(name BINARY ARGS...): boots the VM and runs /bin/BINARY ARGS inside.
function(xd_add_vcan_test name binary)
  add_test(NAME ${name}
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_vcan_test.sh ${XD_VCAN_INITRAMFS} ${binary} ${ARGN})
  set_tests_properties(${name} PROPERTIES
    LABELS vcan SKIP_RETURN_CODE 77 TIMEOUT 300
    ENVIRONMENT "XD_HIL_LOG_DIR=${CMAKE_BINARY_DIR}/hil-logs")
endfunction()

xd_add_vcan_test(vcan_socketcan_selftest xd_socketcan_selftest vcan0 1000 /tmp/burst.candump.log)

# The skip/fail contract of the runner itself (no VM): runs everywhere, label hal.
add_test(NAME vcan_runner_skip_contract COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/runner_skip_test.sh)
set_tests_properties(vcan_runner_skip_contract PROPERTIES LABELS hal TIMEOUT 60)
