/* The STM32F405RG's real memory map, which QEMU 10's netduinoplus2 models too: 1 MiB of flash
 * at 0x08000000, 128 KiB of SRAM at 0x20000000 (112 + 16 KiB, one block to the CPU) and 64 KiB
 * of core-coupled memory (CCM) at 0x10000000. build.rs copies this file into OUT_DIR as
 * memory.x, which cortex-m-rt's link.x INCLUDEs.
 *
 * The statics (.data, .bss, .uninit) go in SRAM, where DMA can reach them. CCM is reachable by
 * the CPU alone, which suits the stack and buffers only the CPU touches: the stack runs down from
 * the top of CCM to the end of the `.ccm` section (buffers a program places there with
 * `#[link_section = ".ccm"]`; NOLOAD, so the program initialises them itself). The linker fails
 * when the statics overflow SRAM or the `.ccm` buffers overflow CCM; `.ci/firmware` checks the
 * stack measured at run time against the room left in CCM.
 */
MEMORY
{
  FLASH : ORIGIN = 0x08000000, LENGTH = 1024K
  RAM   : ORIGIN = 0x20000000, LENGTH = 128K
  CCM   : ORIGIN = 0x10000000, LENGTH = 64K
}

SECTIONS
{
  .ccm (NOLOAD) : ALIGN(8)
  {
    __sccm = .;
    *(.ccm .ccm.*);
    . = ALIGN(8);
    __eccm = .;
  } > CCM
}

_stack_start = ORIGIN(CCM) + LENGTH(CCM);
_stack_end = __eccm;
