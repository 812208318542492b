/* Linker script for the Arm MPS2 AN500 (Cortex-M7) as QEMU models it (qemu-system-arm -M
 * mps2-an500, checked with `info mtree`):
 *   0x00000000  4 MiB  ZBT SSRAM1   vectors, code, read-only data, the embedded planner pack
 *   0x20000000  4 MiB  ZBT SSRAM2/3 data, bss, stack
 *   0x60000000 16 MiB  PSRAM        the planner arena (the largest region)
 * No heap: there is no .heap section and no _sbrk; the ASSERT below fails the link when any
 * heap function is linked in at all. */
MEMORY
{
  CODE  (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
  SRAM  (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
  PSRAM (rw)  : ORIGIN = 0x60000000, LENGTH = 16M
}

ENTRY(xd_reset_handler)
__stack_top = ORIGIN(SRAM) + LENGTH(SRAM);

SECTIONS
{
  .text :
  {
    KEEP(*(.vectors))
    *(.text .text.*)
    *(.rodata .rodata.*)
    . = ALIGN(4);
    __init_array_start = .;
    KEEP(*(SORT(.init_array.*)))
    KEEP(*(.init_array))
    __init_array_end = .;
  } > CODE

  .ARM.exidx : { *(.ARM.exidx* .gnu.linkonce.armexidx.*) } > CODE

  .data : ALIGN(8)
  {
    __data_start = .;
    *(.data .data.*)
    . = ALIGN(8);
    __data_end = .;
  } > SRAM AT > CODE
  __data_load = LOADADDR(.data);

  .bss (NOLOAD) : ALIGN(8)
  {
    __bss_start = .;
    *(.bss .bss.* COMMON)
    . = ALIGN(8);
    __bss_end = .;
  } > SRAM

  .arena (NOLOAD) : ALIGN(16) { *(.arena .arena.*) } > PSRAM

}

ASSERT(__bss_end + 0x10000 <= __stack_top, "less than 64 KiB of stack left in SRAM")
/* Budgets an image may set with --defsym (the giant image: an STM32H7's 2 MiB flash and a
 * 512 KiB arena); without them the regions above are the limits. Flash use is everything
 * loaded from CODE: .text, .ARM.exidx and the .data initialisers. */
ASSERT(__data_load + SIZEOF(.data) - ORIGIN(CODE) <= (DEFINED(__xd_code_budget) ? __xd_code_budget : LENGTH(CODE)),
       "xdiffuser firmware: code, constants and the pack exceed the image's flash budget")
ASSERT(SIZEOF(.arena) <= (DEFINED(__xd_arena_budget) ? __xd_arena_budget : LENGTH(PSRAM)),
       "xdiffuser firmware: the arena exceeds the image's RAM budget")
ASSERT(!DEFINED(malloc) && !DEFINED(_malloc_r) && !DEFINED(free) && !DEFINED(_free_r) &&
       !DEFINED(calloc) && !DEFINED(_calloc_r) && !DEFINED(realloc) && !DEFINED(_realloc_r) &&
       !DEFINED(_sbrk) && !DEFINED(_sbrk_r) && !DEFINED(_Znwj) && !DEFINED(_Znaj) &&
       !DEFINED(_ZdlPv) && !DEFINED(_ZdaPv),
       "xdiffuser firmware: a heap function (malloc/free/new/_sbrk) is linked in; the firmware must not use the heap")
