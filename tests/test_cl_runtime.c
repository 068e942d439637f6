/* The OpenCL runtime's device choice on fake platforms and devices (the
 * enumeration calls are replaced by link-time wrapping): more than 16 of
 * either stay selectable, indices are digits only, an empty selector is
 * unset, "cpu"/"gpu" pick by type, and a selector that matches nothing is
 * told apart from no platform at all, with the choices listed. Then, on
 * the real (PoCL) platform, a failed kernel build prints its whole log,
 * and the embedded kernel source keeps each file's own line numbers. */
#define _GNU_SOURCE
#include "testutil.h"

#include <glob.h>
#include <string.h>

#include "../src/core/status.h"

#define MAXFAKE 40

static int fake;        /* 0: the real calls */
static int nplat, ndev; /* fake counts (every platform has ndev devices) */
static int pocl_at;     /* index of the fake PoCL platform, -1: none */
static int gpu_at;      /* index of the one GPU device, -1: none */
static char objs[2][MAXFAKE];

static cl_platform_id plat(int i) { return (cl_platform_id)&objs[0][i]; }
static cl_device_id dev(int i) { return (cl_device_id)&objs[1][i]; }

cl_int __real_clGetPlatformIDs(cl_uint, cl_platform_id *, cl_uint *);
cl_int __wrap_clGetPlatformIDs(cl_uint num, cl_platform_id *ids, cl_uint *n) {
  if (!fake)
    return __real_clGetPlatformIDs(num, ids, n);
  if (n)
    *n = (cl_uint)nplat; /* the total, as OpenCL does: more than num */
  if (nplat == 0)
    return -1001; /* CL_PLATFORM_NOT_FOUND_KHR */
  for (cl_uint i = 0; ids && i < num && i < (cl_uint)nplat; i++)
    ids[i] = plat((int)i);
  return CL_SUCCESS;
}

/* Copies a string result as OpenCL does. */
static cl_int give(const char *v, size_t size, void *out, size_t *ret) {
  if (ret)
    *ret = strlen(v) + 1;
  if (out && size > 0)
    snprintf(out, size, "%s", v);
  return CL_SUCCESS;
}

cl_int __real_clGetPlatformInfo(cl_platform_id, cl_platform_info, size_t,
                                void *, size_t *);
cl_int __wrap_clGetPlatformInfo(cl_platform_id p, cl_platform_info what,
                                size_t size, void *out, size_t *ret) {
  if (!fake)
    return __real_clGetPlatformInfo(p, what, size, out, ret);
  int i = (int)((char *)p - objs[0]);
  char name[64];
  if (i == pocl_at)
    snprintf(name, sizeof name, "Portable Computing Language");
  else
    snprintf(name, sizeof name, "plat-%c", 'a' + i);
  return give(name, size, out, ret);
}

cl_int __real_clGetDeviceIDs(cl_platform_id, cl_device_type, cl_uint,
                             cl_device_id *, cl_uint *);
cl_int __wrap_clGetDeviceIDs(cl_platform_id p, cl_device_type t, cl_uint num,
                             cl_device_id *ids, cl_uint *n) {
  if (!fake)
    return __real_clGetDeviceIDs(p, t, num, ids, n);
  if (n)
    *n = (cl_uint)ndev;
  if (ndev == 0)
    return CL_DEVICE_NOT_FOUND;
  for (cl_uint i = 0; ids && i < num && i < (cl_uint)ndev; i++)
    ids[i] = dev((int)i);
  return CL_SUCCESS;
}

cl_int __real_clGetDeviceInfo(cl_device_id, cl_device_info, size_t, void *,
                              size_t *);
cl_int __wrap_clGetDeviceInfo(cl_device_id d, cl_device_info what, size_t size,
                              void *out, size_t *ret) {
  if (!fake)
    return __real_clGetDeviceInfo(d, what, size, out, ret);
  int i = (int)((char *)d - objs[1]);
  if (what == CL_DEVICE_TYPE) {
    cl_device_type t = i == gpu_at ? CL_DEVICE_TYPE_GPU : CL_DEVICE_TYPE_CPU;
    if (ret)
      *ret = sizeof t;
    if (out && size >= sizeof t)
      memcpy(out, &t, sizeof t);
    return CL_SUCCESS;
  }
  char name[64];
  snprintf(name, sizeof name, "dev-%c", 'a' + i);
  return give(name, size, out, ret);
}

/* A failing build with a log longer than any status message. */
static int fail_build;
#define LOG_LEN 5000

cl_int __real_clBuildProgram(cl_program, cl_uint, const cl_device_id *,
                             const char *,
                             void(CL_CALLBACK *)(cl_program, void *), void *);
