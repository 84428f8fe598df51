/* STM32F405RG as QEMU's netduinoplus2 models it: 1 MiB flash at 0x08000000, SRAM at 0x20000000.
 * QEMU maps 192 KiB of SRAM there; the silicon has 112 + 16 KiB contiguous (the other 64 KiB
 * are CCM at 0x10000000, not DMA-able). The image is held to the 128 KiB that real chips have,
 * so what passes here fits the part. build.rs copies this file into OUT_DIR as memory.x, which
 * cortex-m-rt's link.x INCLUDEs. */
MEMORY
{
  FLASH : ORIGIN = 0x08000000, LENGTH = 1024K
  RAM   : ORIGIN = 0x20000000, LENGTH = 128K
}
