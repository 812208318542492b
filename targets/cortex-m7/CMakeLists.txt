# The Cortex-M7 firmware: its own CMake project, configured with toolchain-arm-none-eabi.cmake
# (the main build runs it as an ExternalProject, see host/CMakeLists.txt). rtcore and planners
# build here from their own CMakeLists, unchanged; the C task runner is targets/common.
#
#   cmake -S targets/cortex-m7 -B build/firmware -G Ninja \
#         -DCMAKE_TOOLCHAIN_FILE=targets/cortex-m7/toolchain-arm-none-eabi.cmake
#   cmake --build build/firmware
#   qemu-system-arm -M mps2-an500 -nographic -semihosting-config enable=on,target=native \
#         -icount shift=6,align=off,sleep=off -kernel build/firmware/xd_firmware.elf
cmake_minimum_required(VERSION 3.25)
project(xdiffuser_firmware LANGUAGES C CXX ASM)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O2 -DNDEBUG")
set(CMAKE_C_FLAGS_RELEASE "-O2 -DNDEBUG")

get_filename_component(XD_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../.. ABSOLUTE)
set(XD_FIRMWARE_PACK ${XD_ROOT}/packs/pointmaze-medium-stitch.xdp
    CACHE FILEPATH "The planner pack embedded in the image")
set(XD_FIRMWARE_ARENA_BYTES 1048576
    CACHE STRING "The planner arena in PSRAM (at most 16 MiB; the medium pack needs 217 KB)")
set(XD_ENABLE_SIMD OFF)

list(APPEND CMAKE_MODULE_PATH ${XD_ROOT}/cmake)
include(XdTargets)
include(GNUInstallDirs)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
add_subdirectory(${XD_ROOT}/rtcore rtcore)
add_subdirectory(${XD_ROOT}/planners planners)
# Static firmware image: no position-independent code (the host build makes them PIC for tools).
set_target_properties(xd_rtcore xd_planners PROPERTIES POSITION_INDEPENDENT_CODE OFF)
include(${XD_ROOT}/targets/XdCTargets.cmake)
xd_add_plan_tasks_library(xd_plan_tasks_lib ${XD_ROOT}/targets/common)

# Startup, semihosting and the instruction clock: the board glue, shared by every image here.
add_library(xd_board STATIC startup.c semihosting.c instruction_clock.c)
xd_c_target_defaults(xd_board)
target_include_directories(xd_board PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

set(xd_link_script ${CMAKE_CURRENT_SOURCE_DIR}/mps2_an500.ld)
function(xd_firmware_image name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE xd_board)
  target_link_options(${name} PRIVATE -T${xd_link_script} -Wl,-Map=${name}.map)
  set_target_properties(${name} PROPERTIES SUFFIX ".elf" LINK_DEPENDS ${xd_link_script})
endfunction()

# The planner image: the pack embedded, the five OGBench tasks planned.
set_source_files_properties(pack_blob.S PROPERTIES
  COMPILE_DEFINITIONS "XD_PACK_PATH=\"${XD_FIRMWARE_PACK}\"" OBJECT_DEPENDS ${XD_FIRMWARE_PACK})
xd_firmware_image(xd_firmware firmware_main.c pack_blob.S)
xd_c_target_defaults(xd_firmware)
target_compile_definitions(xd_firmware PRIVATE XD_ARENA_BYTES=${XD_FIRMWARE_ARENA_BYTES})
target_link_libraries(xd_firmware PRIVATE xd_plan_tasks_lib)
add_custom_command(TARGET xd_firmware POST_BUILD
  COMMAND ${CMAKE_SIZE} -A $<TARGET_FILE:xd_firmware> > xd_firmware.size.txt
  COMMAND ${CMAKE_SIZE} $<TARGET_FILE:xd_firmware>
  VERBATIM)

# The link-time heap check, proven: this probe calls malloc and must fail to link
# (built only by the firmware_refuses_heap test).
xd_firmware_image(xd_heap_probe heap_probe.c)
set_target_properties(xd_heap_probe PROPERTIES EXCLUDE_FROM_ALL ON)

# The DSP-extension kernel against the reference, bit for bit, on the core (firmware_kernel_dsp).
xd_firmware_image(xd_kernel_test kernel_test.cc)
target_link_libraries(xd_kernel_test PRIVATE xd_rtcore xd_plan_tasks_lib)
xd_realtime_target(xd_kernel_test)
