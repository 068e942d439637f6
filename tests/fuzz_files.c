/* libFuzzer target for the readers of files a user hands over: the
 * calibration converters, the PLY reader, config files, CURVE key files
 * and the take files a node or host records. The first input byte picks
 * the reader (byte % 11: 0-3 the calibration formats, 4 PLY, 5 config,
 * 6 keys, 7 take, 8 rig YAML, 9 the command lines' text parsers, 10
 * PNG/JPEG images); the rest becomes the file (or the text). Every reader must
 * refuse what it cannot use with an error, never crash, read out of bounds or
 * leak, and:
 *   - calib and PLY results that load are finite where the reader says so
 *     (sizes and counts in range, indices inside the vertex list);
 *   - a take that opens in append mode takes one more record, and reads
 *     back every usable record plus that one, the new one unchanged.
 * Build and run: `make fuzz-files` (clang; not part of the cmocka tests). */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "../src/geom/calib.h"
#include "../src/geom/rig_read.h"
#include "../src/core/pattern.h"
#include "../src/shim/opencv_shim.h"
#include "../src/eval/score.h"
#include "../src/hull/mesh.h"
#include "../src/net/conf.h"
#include "../src/net/take.h"
#include "../src/net/transport.h"

static char fz_path[64], fz_idx[80];

static void fz_check(int ok, const char *what) {
  if (!ok) {
    fprintf(stderr, "fuzz_files: %s\n", what);
    abort();
  }
}

static void fz_write(const char *path, const uint8_t *d, size_t n) {
  FILE *f = fopen(path, "wb");
  fz_check(f != NULL, "cannot create the scratch file");
  fz_check(fwrite(d, 1, n, f) == n && fclose(f) == 0, "cannot write it");
}

static void fz_calib(hc_calib_format fmt) {
  hc_rig_camera *cams = NULL;
  char *names = NULL;
  int n = -1;
  if (hc_calib_read(fmt, fz_path, &cams, &n, &names) == HC_OK) {
    fz_check(n >= 0 && (n == 0 || cams), "calib: count without cameras");
    for (int i = 0; i < n; i++) {
      hc_calib_set_size(fmt, &cams[i], 64, 48);
      fz_check(names[256 * i + 255] == 0, "calib: name not terminated");
    }
  }
  free(cams);
  free(names);
}

static void fz_rig(void) {
  hc_rig_camera *cams = NULL;
  int n = -1;
  if (hc_rig_load(fz_path, &cams, &n) == HC_OK) {
    fz_check(n == 0 || cams, "rig: a count without cameras");
    for (int i = 0; i < n; i++)
      fz_check(hc_rig_validate(&cams[i]) == HC_OK, "rig: loaded a bad camera");
  }
  free(cams);
}

/* Images through OpenCV's decoders and our checks around them (the
 * header size, a JPEG's end marker, grey masks). */
static void fz_image(void) {
  hc_image im;
  if (hc_imread(fz_path, &im, 4) == HC_OK) {
    fz_check(im.width > 0 && im.height > 0 && im.width <= HC_IMAGE_MAX_SIDE &&
                 im.height <= HC_IMAGE_MAX_SIDE && im.channels == 4,
             "image: bad size or channels");
    hc_image_release(&im);
  }
  if (hc_imread_mask(fz_path, &im) == HC_OK) {
    fz_check(im.channels == 1, "mask: not one channel");
    hc_image_release(&im);
  }
}

static void fz_ply(void) {
  hc_mesh m;
  if (hc_mesh_load_ply(&m, fz_path) == HC_OK) {
    fz_check(m.nv >= 0 && m.nf >= 0, "ply: negative counts");
    for (int i = 0; i < 3 * m.nf; i++)
      fz_check(m.f[i] >= 0 && m.f[i] < m.nv, "ply: index past the vertices");
    for (int i = 0; i < 3 * m.nv; i++)
      fz_check(isfinite(m.v[i]), "ply: a coordinate not finite");
  } else {
    fz_check(m.nv == 0 && m.v == NULL, "ply: refused but left vertices");
  }
  hc_mesh_release(&m);
}

static hc_status fz_setting(void *user, const char *key, const char *value) {
  (void)value;
  fz_check(key[0] != 0 && !strchr(key, '\n'), "conf: empty or multi-line key");
  (*(int *)user)++;
  return HC_OK;
}

static void fz_conf(void) {
  int n = 0;
  (void)hc_conf_read(fz_path, fz_setting, &n);
}

static void fz_keys(void) {
  char pub[41], sec[41];
  if (hc_curve_read_keys(fz_path, pub, sec) == HC_OK)
    fz_check(strlen(pub) == 40 && strlen(sec) == 40, "keys: not 40 chars");
  (void)hc_curve_read_keys(fz_path, pub, NULL);
}

