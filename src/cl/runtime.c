#define _GNU_SOURCE
#include "runtime.h"

#include <ctype.h>
#include <errno.h>
#include <limits.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "../core/log.h"
#include "../core/timing.h"

/* Generated from kernels/ at build time (scripts/embed_kernels.sh). */
extern const char hc_kernel_source[];

#define MAX_KERNELS 96

struct hc_cl {
  cl_platform_id platform;
  cl_device_id device;
  cl_context context;
  cl_command_queue queue;
  cl_program program;
  int host_unified;  /* the device works on host memory (CPU, iGPU) */
  size_t base_align; /* CL_DEVICE_MEM_BASE_ADDR_ALIGN, in bytes */
  char describe[256];
  struct {
    char name[64];
    cl_kernel kernel;
  } kernels[MAX_KERNELS];
  int nkernels;
  size_t allocated;
};

const char *hc_cl_error_name(cl_int err) {
  switch (err) {
  case CL_SUCCESS:
    return "CL_SUCCESS";
  case CL_DEVICE_NOT_FOUND:
    return "CL_DEVICE_NOT_FOUND";
  case CL_OUT_OF_RESOURCES:
    return "CL_OUT_OF_RESOURCES";
  case CL_OUT_OF_HOST_MEMORY:
    return "CL_OUT_OF_HOST_MEMORY";
  case CL_MEM_OBJECT_ALLOCATION_FAILURE:
    return "CL_MEM_OBJECT_ALLOCATION_FAILURE";
  case CL_BUILD_PROGRAM_FAILURE:
    return "CL_BUILD_PROGRAM_FAILURE";
  case CL_INVALID_VALUE:
    return "CL_INVALID_VALUE";
  case CL_INVALID_KERNEL_NAME:
    return "CL_INVALID_KERNEL_NAME";
  case CL_INVALID_ARG_INDEX:
    return "CL_INVALID_ARG_INDEX";
  case CL_INVALID_ARG_SIZE:
    return "CL_INVALID_ARG_SIZE";
  case CL_INVALID_ARG_VALUE:
    return "CL_INVALID_ARG_VALUE";
  case CL_INVALID_KERNEL_ARGS:
    return "CL_INVALID_KERNEL_ARGS";
  case CL_INVALID_WORK_GROUP_SIZE:
    return "CL_INVALID_WORK_GROUP_SIZE";
  case CL_INVALID_GLOBAL_WORK_SIZE:
    return "CL_INVALID_GLOBAL_WORK_SIZE";
  case CL_INVALID_BUFFER_SIZE:
    return "CL_INVALID_BUFFER_SIZE";
  case CL_INVALID_MEM_OBJECT:
    return "CL_INVALID_MEM_OBJECT";
  case -1001:
    return "CL_PLATFORM_NOT_FOUND_KHR";
  default:
    return "CL error";
  }
}

hc_status hc_cl_check(cl_int err, const char *what) {
  if (err == CL_SUCCESS)
    return HC_OK;
  return hc_fail(HC_E_CL, "%s: %s (%d)", what, hc_cl_error_name(err), err);
}

/* An index is digits alone: " 0", "+0" and "1x" are names. */
static int parse_index(const char *sel, unsigned long *out) {
  if (!*sel)
    return 0;
  for (const char *c = sel; *c; c++)
    if (!isdigit((unsigned char)*c))
      return 0;
  errno = 0;
  *out = strtoul(sel, NULL, 10);
  if (errno) /* too long for any index: matches none */
    *out = ULONG_MAX;
  return 1;
}

/* Matches an index ("1") or a case-insensitive name substring. */
static int selector_matches(const char *sel, cl_uint index, const char *name) {
  unsigned long v;
  if (parse_index(sel, &v))
    return v == index;
  return strcasestr(name, sel) != NULL;
}

/* The option if it is given and not empty, else the environment's (also
 * when not empty), else NULL: the default choice. */
static const char *selector(const char *given, const char *env, int *from_env) {
  *from_env = 0;
  if (given && *given)
    return given;
  const char *e = getenv(env);
  *from_env = e && *e;
  return *from_env ? e : NULL;
}

/* Appends to a list of names for a message; "..." once it is full. */
static void list_add(char *buf, size_t cap, cl_uint i, const char *name,
                     const char *type) {
  size_t len = strlen(buf);
  if (len + 4 >= cap)
    return;
  int n = snprintf(buf + len, cap - len, "%s%u: %s%s%s%s", len ? ", " : "", i,
                   name, *type ? " (" : "", type, *type ? ")" : "");
  if (n < 0 || (size_t)n >= cap - len)
    snprintf(buf + (cap > 4 ? cap - 4 : 0), 4, "...");
}

