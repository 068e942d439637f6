#include "heap.h"

#include <stdlib.h> /* defines __GLIBC__ on glibc */

#ifdef __GLIBC__
#include <malloc.h>
#endif

int hc_heap_retain(void) {
#ifdef __GLIBC__
  /* 32 MB is glibc's ceiling for the mmap threshold on 64-bit; blocks
   * above it (none per frame here) still get their own mappings. */
  int ok = mallopt(M_MMAP_THRESHOLD, 32 * 1024 * 1024);
  ok &= mallopt(M_TRIM_THRESHOLD, 1024 * 1024 * 1024);
  return ok;
#else
  return 0;
#endif
}
