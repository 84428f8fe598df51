/* The 64 KiB profile: the same chip, but the program may use only 64 KiB of RAM in all, statics
 * and stack, as on a smaller part (or beside other firmware): RAM is the first 64 KiB of SRAM
 * and the stack runs down from its top to the end of the statics. build.rs uses this file
 * instead of stm32f405.x when the `profile-64k` feature is on. The linker fails when the
 * statics alone overflow it; `.ci/firmware` checks statics + measured stack against it.
 */
MEMORY
{
  FLASH : ORIGIN = 0x08000000, LENGTH = 1024K
  RAM   : ORIGIN = 0x20000000, LENGTH = 64K
}
