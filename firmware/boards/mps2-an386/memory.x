/* QEMU mps2-an386: code and vectors at 0x0000_0000, RAM at 0x2000_0000 (4 MiB each). */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   : ORIGIN = 0x20000000, LENGTH = 4M
}
