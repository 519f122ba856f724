/* LM3S6965 (QEMU's lm3s6965evb, a Cortex-M3): 256 KiB flash at 0, 64 KiB SRAM at 0x20000000. */
MEMORY { FLASH (rx) : ORIGIN = 0x00000000, LENGTH = 256K  RAM (rwx) : ORIGIN = 0x20000000, LENGTH = 64K }
ENTRY(reset_handler)
SECTIONS {
  .text : { KEEP(*(.vectors)) *(.text*) *(.rodata*) . = ALIGN(4); _etext = .; } > FLASH
  .ARM.exidx : { *(.ARM.exidx*) } > FLASH
  .data : AT(ADDR(.ARM.exidx) + SIZEOF(.ARM.exidx)) { _sdata = .; *(.data*) . = ALIGN(4); _edata = .; } > RAM
  _sidata = LOADADDR(.data);
  .bss : { _sbss = .; *(.bss*) *(COMMON) . = ALIGN(4); _ebss = .; } > RAM
  _estack = ORIGIN(RAM) + LENGTH(RAM);
  end = _ebss;
}
