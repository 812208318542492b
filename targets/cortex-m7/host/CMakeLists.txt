# The Cortex-M7 firmware from the main build: a separate CMake project (its own toolchain)
# configured and built as an ExternalProject into ${CMAKE_BINARY_DIR}/firmware. Switched off
# with -DXD_BUILD_FIRMWARE=OFF; skipped with a message when the Arm toolchain is missing (the
# firmware tests then skip, or fail under XD_REQUIRE_FIRMWARE=1).
option(XD_BUILD_FIRMWARE "Build the Cortex-M7 firmware (arm-none-eabi-gcc) as part of the build" ON)
set(XD_FIRMWARE_DIR ${CMAKE_BINARY_DIR}/firmware CACHE INTERNAL "")
set(XD_FIRMWARE_ELF ${XD_FIRMWARE_DIR}/xd_firmware.elf CACHE INTERNAL "")
if(NOT XD_BUILD_FIRMWARE)
  return()
endif()
find_program(XD_ARM_GCC arm-none-eabi-gcc)
find_program(XD_ARM_GXX arm-none-eabi-g++)
if(XD_ARM_GXX)
  # The C++ headers come from a separate package (libstdc++-arm-none-eabi-newlib).
  execute_process(COMMAND ${XD_ARM_GXX} -print-file-name=libstdc++.a OUTPUT_VARIABLE xd_arm_libstdcxx
                  OUTPUT_STRIP_TRAILING_WHITESPACE)
endif()
if(NOT XD_ARM_GCC OR NOT XD_ARM_GXX OR NOT xd_arm_libstdcxx MATCHES "/")
  message(STATUS "firmware: arm-none-eabi-gcc/g++ or its libstdc++ not found: Cortex-M7 firmware not built")
  return()
endif()
include(ExternalProject)
set(xd_fw_dir ${PROJECT_SOURCE_DIR}/targets/cortex-m7)
ExternalProject_Add(xd_firmware
  SOURCE_DIR ${xd_fw_dir}
  BINARY_DIR ${XD_FIRMWARE_DIR}
  CMAKE_ARGS
    -DCMAKE_TOOLCHAIN_FILE=${xd_fw_dir}/toolchain-arm-none-eabi.cmake
    -DCMAKE_BUILD_TYPE=Release
    -DCMAKE_C_COMPILER_LAUNCHER=${CMAKE_C_COMPILER_LAUNCHER}
    -DCMAKE_CXX_COMPILER_LAUNCHER=${CMAKE_CXX_COMPILER_LAUNCHER}
  BUILD_ALWAYS ON
  INSTALL_COMMAND ""
  USES_TERMINAL_BUILD ON)
