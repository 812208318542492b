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
set(XD_FIRMWARE_ARENA_BYTES 2097152
    CACHE STRING "The medium image's planner arena in PSRAM (at most 16 MiB; the medium pack needs 243 KB, 1.2 MB with every denoiser layer packed)")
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

# A planner image: a pack embedded, the five OGBench tasks planned. The arena beyond the
# planner's own need holds the denoiser's packed weights (the DSP kernel's fast path).
# Optional CODE_BUDGET / ARENA_BUDGET (bytes) make the link fail when the image outgrows them.
function(xd_planner_image name pack arena_bytes)
  cmake_parse_arguments(ARG "" "CODE_BUDGET;ARENA_BUDGET" "" ${ARGN})
  xd_firmware_image(${name} firmware_main.c pack_blob.S)
  xd_c_target_defaults(${name})
  target_compile_definitions(${name} PRIVATE XD_ARENA_BYTES=${arena_bytes} "XD_PACK_PATH=\"${pack}\"")
  set_property(SOURCE pack_blob.S APPEND PROPERTY OBJECT_DEPENDS ${pack})
  target_link_libraries(${name} PRIVATE xd_plan_tasks_lib)
  if(ARG_CODE_BUDGET)
    target_link_options(${name} PRIVATE -Wl,--defsym=__xd_code_budget=${ARG_CODE_BUDGET})
  endif()
  if(ARG_ARENA_BUDGET)
    target_link_options(${name} PRIVATE -Wl,--defsym=__xd_arena_budget=${ARG_ARENA_BUDGET})
  endif()
  add_custom_command(TARGET ${name} POST_BUILD
    COMMAND ${CMAKE_SIZE} -A $<TARGET_FILE:${name}> > ${name}.size.txt
    COMMAND ${CMAKE_SIZE} $<TARGET_FILE:${name}>
    VERBATIM)
endfunction()

# The medium image: RAM is not the limit here (the arena is in the 16 MiB PSRAM), so every
# denoiser layer runs from packed weights.
xd_planner_image(xd_firmware ${XD_FIRMWARE_PACK} ${XD_FIRMWARE_ARENA_BYTES})
# The giant image within an STM32H7's budgets: 2 MiB of flash for code, constants and the
# pack (SSRAM1's first 2 MiB here), 512 KiB of RAM for the arena (as the H7's AXI SRAM); the
# denoiser packs the layers that fit in the rest of the arena.
set(XD_FIRMWARE_GIANT_PACK ${XD_ROOT}/packs/pointmaze-giant-stitch.xdp
    CACHE FILEPATH "The pack of the giant image (2 MiB flash, 512 KiB arena)")
xd_planner_image(xd_firmware_giant ${XD_FIRMWARE_GIANT_PACK} 524288 CODE_BUDGET 0x200000 ARENA_BUDGET 0x80000)

# The link-time heap check, proven: this probe calls malloc and must fail to link
# (built only by the firmware_refuses_heap test).
xd_firmware_image(xd_heap_probe heap_probe.c)
set_target_properties(xd_heap_probe PROPERTIES EXCLUDE_FROM_ALL ON)

# The DSP-extension kernel against the reference, bit for bit, on the core (firmware_kernel_dsp).
xd_firmware_image(xd_kernel_test kernel_test.cc)
target_link_libraries(xd_kernel_test PRIVATE xd_rtcore xd_plan_tasks_lib)
target_include_directories(xd_kernel_test PRIVATE ${XD_ROOT}/rtcore/src/nn)  # the previous loop, as baseline
xd_realtime_target(xd_kernel_test)