/* Every platform, counted first so that none is cut off. */
static hc_status platform_ids(cl_platform_id **ids, cl_uint *n) {
  *ids = NULL;
  *n = 0;
  cl_int err = clGetPlatformIDs(0, NULL, n);
  if (err != CL_SUCCESS || *n == 0)
    return hc_fail(HC_E_NODEV,
                   "no OpenCL platform found (%s (%d); is pocl-opencl-icd "
                   "installed? run `make deps`)",
                   hc_cl_error_name(err), err);
  cl_uint got = 0;
  *ids = calloc(*n, sizeof **ids);
  if (!*ids)
    return hc_fail(HC_E_NOMEM, "cannot list %u OpenCL platforms", *n);
  err = clGetPlatformIDs(*n, *ids, &got);
  if (err != CL_SUCCESS) {
    free(*ids);
    *ids = NULL;
    return hc_fail(HC_E_NODEV, "cannot list the OpenCL platforms: %s (%d)",
                   hc_cl_error_name(err), err);
  }
  *n = got < *n ? got : *n;
  return HC_OK;
}

/* sel NULL: the first PoCL platform, else the first. */
static hc_status pick_platform(const char *sel, int from_env,
                               cl_platform_id *out) {
  cl_platform_id *ids;
  cl_uint n;
  HC_TRY(platform_ids(&ids, &n));
  int hit = -1;
  char names[640] = "";
  for (cl_uint i = 0; i < n && hit < 0; i++) {
    char name[128] = "";
    clGetPlatformInfo(ids[i], CL_PLATFORM_NAME, sizeof name, name, NULL);
    list_add(names, sizeof names, i, name, "");
    if (sel ? selector_matches(sel, i, name)
            : strcasestr(name, "Portable Computing Language") != NULL)
      hit = (int)i;
  }
  if (hit < 0 && !sel)
    hit = 0;
  if (hit >= 0)
    *out = ids[hit];
  free(ids);
  if (hit < 0)
    return hc_fail(HC_E_NOMATCH,
                   "no OpenCL platform matches '%s'%s; there are %s", sel,
                   from_env ? " (from $HC_CL_PLATFORM)" : "", names);
  return HC_OK;
}

/* "cpu"/"gpu" select by type, anything else as selector_matches. */
static int device_matches(const char *sel, cl_uint i, cl_device_id id,
                          char *name, size_t cap, const char **type) {
  cl_device_type t = 0;
  clGetDeviceInfo(id, CL_DEVICE_NAME, cap, name, NULL);
  clGetDeviceInfo(id, CL_DEVICE_TYPE, sizeof t, &t, NULL);
  *type = (t & CL_DEVICE_TYPE_GPU)   ? "gpu"
          : (t & CL_DEVICE_TYPE_CPU) ? "cpu"
                                     : "other";
  if (!sel)
    return 1;
  if (!strcasecmp(sel, "cpu"))
    return (t & CL_DEVICE_TYPE_CPU) != 0;
  if (!strcasecmp(sel, "gpu"))
    return (t & CL_DEVICE_TYPE_GPU) != 0;
  return selector_matches(sel, i, name);
}

/* Every device of the platform, counted first. */
static hc_status device_ids(cl_platform_id p, cl_device_id **ids, cl_uint *n) {
  *ids = NULL;
  *n = 0;
  char pname[128] = "";
  clGetPlatformInfo(p, CL_PLATFORM_NAME, sizeof pname, pname, NULL);
  cl_int err = clGetDeviceIDs(p, CL_DEVICE_TYPE_ALL, 0, NULL, n);
  if (err == CL_SUCCESS && *n > 0) {
    cl_uint got = 0;
    if (!(*ids = calloc(*n, sizeof **ids)))
      return hc_fail(HC_E_NOMEM, "cannot list %u OpenCL devices", *n);
    err = clGetDeviceIDs(p, CL_DEVICE_TYPE_ALL, *n, *ids, &got);
    *n = got < *n ? got : *n;
  }
  if (err == CL_SUCCESS && *n > 0)
    return HC_OK;
  free(*ids);
  *ids = NULL;
  return hc_fail(HC_E_NODEV, "OpenCL platform '%s' has no devices: %s (%d)",
                 pname, hc_cl_error_name(err), err);
}