cl_int __wrap_clBuildProgram(cl_program prog, cl_uint n,
                             const cl_device_id *devs, const char *opts,
                             void(CL_CALLBACK *cb)(cl_program, void *),
                             void *user) {
  if (!fail_build)
    return __real_clBuildProgram(prog, n, devs, opts, cb, user);
  return CL_BUILD_PROGRAM_FAILURE;
}

cl_int __real_clGetProgramBuildInfo(cl_program, cl_device_id,
                                    cl_program_build_info, size_t, void *,
                                    size_t *);
cl_int __wrap_clGetProgramBuildInfo(cl_program prog, cl_device_id d,
                                    cl_program_build_info what, size_t size,
                                    void *out, size_t *ret) {
  if (!fail_build || what != CL_PROGRAM_BUILD_LOG)
    return __real_clGetProgramBuildInfo(prog, d, what, size, out, ret);
  static char log[LOG_LEN + 1];
  memset(log, 'x', LOG_LEN);
  memcpy(log, "START-OF-LOG", 12);
  memcpy(log + LOG_LEN - 10, "END-OF-LOG", 10);
  log[LOG_LEN] = '\0';
  return give(log, size, out, ret);
}

static hc_status pick(const char *p, const char *d, cl_platform_id *pp,
                      cl_device_id *dd) {
  hc_cl_options o = {p, d};
  *pp = NULL;
  *dd = NULL;
  return hc_cl_pick(&o, pp, dd);
}

static int setup_fake(void **state) {
  (void)state;
  fake = 1;
  nplat = 20;
  ndev = 20;
  pocl_at = 7;
  gpu_at = 13;
  unsetenv("HC_CL_PLATFORM");
  unsetenv("HC_CL_DEVICE");
  return 0;
}

static int teardown_fake(void **state) {
  (void)state;
  fake = 0;
  unsetenv("HC_CL_PLATFORM");
  unsetenv("HC_CL_DEVICE");
  return 0;
}

/* Platforms and devices past the 16th are found by index and by name. */
static void test_past_sixteen(void **state) {
  (void)state;
  cl_platform_id p;
  cl_device_id d;
  assert_int_equal(pick("17", "19", &p, &d), HC_OK);
  assert_ptr_equal(p, plat(17));
  assert_ptr_equal(d, dev(19));
  assert_int_equal(pick("plat-s", "dev-r", &p, &d), HC_OK);
  assert_ptr_equal(p, plat(18));
  assert_ptr_equal(d, dev(17));
  assert_int_equal(pick("20", NULL, &p, &d), HC_E_NOMATCH);
  assert_non_null(strstr(hc_last_error(), "19: plat-t"));
}

/* No selector, or an empty one: the PoCL platform and its first device;
 * an empty option leaves the environment's choice in force. */
static void test_default_and_empty(void **state) {
  (void)state;
  cl_platform_id p;
  cl_device_id d;
  assert_int_equal(pick(NULL, NULL, &p, &d), HC_OK);
  assert_ptr_equal(p, plat(7));
  assert_ptr_equal(d, dev(0));
  assert_int_equal(pick("", "", &p, &d), HC_OK);
  assert_ptr_equal(p, plat(7));
  assert_ptr_equal(d, dev(0));
  setenv("HC_CL_PLATFORM", "", 1);
  setenv("HC_CL_DEVICE", "", 1);
  assert_int_equal(pick(NULL, NULL, &p, &d), HC_OK);
  assert_ptr_equal(p, plat(7));
  setenv("HC_CL_PLATFORM", "3", 1);
  assert_int_equal(pick("", NULL, &p, &d), HC_OK);
  assert_ptr_equal(p, plat(3));
  assert_int_equal(pick("4", NULL, &p, &d), HC_OK); /* the option wins */
  assert_ptr_equal(p, plat(4));
  setenv("HC_CL_PLATFORM", "nosuch", 1);
  assert_int_equal(pick(NULL, NULL, &p, &d), HC_E_NOMATCH);
  assert_non_null(strstr(hc_last_error(), "$HC_CL_PLATFORM"));
  unsetenv("HC_CL_PLATFORM");
  unsetenv("HC_CL_DEVICE");
  pocl_at = -1; /* no PoCL: the first */
  assert_int_equal(pick(NULL, NULL, &p, &d), HC_OK);
  assert_ptr_equal(p, plat(0));
  pocl_at = 7;
}

/* An index is digits alone; anything else is a name to look for. */
static void test_strict_index(void **state) {
  (void)state;
  static const char *const bad[] = {" 0", "+0", "0x",
                                    "-1", "1 ", "99999999999999999999999"};
  cl_platform_id p;
  cl_device_id d;
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
    if (pick(bad[i], NULL, &p, &d) != HC_E_NOMATCH)
      fail_msg("platform '%s' matched", bad[i]);
    assert_non_null(strstr(hc_last_error(), "0: plat-a"));
    if (pick(NULL, bad[i], &p, &d) != HC_E_NOMATCH)
      fail_msg("device '%s' matched", bad[i]);
  }
}

