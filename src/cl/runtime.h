/* OpenCL runtime: device choice, one program built from kernels/ at start-up,
 * kernels by name, buffers. */
#ifndef HC_CL_RUNTIME_H
#define HC_CL_RUNTIME_H

#define CL_TARGET_OPENCL_VERSION 120
#include <CL/cl.h>
#include <stddef.h>

#include "../core/status.h"

#include "../../kernels/shared.h" /* HC_PPW: pixels per work-item */

typedef struct hc_cl hc_cl;

typedef struct hc_cl_options {
  /* Platform: index ("0", digits only) or a case-insensitive substring of
   * its name. NULL or "": $HC_CL_PLATFORM (unless empty), else the first
   * PoCL platform, else the first. */
  const char *platform;
  /* Device: index within the platform, a name substring, or "cpu"/"gpu"
   * (the first device of that type). NULL or "": $HC_CL_DEVICE (unless
   * empty), else the platform's first device. */
  const char *device;
} hc_cl_options;

/* Picks the platform and device that opt (or the environment) names and
 * creates nothing, so that a tool can refuse a bad selector before it
 * starts. HC_E_NODEV: no platform installed, or the chosen one has no
 * devices (the C path may stand in); HC_E_NOMATCH: a selector matches
 * none (the message lists those there are: a bad value). */
hc_status hc_cl_pick(const hc_cl_options *opt, cl_platform_id *platform,
                     cl_device_id *device);
/* Picks the device (hc_cl_pick, the same codes) and builds every kernel
 * family; on a build failure the build log goes to stderr. */
hc_status hc_cl_new(hc_cl **out, const hc_cl_options *opt);
void hc_cl_release(hc_cl *cl);
/* A second runtime on parent's device and context, with its own command
 * queue and kernel objects, for a second host thread: buffers of either
 * are valid in both, but the queues do not order each other's commands
 * (finish one before the other reads what it wrote). Release it before
 * the parent's buffers that it uses. */
hc_status hc_cl_new_sibling(hc_cl **out, const hc_cl *parent);

cl_context hc_cl_context(const hc_cl *cl);
cl_command_queue hc_cl_queue(const hc_cl *cl);
cl_device_id hc_cl_device(const hc_cl *cl);
/* "platform / device" for logs. */
const char *hc_cl_describe(const hc_cl *cl);

/* Kernel by function name, created once and cached. NULL if absent. */
cl_kernel hc_cl_kernel(hc_cl *cl, const char *name);

/* Sets kernel arguments: pairs of (size_t size, const void *value), ended by
 * a size of 0. Example: hc_cl_args(k, sizeof(cl_mem), &buf, sizeof(int), &w, 0)
 */
hc_status hc_cl_args(cl_kernel k, ...);

/* Enqueues a 2D range (global sizes are rounded up by the caller); `stage`
 * names it in an error message. */
hc_status hc_cl_run2d(hc_cl *cl, cl_kernel k, size_t gx, size_t gy,
                      const char *stage);
/* The same with an explicit work-group size (for kernels that use local
 * memory); global sizes are rounded up to multiples of it, so kernels must
 * guard against ids past their image. */
hc_status hc_cl_run2d_local(hc_cl *cl, cl_kernel k, size_t gx, size_t gy,
                            size_t lx, size_t ly, const char *stage);

hc_status hc_cl_buffer(hc_cl *cl, size_t bytes, cl_mem *out);
hc_status hc_cl_write(hc_cl *cl, cl_mem buf, size_t offset, size_t bytes,
                      const void *src);
hc_status hc_cl_read(hc_cl *cl, cl_mem buf, size_t offset, size_t bytes,
                     void *dst);
/* Device-side copy of the first `bytes` of src into dst. */
hc_status hc_cl_copy(hc_cl *cl, cl_mem src, cl_mem dst, size_t bytes);
hc_status hc_cl_fill(hc_cl *cl, cl_mem buf, unsigned char value, size_t bytes);
hc_status hc_cl_finish(hc_cl *cl);
/* Wraps an OpenCL error code with context into an hc_status. */
hc_status hc_cl_check(cl_int err, const char *what);
const char *hc_cl_error_name(cl_int err);

/* Bytes of device memory allocated through hc_cl_buffer and still live. */
size_t hc_cl_bytes_allocated(const hc_cl *cl);
void hc_cl_buffer_release(hc_cl *cl, cl_mem *buf, size_t bytes);

/* Nonzero when the device reports CL_DEVICE_HOST_UNIFIED_MEMORY (PoCL's CPU
 * device, integrated GPUs): a buffer over host memory then costs no copy. */
int hc_cl_host_unified(const hc_cl *cl);
/* Nonzero when hc_cl_wrap_host can take this pointer. */
int hc_cl_can_wrap_host(const hc_cl *cl, const void *host);
/* A device buffer over `bytes` of host memory (CL_MEM_USE_HOST_PTR), no
 * copy; read-only unless device_writes. Only on a host-unified device and
 * for a pointer aligned to the device's base-address alignment (else
 * HC_E_UNSUPPORTED: copy instead). The memory must stay valid until the
 * buffer is released and the queue has finished with it; host and device
 * see the same bytes between commands (map/unmap orders them where a
 * device keeps its own copy). Not counted in hc_cl_bytes_allocated. */
hc_status hc_cl_wrap_host(hc_cl *cl, const void *host, size_t bytes,
                          int device_writes, cl_mem *out);

static inline size_t hc_cl_round_up(size_t v, size_t m) {
  return (v + m - 1) / m * m;
}

#endif
