/* STM32F405RG as QEMU's netduinoplus2 models it: 1 MiB flash at 0x08000000, 192 KiB of SRAM at
 * 0x20000000.
 *
 * The silicon has 192 KiB too, but in two blocks: 128 KiB (112 + 16) of SRAM at 0x20000000 and
 * 64 KiB of core-coupled memory (CCM) at 0x10000000, which QEMU 7.2 does not model. The paper
 * planner at B = 4 lanes and M = 4 L-BFGS pairs is one 144 KB struct, more than the 128 KiB
 * block, so this map gives RAM the 192 KiB that QEMU has contiguous. On a real part, keep the
 * planner within the 128 KiB block (B = 4 with M = 2, B = 2 with M = 3 or B = 1 with M = 4;
 * firmware/README.md has the figures) and put the stack in CCM:
 *
 *   RAM : ORIGIN = 0x20000000, LENGTH = 128K
 *   CCM : ORIGIN = 0x10000000, LENGTH = 64K
 *   _stack_start = ORIGIN(CCM) + LENGTH(CCM);
 *
 * build.rs copies this file into OUT_DIR as memory.x, which cortex-m-rt's link.x INCLUDEs. */
MEMORY
{
  FLASH : ORIGIN = 0x08000000, LENGTH = 1024K
  RAM   : ORIGIN = 0x20000000, LENGTH = 192K
}
