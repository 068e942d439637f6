/* Heap policy for long-running processes. */
#ifndef HC_CORE_HEAP_H
#define HC_CORE_HEAP_H

/* Keeps freed memory in the process's heap instead of returning it to
 * the system. By default glibc serves blocks above 128 KB-32 MB from
 * fresh mmap pages and trims the heap top, so a loop that allocates and
 * frees the same per-frame buffers faults every page in again each frame
 * (at grid 256 on tsinghua-lkB about a sixth of a hull frame). The
 * daemons and the batch tools call this once at start: resident memory
 * then stays at its peak, which is what a steady per-frame loop needs
 * anyway. Returns 0 when the C library has no such knobs (non-glibc). */
int hc_heap_retain(void);

#endif