/* "cpu"/"gpu" choose by device type; a miss lists names and types. */
static void test_device_type(void **state) {
  (void)state;
  cl_platform_id p;
  cl_device_id d;
  assert_int_equal(pick(NULL, "gpu", &p, &d), HC_OK);
  assert_ptr_equal(d, dev(13));
  assert_int_equal(pick(NULL, "CPU", &p, &d), HC_OK);
  assert_ptr_equal(d, dev(0));
  gpu_at = -1;
  assert_int_equal(pick(NULL, "gpu", &p, &d), HC_E_NOMATCH);
  assert_non_null(strstr(hc_last_error(), "no OpenCL device matches 'gpu'"));
  assert_non_null(strstr(hc_last_error(), "0: dev-a (cpu)"));
  gpu_at = 13;
  setenv("HC_CL_DEVICE", "nosuch", 1);
  assert_int_equal(pick(NULL, NULL, &p, &d), HC_E_NOMATCH);
  assert_non_null(strstr(hc_last_error(), "$HC_CL_DEVICE"));
  assert_non_null(strstr(hc_last_error(), "13: dev-n (gpu)"));
}

/* No platform at all, or a platform without devices, is HC_E_NODEV (the
 * C path may stand in), with the OpenCL error code. */
static void test_nothing_there(void **state) {
  (void)state;
  cl_platform_id p;
  cl_device_id d;
  nplat = 0;
  assert_int_equal(pick(NULL, NULL, &p, &d), HC_E_NODEV);
  assert_non_null(strstr(hc_last_error(), "no OpenCL platform found"));
  assert_int_equal(pick("nosuch", "nosuch", &p, &d), HC_E_NODEV);
  nplat = 20;
  ndev = 0;
  assert_int_equal(pick(NULL, NULL, &p, &d), HC_E_NODEV);
  assert_non_null(strstr(hc_last_error(), "has no devices"));
  assert_non_null(strstr(hc_last_error(), "CL_DEVICE_NOT_FOUND (-1)"));
  ndev = 20;
}

/* The whole build log reaches stderr; the status message stays short and
 * points there. */
static void test_build_log(void **state) {
  (void)state;
  tu_capture cap;
  tu_capture_start(&cap);
  fail_build = 1;
  hc_cl *cl = NULL;
  hc_status s = hc_cl_new(&cl, NULL);
  fail_build = 0;
  char *text = tu_capture_end(&cap);
  size_t n = strlen(text);
  if (s == HC_E_NODEV) {
    free(text);
    skip(); /* no OpenCL platform here */
  }
  assert_int_equal(s, HC_E_BUILD);
  assert_null(cl);
  assert_true(n > LOG_LEN);
  assert_non_null(strstr(text, "START-OF-LOG"));
  assert_non_null(strstr(text, "END-OF-LOG"));
  free(text);
  assert_true(strlen(hc_last_error()) < 200);
  assert_non_null(strstr(hc_last_error(), "above"));
}

extern const char hc_kernel_source[];

/* Each kernels/ file is embedded after `#line 1 "kernels/NAME"`, line for
 * line (its includes of the others as empty lines), so that build errors
 * name the file and line. Needs the source tree (run from its root). */
static void test_kernel_lines(void **state) {
  (void)state;
  glob_t g;
  if (glob("kernels/*.[ch]*", 0, NULL, &g) != 0)
    skip();
  for (size_t i = 0; i < g.gl_pathc; i++) {
    FILE *f = fopen(g.gl_pathv[i], "r");
    assert_non_null(f);
    char mark[300], line[4096];
    snprintf(mark, sizeof mark, "#line 1 \"%s\"\n", g.gl_pathv[i]);
    const char *at = strstr(hc_kernel_source, mark);
    if (!at)
      fail_msg("no %s", mark);
    at += strlen(mark);
    for (int n = 1; fgets(line, sizeof line, f); n++) {
      const char *want = strncmp(line, "#include \"", 10) ? line : "\n";
      if (strncmp(at, want, strlen(want)))
        fail_msg("%s:%d differs in the embedded source", g.gl_pathv[i], n);
      at += strlen(want);
    }
    fclose(f);
  }
  globfree(&g);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test_setup_teardown(test_past_sixteen, setup_fake,
                                      teardown_fake),
      cmocka_unit_test_setup_teardown(test_default_and_empty, setup_fake,
                                      teardown_fake),
      cmocka_unit_test_setup_teardown(test_strict_index, setup_fake,
                                      teardown_fake),
      cmocka_unit_test_setup_teardown(test_device_type, setup_fake,
                                      teardown_fake),
      cmocka_unit_test_setup_teardown(test_nothing_there, setup_fake,
                                      teardown_fake),
      cmocka_unit_test(test_build_log),
      cmocka_unit_test(test_kernel_lines),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