/* The text parsers of the command lines, on d as a string: a pattern
 * that passes its check expands and matches back to the same number. */
static void fz_strings(const uint8_t *d, size_t n) {
  char s[300], buf[600], pred[HC_EVAL_PATTERN_MAX], gt[HC_EVAL_PATTERN_MAX];
  n = n < sizeof s - 1 ? n : sizeof s - 1;
  memcpy(s, d, n);
  s[n] = 0;
  static const int nums[] = {0, 7, 42, 123456, 999999999};
  if (hc_pattern_check(s) == HC_OK)
    for (int i = 0; i < 5; i++) {
      int m = -1;
      if (hc_pattern_format(s, nums[i], buf, sizeof buf) != HC_OK)
        continue;
      fz_check(hc_pattern_match(s, buf, &m) && m == nums[i],
               "pattern: an expansion does not match back");
    }
  (void)hc_map_parse(s, pred, gt);
  int a, b;
  if (hc_range_parse(s, &a, &b) == HC_OK)
    fz_check(0 <= a && a <= b && b <= HC_EVAL_FRAME_MAX,
             "range: out of bounds");
  if (hc_offset_parse(s, &a) == HC_OK)
    fz_check(a >= -HC_EVAL_FRAME_MAX && a <= HC_EVAL_FRAME_MAX,
             "offset: out of bounds");
}

/* Every usable record reads or is reported damaged; returns the count. */
static uint64_t fz_take_read_all(void) {
  hc_take *t = NULL;
  hc_take_info info;
  if (hc_take_open(&t, fz_path, HC_TAKE_READ, &info) != HC_OK)
    return UINT64_MAX;
  uint64_t n = hc_take_count(t);
  fz_check(n == info.records, "take: count differs from the open's");
  for (uint64_t i = 0; i < n; i++) {
    hc_take_record rec;
    if (hc_take_read(t, i, &rec) == HC_OK)
      fz_check(rec.hdr_len <= HC_TAKE_MAX_HEADER &&
                   rec.payload_len <= HC_TAKE_MAX_PAYLOAD,
               "take: a record larger than the format allows");
  }
  hc_take_close(t);
  return n;
}

/* d: 2 bytes of data-file length, the data file, then the index. */
static void fz_take(const uint8_t *d, size_t n) {
  if (n < 2)
    return;
  size_t k = (size_t)d[0] | (size_t)d[1] << 8;
  k = k < n - 2 ? k : n - 2;
  fz_write(fz_path, d + 2, k);
  fz_write(fz_idx, d + 2 + k, n - 2 - k);
  (void)fz_take_read_all();
  hc_take *t = NULL;
  hc_take_info info;
  if (hc_take_open(&t, fz_path, HC_TAKE_APPEND, &info) != HC_OK)
    return;
  uint64_t before = hc_take_count(t);
  static const uint8_t hdr[8] = {1, 2, 3, 4, 5, 6, 7, 8}, pay[3] = {9, 8, 7};
  hc_status s = hc_take_append(t, 42, hdr, sizeof hdr, pay, sizeof pay);
  hc_take_close(t);
  if (s != HC_OK)
    return;
  fz_check(fz_take_read_all() == before + 1, "take: appended record lost");
  fz_check(hc_take_open(&t, fz_path, HC_TAKE_READ, &info) == HC_OK,
           "take: reopen after append failed");
  hc_take_record rec;
  fz_check(hc_take_read(t, before, &rec) == HC_OK && rec.recv_ns == 42 &&
               rec.hdr_len == sizeof hdr && rec.payload_len == sizeof pay &&
               memcmp(rec.hdr, hdr, sizeof hdr) == 0 &&
               memcmp(rec.payload, pay, sizeof pay) == 0,
           "take: appended record changed");
  hc_take_close(t);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  if (!fz_path[0]) {
    snprintf(fz_path, sizeof fz_path, "/tmp/hc_fuzz_files_%d", (int)getpid());
    snprintf(fz_idx, sizeof fz_idx, "%s.idx", fz_path);
  }
  if (size < 1)
    return 0;
  int mode = data[0] % 11;
  unlink(fz_idx);
  if (mode != 7 && mode != 9) /* the take writes its two files */
    fz_write(fz_path, data + 1, size - 1);
  switch (mode) {
  case 0:
  case 1:
  case 2:
  case 3:
    fz_calib((hc_calib_format)mode);
    break;
  case 4:
    fz_ply();
    break;
  case 5:
    fz_conf();
    break;
  case 6:
    fz_keys();
    break;
  case 8:
    fz_rig();
    break;
  case 9:
    fz_strings(data + 1, size - 1);
    break;
  case 10:
    fz_image();
    break;
  default:
    fz_take(data + 1, size - 1);
  }
  unlink(fz_path);
  unlink(fz_idx);
  return 0;
}
