/* Shared helpers for the cmocka tests: a seeded generator, generated images,
 * an OpenCL runtime on the default (PoCL CPU) device, mask comparison, and
 * running the tools (build/bin) from a shell. */
#ifndef HC_TESTUTIL_H
#define HC_TESTUTIL_H

#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "../src/cl/runtime.h"
#include "../src/core/image.h"
#include "../src/seg/planes.h"

/* xorshift32: fixed seeds give the same images on every machine. */
static inline uint32_t tu_rand(uint32_t *s) {
  uint32_t x = *s;
  x ^= x << 13;
  x ^= x >> 17;
  x ^= x << 5;
  return *s = x;
}
/* Uniform in [lo, hi]. */
static inline int tu_randi(uint32_t *s, int lo, int hi) {
  return lo + (int)(tu_rand(s) % (uint32_t)(hi - lo + 1));
}

static inline uint8_t tu_clamp8(int v) {
  return (uint8_t)(v < 0 ? 0 : (v > 255 ? 255 : v));
}

/* Fills an RGBA/RGB image with colour c plus uniform noise of +-noise. */
static inline void tu_fill(hc_image *im, int r, int g, int b, int noise,
                           uint32_t *seed) {
  for (int y = 0; y < im->height; y++)
    for (int x = 0; x < im->width; x++) {
      uint8_t *p = hc_image_px(im, x, y);
      int n = noise;
      p[0] = tu_clamp8(r + (n ? tu_randi(seed, -n, n) : 0));
      p[1] = tu_clamp8(g + (n ? tu_randi(seed, -n, n) : 0));
      p[2] = tu_clamp8(b + (n ? tu_randi(seed, -n, n) : 0));
      if (im->channels == 4)
        p[3] = 255;
    }
}

/* Paints a filled axis-aligned rectangle [x0,x1) x [y0,y1). */
static inline void tu_rect(hc_image *im, int x0, int y0, int x1, int y1, int r,
                           int g, int b) {
  for (int y = y0; y < y1; y++)
    for (int x = x0; x < x1; x++) {
      uint8_t *p = hc_image_px(im, x, y);
      p[0] = (uint8_t)r;
      if (im->channels >= 3) {
        p[1] = (uint8_t)g;
        p[2] = (uint8_t)b;
      }
    }
}

/* Number of pixels where two 1-channel images differ. */
static inline long tu_mask_diff(const hc_image *a, const hc_image *b) {
  long n = 0;
  for (int y = 0; y < a->height; y++)
    for (int x = 0; x < a->width; x++)
      n += *hc_image_px(a, x, y) != *hc_image_px(b, x, y);
  return n;
}

/* Number of pixels of a mask equal to v. */
static inline long tu_count(const hc_image *m, uint8_t v) {
  long n = 0;
  for (int y = 0; y < m->height; y++)
    for (int x = 0; x < m->width; x++)
      n += *hc_image_px(m, x, y) == v;
  return n;
}

/* Writes text to path (a test's temporary file); fails the test if it
 * cannot. */
static inline void tu_write_text(const char *path, const char *text) {
  FILE *f = fopen(path, "w");
  assert_non_null(f);
  assert_true(fputs(text, f) >= 0);
  assert_int_equal(fclose(f), 0);
}

/* The tools' folder for tests that run them: $HC_BIN_DIR, else build/bin. */
static inline void tu_bin_dir(char *out, size_t len) {
  const char *b = getenv("HC_BIN_DIR");
  snprintf(out, len, "%s", b && *b ? b : "build/bin");
}

/* Absolute path of the tool NAME in tu_bin_dir's folder, into out; 0, or
 * -1 (with a SKIP line on stderr: the caller skips) when it is missing. */
static inline int tu_tool_path(char *out, size_t len, const char *name) {
  char bin[1024], exe[1100];
  tu_bin_dir(bin, sizeof bin);
  snprintf(exe, sizeof exe, "%s/%s", bin, name);
  char *abs = access(exe, X_OK) == 0 ? realpath(exe, NULL) : NULL;
  int fits = abs && snprintf(out, len, "%s", abs) < (int)len;
  free(abs);
  if (!fits) {
    fprintf(stderr, "SKIP: %s missing (set HC_BIN_DIR)\n", exe);
    return -1;
  }
  return 0;
}

/* Runs the printf-formatted command with sh -c (system()); its exit
 * status, 128 + the signal when it was killed (128 when it could not be
 * run), -1 (and nothing run) when the command does not fit 4 KiB. */
