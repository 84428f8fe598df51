/* STM32F405RG as QEMU's netduinoplus2 models it: 1 MiB flash at 0x08000000, 192 KiB of SRAM at
 * 0x20000000. build.rs copies this file into OUT_DIR as memory.x, which cortex-m-rt's link.x
 * INCLUDEs; the stack runs down from the top of RAM to the end of the statics.
 *
 * The image needs more than 128 KiB: 117,912 bytes of statics (the planner, 113,084) plus a
 * 61,596-byte stack at its deepest, while dao-core decodes the scenario (7,808 while planning).
 * So RAM is the 192 KiB that QEMU maps contiguous here.
 *
 * The silicon has 192 KiB too, but in two blocks: 128 KiB (112 + 16) of SRAM at 0x20000000 and
 * 64 KiB of core-coupled memory (CCM) at 0x10000000, which QEMU 7.2 does not model. On a real
 * part, keep the statics in SRAM and put the stack in CCM (it fits, with 3.9 KB to spare):
 *
 *   RAM : ORIGIN = 0x20000000, LENGTH = 128K
 *   CCM : ORIGIN = 0x10000000, LENGTH = 64K
 *   _stack_start = ORIGIN(CCM) + LENGTH(CCM);
 *   _stack_end = ORIGIN(CCM);
 */
MEMORY
{
  FLASH : ORIGIN = 0x08000000, LENGTH = 1024K
  RAM   : ORIGIN = 0x20000000, LENGTH = 192K
}
