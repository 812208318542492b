# The C API (targets/c_example, xd/c/xdiffuser.h), the pinned plan hashes of every shipped
# pack, and (when the Arm toolchain is there) the Cortex-M7 firmware under QEMU.
xd_add_test(c_api_test SOURCES c_api_test.cc LIBS xd_planners xd_plan_tasks_lib xd_sim LABELS "planners;capi")
target_compile_definitions(c_api_test PRIVATE XD_PACK_DIR="${PROJECT_SOURCE_DIR}/packs")

# The plain-C example plans every shipped pack; its hashes must equal packs/plan_hashes.tsv.
add_test(NAME plan_hashes_pinned
  COMMAND bash ${PROJECT_SOURCE_DIR}/tools/timing/plan_hashes.sh check ${CMAKE_BINARY_DIR})
set_tests_properties(plan_hashes_pinned PROPERTIES LABELS "capi;packs" TIMEOUT 300)

# The Cortex-M7 firmware under QEMU (label firmware): same plan hashes as x86, and the
# link-time heap check. Skipped (77) without the toolchain or qemu, failed under
# XD_REQUIRE_FIRMWARE=1.
add_test(NAME firmware_plan_hashes
  COMMAND bash ${PROJECT_SOURCE_DIR}/tools/timing/firmware_hashes_test.sh ${XD_FIRMWARE_ELF})
add_test(NAME firmware_refuses_heap
  COMMAND bash ${PROJECT_SOURCE_DIR}/tools/timing/firmware_heap_probe_test.sh ${XD_FIRMWARE_DIR})
# The giant image (an STM32H7's 2 MiB flash and 512 KiB arena, enforced by its link): the five
# giant plans equal x86's too.
add_test(NAME firmware_plan_hashes_giant
  COMMAND bash ${PROJECT_SOURCE_DIR}/tools/timing/firmware_hashes_test.sh ${XD_FIRMWARE_DIR}/xd_firmware_giant.elf)
set_tests_properties(firmware_plan_hashes firmware_plan_hashes_giant firmware_refuses_heap PROPERTIES
  LABELS firmware SKIP_RETURN_CODE 77 TIMEOUT 600)

# Instruction-count bounds per pack (packs/timing/*.tsv, label timing): the firmware under
# QEMU -icount, and x86-64 under callgrind. Exact counts, so any growth past the margin fails.
add_test(NAME timing_bounds_cortex_m7
  COMMAND bash ${PROJECT_SOURCE_DIR}/tools/timing/timing.sh check cortex-m7 ${CMAKE_BINARY_DIR})
add_test(NAME timing_bounds_cortex_m7_giant
  COMMAND bash ${PROJECT_SOURCE_DIR}/tools/timing/timing.sh check cortex-m7 ${CMAKE_BINARY_DIR}
          ${XD_FIRMWARE_DIR}/xd_firmware_giant.elf)
add_test(NAME timing_bounds_x86_callgrind
  COMMAND bash ${PROJECT_SOURCE_DIR}/tools/timing/timing.sh check x86-64-callgrind ${CMAKE_BINARY_DIR})
set_tests_properties(timing_bounds_cortex_m7 timing_bounds_cortex_m7_giant PROPERTIES
  LABELS "timing;firmware" SKIP_RETURN_CODE 77 TIMEOUT 600)
set_tests_properties(timing_bounds_x86_callgrind PROPERTIES LABELS timing SKIP_RETURN_CODE 77 TIMEOUT 900)

# The Cortex-M7 DSP-extension int8 kernel is bit-identical to the reference, on the core.
add_test(NAME firmware_kernel_dsp
  COMMAND bash ${PROJECT_SOURCE_DIR}/tools/timing/firmware_run.sh ${XD_FIRMWARE_DIR}/xd_kernel_test.elf)
# (The image exits 1 on any mismatch.)
set_tests_properties(firmware_kernel_dsp PROPERTIES LABELS firmware SKIP_RETURN_CODE 77 TIMEOUT 300)

# The float comparison path on dequantized int8 weights (packs without float weights).
xd_add_test(float_path_test SOURCES float_path_test.cc LIBS xd_planners LABELS planners)
target_compile_definitions(float_path_test PRIVATE XD_PACK_DIR="${PROJECT_SOURCE_DIR}/packs")

# The sampler's Jacobi segment order (one batched network call per DDIM step).
xd_add_test(segment_order_test SOURCES segment_order_test.cc LIBS xd_planners LABELS planners)
target_compile_definitions(segment_order_test PRIVATE XD_PACK_DIR="${PROJECT_SOURCE_DIR}/packs")

# The README's C++ example: a giant-maze plan reaches the goal (exit 0); a goal off the data is
# refused as invalid_goal, not planned.
add_test(NAME cpp_example_plans_giant_task1
  COMMAND xd_plan_once ${PROJECT_SOURCE_DIR}/packs/pointmaze-giant-stitch.xdp 0 0 52 36)
add_test(NAME cpp_example_refuses_goal_off_the_data
  COMMAND xd_plan_once ${PROJECT_SOURCE_DIR}/packs/pointmaze-giant-stitch.xdp 0 0 500 500)
set_tests_properties(cpp_example_plans_giant_task1 PROPERTIES LABELS "capi;packs"
  PASS_REGULAR_EXPRESSION "outcome=exact source=denoiser")
set_tests_properties(cpp_example_refuses_goal_off_the_data PROPERTIES LABELS "capi;packs"
  PASS_REGULAR_EXPRESSION "outcome=invalid_goal")
