/* MPS2 AN386 (Cortex-M4F) as QEMU models it: 4 MiB SSRAM1 at 0 (code), 4 MiB SSRAM2/3 at
   0x20000000 (data); the program uses a small part of each. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   : ORIGIN = 0x20000000, LENGTH = 4M
}