static hc_status pick_device(cl_platform_id p, const char *sel, int from_env,
                             cl_device_id *out) {
  cl_device_id *ids;
  cl_uint n;
  HC_TRY(device_ids(p, &ids, &n));
  int hit = -1;
  char names[640] = "";
  for (cl_uint i = 0; i < n && hit < 0; i++) {
    char name[128] = "";
    const char *type;
    if (device_matches(sel, i, ids[i], name, sizeof name, &type))
      hit = (int)i;
    list_add(names, sizeof names, i, name, type);
  }
  if (hit >= 0)
    *out = ids[hit];
  free(ids);
  if (hit < 0)
    return hc_fail(HC_E_NOMATCH,
                   "no OpenCL device matches '%s'%s; there are %s", sel,
                   from_env ? " (from $HC_CL_DEVICE)" : "", names);
  return HC_OK;
}

hc_status hc_cl_pick(const hc_cl_options *opt, cl_platform_id *platform,
                     cl_device_id *device) {
  int penv, denv;
  const char *psel =
      selector(opt ? opt->platform : NULL, "HC_CL_PLATFORM", &penv);
  const char *dsel = selector(opt ? opt->device : NULL, "HC_CL_DEVICE", &denv);
  HC_TRY(pick_platform(psel, penv, platform));
  return pick_device(*platform, dsel, denv, device);
}

/* The whole build log to stderr: it runs to many kilobytes, more than a
 * status message holds. */
static void print_build_log(const hc_cl *cl) {
  size_t len = 0;
  clGetProgramBuildInfo(cl->program, cl->device, CL_PROGRAM_BUILD_LOG, 0, NULL,
                        &len);
  char *log = len ? malloc(len + 1) : NULL;
  if (log &&
      clGetProgramBuildInfo(cl->program, cl->device, CL_PROGRAM_BUILD_LOG, len,
                            log, NULL) == CL_SUCCESS) {
    log[len] = '\0';
    hc_error("kernel build log:\n%s", log);
  } else {
    hc_error("kernel build failed and left no log");
  }
  free(log);
}

static hc_status build_program(hc_cl *cl) {
  cl_int err;
  const char *src = hc_kernel_source;
  cl->program = clCreateProgramWithSource(cl->context, 1, &src, NULL, &err);
  HC_TRY(hc_cl_check(err, "clCreateProgramWithSource"));
  uint64_t t0 = hc_now_ns();
  /* No fast-math: the C references are the oracle, and masks must match;
   * ask for IEEE division and sqrt where the device can do them (GPUs
   * otherwise allow 2.5 ulp, which moves pixels across thresholds). */
  cl_device_fp_config fp = 0;
  clGetDeviceInfo(cl->device, CL_DEVICE_SINGLE_FP_CONFIG, sizeof fp, &fp, NULL);
  const char *opts =
      (fp & CL_FP_CORRECTLY_ROUNDED_DIVIDE_SQRT)
          ? "-cl-std=CL1.2 -cl-fp32-correctly-rounded-divide-sqrt"
          : "-cl-std=CL1.2";
  err = clBuildProgram(cl->program, 1, &cl->device, opts, NULL, NULL);
  if (err != CL_SUCCESS) {
    print_build_log(cl);
    return hc_fail(HC_E_BUILD,
                   "kernel build failed: %s (%d); the build log is above",
                   hc_cl_error_name(err), err);
  }
  hc_debug("kernels built in %.1f ms", (double)(hc_now_ns() - t0) / 1e6);
  return HC_OK;
}

hc_status hc_cl_new(hc_cl **out, const hc_cl_options *opt) {
  *out = NULL;
  hc_cl *cl = calloc(1, sizeof *cl);
  if (!cl)
    return hc_fail(HC_E_NOMEM, "cannot allocate OpenCL runtime");
  hc_status s = hc_cl_pick(opt, &cl->platform, &cl->device);
  cl_int err = CL_SUCCESS;
  if (s == HC_OK) {
    cl->context = clCreateContext(NULL, 1, &cl->device, NULL, NULL, &err);
    s = hc_cl_check(err, "clCreateContext");
  }
  if (s == HC_OK) {
    cl->queue = clCreateCommandQueue(cl->context, cl->device, 0, &err);
    s = hc_cl_check(err, "clCreateCommandQueue");
  }
  if (s == HC_OK)
    s = build_program(cl);
  if (s != HC_OK) {
    hc_cl_release(cl);
    return s;
  }
  cl_bool unified = CL_FALSE;
  cl_uint align_bits = 0;
  clGetDeviceInfo(cl->device, CL_DEVICE_HOST_UNIFIED_MEMORY, sizeof unified,
                  &unified, NULL);
  clGetDeviceInfo(cl->device, CL_DEVICE_MEM_BASE_ADDR_ALIGN, sizeof align_bits,
                  &align_bits, NULL);
  cl->host_unified = unified == CL_TRUE;
  cl->base_align = align_bits >= 8 ? align_bits / 8 : 1;
  char pname[100] = "", dname[100] = "";
  clGetPlatformInfo(cl->platform, CL_PLATFORM_NAME, sizeof pname, pname, NULL);
  clGetDeviceInfo(cl->device, CL_DEVICE_NAME, sizeof dname, dname, NULL);
  snprintf(cl->describe, sizeof cl->describe, "%s / %s", pname, dname);
  *out = cl;
  return HC_OK;
}