__attribute__((format(printf, 1, 2))) static inline int
tu_shell(const char *fmt, ...) {
  char cmd[4096];
  va_list ap;
  va_start(ap, fmt);
  int n = vsnprintf(cmd, sizeof cmd, fmt, ap);
  va_end(ap);
  if (n < 0 || n >= (int)sizeof cmd) {
    fprintf(stderr, "tu_shell: command too long: %.80s...\n", cmd);
    return -1;
  }
  int st = system(cmd);
  if (st != -1 && WIFEXITED(st))
    return WEXITSTATUS(st);
  return st != -1 && WIFSIGNALED(st) ? 128 + WTERMSIG(st) : 128;
}

/* 1 when dir/name (a file a test's command wrote; name alone when dir is
 * NULL) holds text in its first 64 KiB, else 0; fails the test when the
 * file cannot be read. */
static inline int tu_file_has(const char *dir, const char *name,
                              const char *text) {
  char path[4200];
  snprintf(path, sizeof path, "%s%s%s", dir ? dir : "", dir ? "/" : "", name);
  FILE *f = fopen(path, "r");
  if (!f) {
    fail_msg("cannot read %s", path);
    return 0; /* not reached: fail_msg leaves the test */
  }
  char *buf = malloc(65536);
  assert_non_null(buf);
  size_t n = fread(buf, 1, 65535, f);
  fclose(f);
  buf[n] = '\0';
  int has = strstr(buf, text) != NULL;
  free(buf);
  return has;
}

/* stderr of the calls between tu_capture_start and tu_capture_end, as
 * text (malloc'd: the caller frees it). */
typedef struct {
  int saved;
  FILE *f;
} tu_capture;

static inline void tu_capture_start(tu_capture *c) {
  fflush(stderr);
  c->f = tmpfile();
  assert_non_null(c->f);
  c->saved = dup(2);
  assert_true(c->saved >= 0 && dup2(fileno(c->f), 2) == 2);
}

static inline char *tu_capture_end(tu_capture *c) {
  fflush(stderr);
  assert_int_equal(dup2(c->saved, 2), 2);
  close(c->saved);
  long n = ftell(c->f);
  char *t = calloc(1, (size_t)n + 1);
  assert_non_null(t);
  rewind(c->f);
  assert_int_equal(fread(t, 1, (size_t)n, c->f), (size_t)n);
  fclose(c->f);
  return t;
}

/* How often needle occurs in hay (overlapping occurrences count). */
static inline int tu_count_of(const char *hay, const char *needle) {
  int n = 0;
  for (const char *p = hay; (p = strstr(p, needle)); p++)
    n++;
  return n;
}

/* rm -rf dir (a test's temporary tree); 0 when removed. */
static inline int tu_rm_rf(const char *dir) {
  char cmd[4200];
  snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
  return system(cmd) == 0 ? 0 : -1;
}

/* One OpenCL runtime per test program (building kernels is the slow part). */
static hc_cl *tu_cl_shared;
static inline hc_cl *tu_cl(void) {
  if (!tu_cl_shared) {
    hc_status s = hc_cl_new(&tu_cl_shared, NULL);
    if (s != HC_OK) {
      fprintf(stderr, "OpenCL unavailable: %s\n", hc_last_error());
      fail_msg("no OpenCL device: %s", hc_last_error());
    }
  }
  return tu_cl_shared;
}
static inline int tu_cl_teardown(void **state) {
  (void)state;
  hc_cl_release(tu_cl_shared);
  tu_cl_shared = NULL;
  return 0;
}

/* The block flags of p's host label (planes.h: one byte per block of
 * HC_PPW pixels of a row, at x / HC_PPW * height + y, 1 when the block
 * holds a 255) into flags, hc_planes_flag_bytes(p) bytes. With `extra` the
 * block right of each flagged one is flagged too: a superset, which the
 * stages that read the flags must take as well as the exact ones. */
static inline void tu_label_flags(const hc_planes *p, uint8_t *flags,
                                  int extra) {
  memset(flags, 0, hc_planes_flag_bytes(p));
  int blocks = p->pitch / HC_PPW;
  for (int y = 0; y < p->height; y++)
    for (int x = 0; x < p->width; x++)
      if (*hc_image_px(&p->label, x, y) == 255) {
        int b = x / HC_PPW;
        flags[(size_t)b * p->height + y] = 1;
        if (extra && b + 1 < blocks)
          flags[(size_t)(b + 1) * p->height + y] = 1;
      }
}

/* Those flags on the device, marked valid, as hc_bgsub_cl leaves them. */
static inline void tu_push_flags(hc_planes *p, int extra) {
  size_t n = hc_planes_flag_bytes(p);
  uint8_t *flags = malloc(n);
  assert_non_null(flags);
  tu_label_flags(p, flags, extra);
  assert_int_equal(hc_cl_write(p->cl, p->flags_d, 0, n, flags), HC_OK);
  p->flags_valid = 1;
  free(flags);
}

#endif
