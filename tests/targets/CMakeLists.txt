# The C API (targets/c_example, xd/c/xdiffuser.h), the pinned plan hashes of every shipped
# pack, and (when the Arm toolchain is there) the Cortex-M7 firmware under QEMU.
xd_add_test(c_api_test SOURCES c_api_test.cc LIBS xd_planners xd_plan_tasks_lib xd_sim LABELS "planners;capi")
target_compile_definitions(c_api_test PRIVATE XD_PACK_DIR="${PROJECT_SOURCE_DIR}/packs")

# The plain-C example plans every shipped pack; its hashes must equal packs/plan_hashes.tsv.
add_test(NAME plan_hashes_pinned
  COMMAND bash ${PROJECT_SOURCE_DIR}/tools/timing/plan_hashes.sh check ${CMAKE_BINARY_DIR})
set_tests_properties(plan_hashes_pinned PROPERTIES LABELS "capi;packs" TIMEOUT 300)