void hc_cl_release(hc_cl *cl) {
  if (!cl)
    return;
  for (int i = 0; i < cl->nkernels; i++)
    clReleaseKernel(cl->kernels[i].kernel);
  if (cl->program)
    clReleaseProgram(cl->program);
  if (cl->queue)
    clReleaseCommandQueue(cl->queue);
  if (cl->context)
    clReleaseContext(cl->context);
  free(cl);
}

cl_context hc_cl_context(const hc_cl *cl) { return cl->context; }
cl_command_queue hc_cl_queue(const hc_cl *cl) { return cl->queue; }
cl_device_id hc_cl_device(const hc_cl *cl) { return cl->device; }
const char *hc_cl_describe(const hc_cl *cl) { return cl->describe; }

cl_kernel hc_cl_kernel(hc_cl *cl, const char *name) {
  for (int i = 0; i < cl->nkernels; i++)
    if (strcmp(cl->kernels[i].name, name) == 0)
      return cl->kernels[i].kernel;
  if (cl->nkernels == MAX_KERNELS || strlen(name) >= 64) {
    hc_fail(HC_E_CL, "kernel table full or name too long: %s", name);
    return NULL;
  }
  cl_int err;
  cl_kernel k = clCreateKernel(cl->program, name, &err);
  if (err != CL_SUCCESS) {
    hc_fail(HC_E_CL, "no kernel '%s': %s", name, hc_cl_error_name(err));
    return NULL;
  }
  snprintf(cl->kernels[cl->nkernels].name, 64, "%s", name);
  cl->kernels[cl->nkernels++].kernel = k;
  return k;
}

hc_status hc_cl_args(cl_kernel k, ...) {
  va_list ap;
  va_start(ap, k);
  cl_uint index = 0;
  hc_status s = HC_OK;
  for (;;) {
    size_t size = va_arg(ap, size_t);
    if (size == 0)
      break;
    const void *value = va_arg(ap, const void *);
    cl_int err = clSetKernelArg(k, index, size, value);
    if (err != CL_SUCCESS) {
      s = hc_fail(HC_E_CL, "clSetKernelArg %u: %s", index,
                  hc_cl_error_name(err));
      break;
    }
    index++;
  }
  va_end(ap);
  return s;
}

static hc_status run(hc_cl *cl, cl_kernel k, const size_t *global,
                     const size_t *local, const char *stage) {
  if (!k)
    return HC_E_CL; /* hc_cl_kernel already recorded why */
  return hc_cl_check(clEnqueueNDRangeKernel(cl->queue, k, 2, NULL, global,
                                            local, 0, NULL, NULL),
                     stage);
}

hc_status hc_cl_run2d(hc_cl *cl, cl_kernel k, size_t gx, size_t gy,
                      const char *stage) {
  size_t global[2] = {gx ? gx : 1, gy ? gy : 1};
  return run(cl, k, global, NULL, stage);
}

hc_status hc_cl_run2d_local(hc_cl *cl, cl_kernel k, size_t gx, size_t gy,
                            size_t lx, size_t ly, const char *stage) {
  size_t local[2] = {lx, ly};
  size_t global[2] = {hc_cl_round_up(gx ? gx : 1, lx),
                      hc_cl_round_up(gy ? gy : 1, ly)};
  return run(cl, k, global, local, stage);
}

