/* The planner pack, embedded in read-only memory (16-byte aligned: the pack is read in place).
 * XD_PACK_PATH is set by CMakeLists.txt. */
  .section .rodata.xd_pack, "a"
  .balign 16
  .global xd_embedded_pack
xd_embedded_pack:
  .incbin XD_PACK_PATH
  .global xd_embedded_pack_end
xd_embedded_pack_end:
  .byte 0
