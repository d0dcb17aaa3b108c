/* Minimal image layout for `make firmware-check`: a Cortex-M4F with 256 kB flash and 64 kB RAM
 * (e.g. STM32F303/F401 class). Only used to link and size the firmware, never flashed here.
 * The last 2 kB flash page holds the rig's key block (fwi_auth.h), written separately: the image
 * has no bytes there, so flashing an image keeps the key. */
ENTRY(fwi_reset_handler)
_stack_size = 4K;
MEMORY
{
    FLASH (rx)  : ORIGIN = 0x08000000, LENGTH = 254K
    KEYPAGE (r) : ORIGIN = 0x0803F800, LENGTH = 2K
    RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 64K
}
SECTIONS
{
    .isr_vector : { KEEP(*(.isr_vector)) } > FLASH
    .text : {
        *(.text*) *(.rodata*)
        *(.glue_7) *(.glue_7t)
        KEEP(*(.init)) KEEP(*(.fini))
        . = ALIGN(4);
    } > FLASH
    .ARM.exidx : { *(.ARM.exidx*) } > FLASH
    _sidata = LOADADDR(.data);
    .data : { . = ALIGN(4); _sdata = .; *(.data*) . = ALIGN(4); _edata = .; } > RAM AT> FLASH
    .bss (NOLOAD) : { . = ALIGN(4); _sbss = .; *(.bss*) *(COMMON) . = ALIGN(4); _ebss = .; } > RAM
    .fwi_key (NOLOAD) : { fwi_key_block = .; . += 80; } > KEYPAGE
    .stack (NOLOAD) : { . = ALIGN(8); . += _stack_size; _estack = .; } > RAM
}