hc_status hc_cl_buffer(hc_cl *cl, size_t bytes, cl_mem *out) {
  cl_int err;
  *out = clCreateBuffer(cl->context, CL_MEM_READ_WRITE, bytes ? bytes : 1, NULL,
                        &err);
  if (err != CL_SUCCESS) {
    *out = NULL;
    return hc_fail(HC_E_CL, "cannot allocate %zu device bytes: %s", bytes,
                   hc_cl_error_name(err));
  }
  cl->allocated += bytes;
  return HC_OK;
}

void hc_cl_buffer_release(hc_cl *cl, cl_mem *buf, size_t bytes) {
  if (*buf) {
    clReleaseMemObject(*buf);
    cl->allocated -= bytes;
  }
  *buf = NULL;
}

size_t hc_cl_bytes_allocated(const hc_cl *cl) { return cl->allocated; }

hc_status hc_cl_new_sibling(hc_cl **out, const hc_cl *parent) {
  *out = NULL;
  hc_cl *cl = calloc(1, sizeof *cl);
  if (!cl)
    return hc_fail(HC_E_NOMEM, "cannot allocate OpenCL runtime");
  cl->platform = parent->platform;
  cl->device = parent->device;
  cl->host_unified = parent->host_unified;
  cl->base_align = parent->base_align;
  memcpy(cl->describe, parent->describe, sizeof cl->describe);
  /* The context and program are shared (reference counted); the queue and
   * the kernel objects are the sibling's own, since clSetKernelArg on one
   * kernel from two threads is not safe. */
  cl->context = parent->context;
  cl->program = parent->program;
  clRetainContext(cl->context);
  clRetainProgram(cl->program);
  cl_int err;
  cl->queue = clCreateCommandQueue(cl->context, cl->device, 0, &err);
  hc_status s = hc_cl_check(err, "clCreateCommandQueue");
  if (s != HC_OK) {
    hc_cl_release(cl);
    return s;
  }
  *out = cl;
  return HC_OK;
}

int hc_cl_host_unified(const hc_cl *cl) { return cl->host_unified; }

int hc_cl_can_wrap_host(const hc_cl *cl, const void *host) {
  return cl->host_unified && host && (uintptr_t)host % cl->base_align == 0;
}

hc_status hc_cl_wrap_host(hc_cl *cl, const void *host, size_t bytes,
                          int device_writes, cl_mem *out) {
  *out = NULL;
  if (!hc_cl_can_wrap_host(cl, host) || bytes == 0)
    return hc_fail(HC_E_UNSUPPORTED,
                   "host memory at %p cannot back a device buffer", host);
  cl_int err;
  /* USE_HOST_PTR takes a non-const pointer; a READ_ONLY buffer (kernels
   * taking it as const) never writes through it. */
  cl_mem_flags rw = device_writes ? CL_MEM_READ_WRITE : CL_MEM_READ_ONLY;
  *out = clCreateBuffer(cl->context, rw | CL_MEM_USE_HOST_PTR, bytes,
                        (void *)host, &err);
  if (err != CL_SUCCESS) {
    *out = NULL;
    return hc_fail(HC_E_CL, "cannot wrap %zu host bytes: %s", bytes,
                   hc_cl_error_name(err));
  }
  return HC_OK;
}

hc_status hc_cl_write(hc_cl *cl, cl_mem buf, size_t offset, size_t bytes,
                      const void *src) {
  return hc_cl_check(clEnqueueWriteBuffer(cl->queue, buf, CL_TRUE, offset,
                                          bytes, src, 0, NULL, NULL),
                     "clEnqueueWriteBuffer");
}

hc_status hc_cl_read(hc_cl *cl, cl_mem buf, size_t offset, size_t bytes,
                     void *dst) {
  return hc_cl_check(clEnqueueReadBuffer(cl->queue, buf, CL_TRUE, offset, bytes,
                                         dst, 0, NULL, NULL),
                     "clEnqueueReadBuffer");
}

hc_status hc_cl_copy(hc_cl *cl, cl_mem src, cl_mem dst, size_t bytes) {
  return hc_cl_check(
      clEnqueueCopyBuffer(cl->queue, src, dst, 0, 0, bytes, 0, NULL, NULL),
      "clEnqueueCopyBuffer");
}

hc_status hc_cl_fill(hc_cl *cl, cl_mem buf, unsigned char value, size_t bytes) {
  return hc_cl_check(
      clEnqueueFillBuffer(cl->queue, buf, &value, 1, 0, bytes, 0, NULL, NULL),
      "clEnqueueFillBuffer");
}

hc_status hc_cl_finish(hc_cl *cl) {
  return hc_cl_check(clFinish(cl->queue), "clFinish");
}
