/* Memory map of QEMU's mps2-an500 (Arm MPS2 FPGA image AN500, Cortex-M7): 4 MB of ZBT SSRAM1 at
   0x00000000 holds the vector table and the program (our "flash"), 4 MB of ZBT SSRAM2/3 at
   0x20000000 the data, bss, heap and stack (our "RAM"). The size limits of the issue (128 KB of
   flash, 32 KB of data + bss) are checked by run.sh on `arm-none-eabi-size`, not here: the replay
   program carries its recorded states in flash and is not held to them. */
MEMORY
{
  FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}

ENTRY(Reset_Handler)
_estack = ORIGIN(RAM) + LENGTH(RAM);
_stack_size = 0x10000;  /* 64 KB reserved below _estack; painted and measured by the programs */

SECTIONS
{
  .isr_vector : { KEEP(*(.isr_vector)) } > FLASH

  .text :
  {
    *(.text .text.* .gnu.linkonce.t.*)
    KEEP(*(.init)) KEEP(*(.fini))
    *(.rodata .rodata.* .gnu.linkonce.r.*)
    . = ALIGN(4);
  } > FLASH

  .ARM.extab : { *(.ARM.extab* .gnu.linkonce.armextab.*) } > FLASH
  .ARM.exidx : { __exidx_start = .; *(.ARM.exidx* .gnu.linkonce.armexidx.*) __exidx_end = .; } > FLASH

  .preinit_array : { PROVIDE_HIDDEN(__preinit_array_start = .); KEEP(*(.preinit_array*)) PROVIDE_HIDDEN(__preinit_array_end = .); } > FLASH
  .init_array : { PROVIDE_HIDDEN(__init_array_start = .); KEEP(*(SORT(.init_array.*))) KEEP(*(.init_array*)) PROVIDE_HIDDEN(__init_array_end = .); } > FLASH
  .fini_array : { PROVIDE_HIDDEN(__fini_array_start = .); KEEP(*(SORT(.fini_array.*))) KEEP(*(.fini_array*)) PROVIDE_HIDDEN(__fini_array_end = .); } > FLASH

  _sidata = LOADADDR(.data);
  .data : ALIGN(8)
  {
    _sdata = .;
    *(.data .data.* .gnu.linkonce.d.*)
    . = ALIGN(8);
    _edata = .;
  } > RAM AT > FLASH

  .bss (NOLOAD) : ALIGN(8)
  {
    _sbss = .;
    *(.bss .bss.* .gnu.linkonce.b.*)
    *(COMMON)
    . = ALIGN(8);
    _ebss = .;
  } > RAM

  /* The heap (newlib's _sbrk from nosys) starts at `end` and grows up towards the stack. */
  . = ALIGN(8);
  PROVIDE(end = .);
  PROVIDE(_end = .);
  _stack_bottom = _estack - _stack_size;
}
