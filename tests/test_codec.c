/* Silhouette coder and CRC-32C: hand-worked symbol streams both ways,
 * round trips on generated masks (empty, full, checkerboard, single pixel,
 * thin lines, blobs with holes, noise, 1x1, the largest sides, 3 levels),
 * the size on studio-like 1024x768 silhouettes, and every way a corrupt
 * payload is refused. */
#include "testutil.h"

#include <math.h>
#include <string.h>
#include <zstd.h>

#include "../src/codec/crc32c.h"
#include "../src/codec/silhouette.h"

enum {
  V0 = HC_SIL_SYM_V0,
  PASS = HC_SIL_SYM_PASS,
  H = HC_SIL_SYM_H,
  EOL = HC_SIL_SYM_EOL
};

/* ---- mask generators ---------------------------------------------------- */

static hc_image tc_mask(int w, int h) {
  hc_image m;
  assert_int_equal(hc_image_new(&m, w, h, 1), HC_OK);
  return m;
}

/* Pixels whose centre lies inside the ellipse get v. */
static void tc_ellipse(hc_image *m, double cx, double cy, double rx, double ry,
                       uint8_t v) {
  int y0 = (int)fmax(0, floor(cy - ry)), y1 = (int)fmin(m->height, cy + ry + 1);
  int x0 = (int)fmax(0, floor(cx - rx)), x1 = (int)fmin(m->width, cx + rx + 1);
  for (int y = y0; y < y1; y++)
    for (int x = x0; x < x1; x++) {
      double dx = (x + 0.5 - cx) / rx, dy = (y + 0.5 - cy) / ry;
      if (dx * dx + dy * dy <= 1.0)
        *hc_image_px(m, x, y) = v;
    }
}

/* A limb: pixels within r of the segment (x0,y0)-(x1,y1). */
static void tc_capsule(hc_image *m, double x0, double y0, double x1, double y1,
                       double r, uint8_t v) {
  double vx = x1 - x0, vy = y1 - y0, l2 = vx * vx + vy * vy;
  int ya = (int)fmax(0, floor(fmin(y0, y1) - r));
  int yb = (int)fmin(m->height, fmax(y0, y1) + r + 1);
  int xa = (int)fmax(0, floor(fmin(x0, x1) - r));
  int xb = (int)fmin(m->width, fmax(x0, x1) + r + 1);
  for (int y = ya; y < yb; y++)
    for (int x = xa; x < xb; x++) {
      double px = x + 0.5 - x0, py = y + 0.5 - y0;
      double t = l2 > 0 ? fmax(0, fmin(1, (px * vx + py * vy) / l2)) : 0;
      double dx = px - t * vx, dy = py - t * vy;
      if (dx * dx + dy * dy <= r * r)
        *hc_image_px(m, x, y) = v;
    }
}

static double tc_unit(uint32_t *s) { return (tu_rand(s) % 10001) / 10000.0; }

/* A standing actor as the studio cameras see one: head, torso, arms and
 * legs at random angles; the left hand rests on the hip, so the arm and
 * the body enclose a hole. With shadow, an elliptic cast shadow on the
 * floor around the feet (shadow label 50, under the feet). */
static void tc_person(hc_image *m, uint32_t *seed, int shadow) {
  double s = m->height / 768.0, cx = m->width * (0.35 + 0.3 * tc_unit(seed));
  double top = m->height * (0.08 + 0.05 * tc_unit(seed));
  if (shadow)
    tc_ellipse(m, cx + 60 * s, top + 640 * s, 170 * s, 35 * s, HC_SHADOW);
  tc_ellipse(m, cx, top + 45 * s, 34 * s, 42 * s, HC_FG);            /* head */
  tc_capsule(m, cx, top + 80 * s, cx, top + 110 * s, 14 * s, HC_FG); /* neck */
  tc_ellipse(m, cx, top + 210 * s, 75 * s, 115 * s, HC_FG);          /* torso */
  double sh = top + 125 * s, hip = top + 320 * s;
  /* Left arm: elbow out, hand on the hip (the hole). */
  tc_capsule(m, cx - 62 * s, sh, cx - 125 * s, sh + 110 * s, 17 * s, HC_FG);
  tc_capsule(m, cx - 125 * s, sh + 110 * s, cx - 60 * s, hip - 20 * s, 15 * s,
             HC_FG);
  /* Right arm at a random angle. */
  double a = 0.3 + 1.8 * tc_unit(seed);
  double ex = cx + 62 * s + 110 * s * sin(a), ey = sh + 110 * s * cos(a);
  tc_capsule(m, cx + 62 * s, sh, ex, ey, 17 * s, HC_FG);
  double b = a - 0.5 + tc_unit(seed);
  tc_capsule(m, ex, ey, ex + 100 * s * sin(b), ey + 100 * s * cos(b), 14 * s,
             HC_FG);
  /* Legs apart, knees slightly bent. */
  for (int k = -1; k <= 1; k += 2) {
    double kx = cx + k * (40 + 30 * tc_unit(seed)) * s, ky = hip + 150 * s;
    tc_capsule(m, cx + k * 35 * s, hip - 30 * s, kx, ky, 30 * s, HC_FG);
    tc_capsule(m, kx, ky, kx + k * 20 * s, hip + 300 * s, 24 * s, HC_FG);
  }
}

/* ---- round trips --------------------------------------------------------- */

/* Pixels where decoded d differs from mask m as coded with levels lv
 * (binary keeps 255 only, shadow keeps 50 and 255; the rest reads 0). */
static long tc_diff(const hc_image *d, const hc_image *m, hc_sil_levels lv) {
  long n = 0;
  for (int y = 0; y < m->height; y++)
    for (int x = 0; x < m->width; x++) {
      uint8_t v = *hc_image_px(m, x, y);
      int keep = v == HC_FG || (lv == HC_SIL_SHADOW && v == HC_SHADOW);
      n += *hc_image_px(d, x, y) != (keep ? v : HC_BG);
    }
  return n;
}

/* Encodes, decodes into a fresh and into a reused image, checks both equal
 * the input; returns the payload size. */
static size_t tc_roundtrip(hc_sil_coder *c, const hc_image *m,
                           hc_sil_levels lv) {
  size_t cap = hc_silhouette_bound(m->width, m->height, lv), len = 0;
  assert_true(cap > 0);
  uint8_t *buf = malloc(cap);
  assert_non_null(buf);
  assert_int_equal(hc_silhouette_encode(c, m, lv, buf, cap, &len), HC_OK);
  hc_image d = {0};
  hc_codec_reject why = HC_REJ_COUNT;
  assert_int_equal(
      hc_silhouette_decode(c, buf, len, m->width, m->height, lv, &d, &why),
      HC_OK);
  assert_int_equal(why, HC_REJ_NONE);
  assert_int_equal(tc_diff(&d, m, lv), 0);
  memset(d.data, 7, (size_t)d.width * (size_t)d.height);
  assert_int_equal(
      hc_silhouette_decode(c, buf, len, m->width, m->height, lv, &d, &why),
      HC_OK);
  assert_int_equal(tc_diff(&d, m, lv), 0);
  hc_image_release(&d);
  free(buf);
  return len;
}

static hc_sil_coder *tc_coder(void) {
  hc_sil_coder *c = NULL;
  assert_int_equal(hc_sil_coder_new(&c, HC_SIL_DEFAULT_LEVEL), HC_OK);
  return c;
}

static void test_roundtrip_simple(void **state) {
  (void)state;
  hc_sil_coder *c = tc_coder();
  const int sizes[][2] = {{1, 1}, {37, 23}, {64, 8}, {1, 19}, {23, 1}};
  for (size_t k = 0; k < sizeof sizes / sizeof sizes[0]; k++) {
    int w = sizes[k][0], h = sizes[k][1];
    hc_image m = tc_mask(w, h);
    tc_roundtrip(c, &m, HC_SIL_BINARY); /* empty */
    memset(m.data, HC_FG, (size_t)w * h);
    tc_roundtrip(c, &m, HC_SIL_BINARY); /* full */
    memset(m.data, HC_BG, (size_t)w * h);
    for (int y = 0; y < h; y++)
      for (int x = 0; x < w; x++)
        *hc_image_px(&m, x, y) = (x + y) & 1 ? HC_FG : HC_BG;
    tc_roundtrip(c, &m, HC_SIL_BINARY); /* checkerboard */
    const int px[][2] = {
        {0, 0}, {w - 1, 0}, {0, h - 1}, {w - 1, h - 1}, {w / 2, h / 2}};
    for (int i = 0; i < 5; i++) { /* single pixels, corners and centre */
      memset(m.data, HC_BG, (size_t)w * h);
      *hc_image_px(&m, px[i][0], px[i][1]) = HC_FG;
      tc_roundtrip(c, &m, HC_SIL_BINARY);
    }
    hc_image_release(&m);
  }
  hc_sil_coder_free(c);
}

static void test_roundtrip_lines_blobs(void **state) {
  (void)state;
  hc_sil_coder *c = tc_coder();
  hc_image m = tc_mask(211, 157);
  for (int x = 0; x < m.width; x++) /* 1-pixel horizontal line */
    *hc_image_px(&m, x, 40) = HC_FG;
  for (int y = 0; y < m.height; y++) { /* vertical, diagonals */
    *hc_image_px(&m, 100, y) = HC_FG;
    *hc_image_px(&m, y, y) = HC_FG;
    *hc_image_px(&m, m.width - 1 - y, y) = HC_FG;
    *hc_image_px(&m, (y * 7) % m.width, y) = HC_FG; /* steep jumps */
  }
  tc_roundtrip(c, &m, HC_SIL_BINARY);
  memset(m.data, HC_BG, (size_t)m.width * m.height);
  tc_ellipse(&m, 105, 78, 90, 60, HC_FG); /* blob with two holes */
  tc_ellipse(&m, 80, 70, 20, 25, HC_BG);
  tc_ellipse(&m, 140, 90, 10, 8, HC_BG);
  tc_ellipse(&m, 140, 90, 4, 3, HC_FG); /* an island in a hole */
  tc_capsule(&m, 0, 150, 210, 120, 3.5, HC_FG);
  tc_roundtrip(c, &m, HC_SIL_BINARY);
  hc_image_release(&m);
  hc_sil_coder_free(c);
}

/* Noise: thousands of explicit boundaries per row and more than one zstd
 * chunk of symbols (the streaming paths on both sides). */
static void test_roundtrip_noise(void **state) {
  (void)state;
  hc_sil_coder *c = tc_coder();
  uint32_t seed = 4242;
  hc_image m = tc_mask(509, 301);
  for (int y = 0; y < m.height; y++)
    for (int x = 0; x < m.width; x++)
      *hc_image_px(&m, x, y) = tu_rand(&seed) & 1 ? HC_FG : HC_BG;
  size_t len = tc_roundtrip(c, &m, HC_SIL_BINARY);
  /* Random bits do not compress: about w * h / 8 = 19 KB at least. */
  assert_true(len > 509 * 301 / 8 * 9 / 10);
  hc_image_release(&m);
  hc_sil_coder_free(c);
}

/* Largest sides: 16384 wide (positions need 3-byte varints, row lists
 * at their longest) and 16384 high, 64 on the other side. 16384 x 16384
 * would take 2 x 256 MiB per case; the coder's state depends only on the
 * width and the height only adds rows, so the two strips cover both
 * bounds. 4096 x 4096 (16 MiB) checks a large 2-D mask. */
static void test_roundtrip_max(void **state) {
  (void)state;
  hc_sil_coder *c = tc_coder();
  uint32_t seed = 99;
  hc_image m = tc_mask(HC_IMAGE_MAX_SIDE, 64);
  tc_capsule(&m, 3, 10, 16380, 50, 9, HC_FG);
  tc_ellipse(&m, 16300, 32, 200, 40, HC_FG);
  for (int x = 0; x < m.width; x += 997)
    *hc_image_px(&m, x, 63) = HC_FG;
  *hc_image_px(&m, HC_IMAGE_MAX_SIDE - 1, 0) = HC_FG;
  tc_roundtrip(c, &m, HC_SIL_BINARY);
  hc_image_release(&m);
  m = tc_mask(64, HC_IMAGE_MAX_SIDE);
  tc_capsule(&m, 0, 0, 63, 16383, 5, HC_FG);
  tc_roundtrip(c, &m, HC_SIL_BINARY);
  hc_image_release(&m);
  m = tc_mask(4096, 4096);
  tc_person(&m, &seed, 1);
  tc_roundtrip(c, &m, HC_SIL_BINARY);
  tc_roundtrip(c, &m, HC_SIL_SHADOW);
  hc_image_release(&m);
  hc_sil_coder_free(c);
}

static void test_roundtrip_shadow(void **state) {
  (void)state;
  hc_sil_coder *c = tc_coder();
  uint32_t seed = 7;
  hc_image m = tc_mask(320, 240);
  tc_person(&m, &seed, 1);
  tc_roundtrip(c, &m, HC_SIL_SHADOW);
  /* Noise of all three labels, with runs of each touching the others. */
  for (int y = 0; y < m.height; y++)
    for (int x = 0; x < m.width; x++) {
      uint32_t r = tu_rand(&seed) % 3;
      *hc_image_px(&m, x, y) = r == 0 ? HC_BG : r == 1 ? HC_SHADOW : HC_FG;
    }
  tc_roundtrip(c, &m, HC_SIL_SHADOW);
  hc_image_release(&m);
  m = tc_mask(1, 1);
  *m.data = HC_SHADOW;
  tc_roundtrip(c, &m, HC_SIL_SHADOW);
  hc_image_release(&m);
  hc_sil_coder_free(c);
}

/* Binary coding keeps 255 and maps everything else to background: a
 * shadow label reads as background (DESIGN.md "Formats"). */
static void test_binary_drops_other_labels(void **state) {
  (void)state;
  hc_image m = tc_mask(5, 1);
  const uint8_t in[5] = {255, 50, 128, 254, 255};
  memcpy(m.data, in, 5);
  uint8_t buf[256];
  size_t len;
  assert_int_equal(
      hc_silhouette_encode(NULL, &m, HC_SIL_BINARY, buf, sizeof buf, &len),
      HC_OK);
  hc_image d = {0};
  assert_int_equal(
      hc_silhouette_decode(NULL, buf, len, 5, 1, HC_SIL_BINARY, &d, NULL),
      HC_OK);
  const uint8_t want[5] = {255, 0, 0, 0, 255};
  assert_memory_equal(d.data, want, 5);
  hc_image_release(&d);
  hc_image_release(&m);
}

/* ---- hand-worked symbol streams ------------------------------------------ */

static size_t tc_symbols(const uint8_t *payload, size_t len, uint8_t *out,
                         size_t cap) {
  size_t n = ZSTD_decompress(out, cap, payload, len);
  assert_false(ZSTD_isError(n));
  return n;
}

static void tc_set_row(hc_image *m, int y, const char *s) {
  for (int x = 0; x < m->width; x++)
    *hc_image_px(m, x, y) = s[x] == '#' ? HC_FG : s[x] == 's' ? HC_SHADOW : 0;
}

static void test_encode_by_hand(void **state) {
  (void)state;
  hc_image m = tc_mask(6, 3);
  tc_set_row(&m, 0, ".##...");
  tc_set_row(&m, 1, ".###..");
  tc_set_row(&m, 2, "#....#");
  /* Row 0, boundaries [1,3], nothing above: H a=1 (c=1), H a=3-(1+1)=1.
   * Row 1, [1,4] against [1,3]: 1-1=0 -> V(0); 4-3=+1 -> V(+1).
   * Row 2, [0,1,5,6] against [1,4]: 0-1 -> V(-1); 1-4 -> V(-3), j=2=m;
   * 5: H a=5-(1+1)=3, j=1 -> r[1]=4 <= 5 -> j=3; 6: H a=6-6=0. */
  const uint8_t want[] = {H,      1,      H, 1, EOL, V0, V0 + 1, EOL,
                          V0 - 1, V0 - 3, H, 3, H,   0,  EOL};
  uint8_t buf[256], sym[256];
  size_t len;
  assert_int_equal(
      hc_silhouette_encode(NULL, &m, HC_SIL_BINARY, buf, sizeof buf, &len),
      HC_OK);
  size_t n = tc_symbols(buf, len, sym, sizeof sym);
  assert_int_equal(n, sizeof want);
  assert_memory_equal(sym, want, sizeof want);
  hc_image_release(&m);

  /* A vanishing run: row 0 "##..##.." = [0,2,4,6]: H 0, H 2-1=1,
   * H 4-3=1, H 6-5=1. Row 1 "....##.." = [4,6]: r[1]=2 < 4 -> PASS,
   * then V(0) V(0). Shadow plane empty: EOL per row. */
  m = tc_mask(8, 2);
  tc_set_row(&m, 0, "##..##..");
  tc_set_row(&m, 1, "....##..");
  const uint8_t want2[] = {H,   0,   H,    1,  H,  1,   H,  1,
                           EOL, EOL, PASS, V0, V0, EOL, EOL};
  assert_int_equal(
      hc_silhouette_encode(NULL, &m, HC_SIL_SHADOW, buf, sizeof buf, &len),
      HC_OK);
  n = tc_symbols(buf, len, sym, sizeof sym);
  assert_int_equal(n, sizeof want2);
  assert_memory_equal(sym, want2, sizeof want2);
  hc_image_release(&m);
}

/* Compresses a hand-made symbol stream into a payload. */
static size_t tc_payload(const uint8_t *sym, size_t n, uint8_t *out,
                         size_t cap) {
  size_t len = ZSTD_compress(out, cap, sym, n, 3);
  assert_false(ZSTD_isError(len));
  return len;
}

static void test_decode_by_hand(void **state) {
  (void)state;
  /* 7x2 with shadow. Row 0 foreground: H 2 -> c=2, H a=1 -> c=2+1+1=4:
   * run [2,4). Shadow: H 4 -> 4, H 1 -> 6: [4,6), touching, no overlap.
   * Row 1 foreground: V(-2) -> 0, V(+3) -> 7 = width (run to the end).
   * Shadow: PASS (pair [4,6) gone). */
  const uint8_t sym[] = {H, 2,   H,      1,      EOL, H,    4,  H,
                         1, EOL, V0 - 2, V0 + 3, EOL, PASS, EOL};
  uint8_t buf[256];
  size_t len = tc_payload(sym, sizeof sym, buf, sizeof buf);
  hc_image d = {0};
  assert_int_equal(
      hc_silhouette_decode(NULL, buf, len, 7, 2, HC_SIL_SHADOW, &d, NULL),
      HC_OK);
  const uint8_t want[14] = {0,   0,   255, 255, 50,  50,  0,
                            255, 255, 255, 255, 255, 255, 255};
  assert_memory_equal(d.data, want, sizeof want);
  hc_image_release(&d);
}

/* ---- corrupt payloads ---------------------------------------------------- */

/* Decodes and expects reason r, its status, a message naming it, and an
 * untouched (still empty) output image; r = HC_REJ_NONE: success. */
static void tc_expect_reject(const uint8_t *buf, size_t len, int w, int h,
                             hc_sil_levels lv, hc_codec_reject r) {
  hc_image d = {0};
  hc_codec_reject why = HC_REJ_NONE;
  hc_status s = hc_silhouette_decode(NULL, buf, len, w, h, lv, &d, &why);
  if (r == HC_REJ_NONE) { /* the control case */
    assert_int_equal(s, HC_OK);
    assert_int_equal(why, HC_REJ_NONE);
    hc_image_release(&d);
    return;
  }
  if (why != r)
    fail_msg("expected '%s', got '%s' (%s)", hc_codec_reject_name(r),
             hc_codec_reject_name(why), hc_last_error());
  assert_int_equal(s, hc_codec_reject_status(r));
  assert_non_null(strstr(hc_last_error(), hc_codec_reject_name(r)));
  assert_null(d.data);
}

static void tc_reject_symbols(const uint8_t *sym, size_t n, int w, int h,
                              hc_sil_levels lv, hc_codec_reject r) {
  uint8_t buf[4096];
  tc_expect_reject(buf, tc_payload(sym, n, buf, sizeof buf), w, h, lv, r);
}

static void test_reject_stream(void **state) {
  (void)state;
  /* 4x2 binary unless said otherwise. */
  const uint8_t ok[] = {H, 1, H, 0, EOL, V0, V0, EOL}; /* [1,2) twice */
  tc_reject_symbols(ok, sizeof ok, 4, 2, HC_SIL_BINARY, HC_REJ_NONE);
  const uint8_t sym[] = {H, 1, H, 0, EOL, 200, EOL};
  tc_reject_symbols(sym, sizeof sym, 4, 2, HC_SIL_BINARY, HC_REJ_SYMBOL);
  const uint8_t var[] = {H, 0x80, 0x80, 0x80, 0x01, EOL, EOL};
  tc_reject_symbols(var, sizeof var, 4, 2, HC_SIL_BINARY, HC_REJ_VARINT);
  const uint8_t ref0[] = {V0, V0, EOL, EOL}; /* nothing above row 0 */
  tc_reject_symbols(ref0, sizeof ref0, 4, 2, HC_SIL_BINARY, HC_REJ_REFERENCE);
  const uint8_t pass2[] = {H, 1, H, 0, EOL, PASS, PASS, EOL};
  tc_reject_symbols(pass2, sizeof pass2, 4, 2, HC_SIL_BINARY, HC_REJ_REFERENCE);
  /* Row 1 against [1,2]: V(+1) -> 2, V(-1) -> 1: not after 2. */
  const uint8_t order[] = {H, 1, H, 0, EOL, V0 + 1, V0 - 1, EOL};
  tc_reject_symbols(order, sizeof order, 4, 2, HC_SIL_BINARY, HC_REJ_RUN_ORDER);
  /* Decoded rows longer than width: a boundary at 5 > 4; a run starting
   * at 4 = width (empty); V(-2) from 1 -> -1, left of the row. */
  const uint8_t wide[] = {H, 1, H, 3, EOL, EOL};
  tc_reject_symbols(wide, sizeof wide, 4, 2, HC_SIL_BINARY, HC_REJ_RUN_BOUNDS);
  const uint8_t at_end[] = {H, 4, EOL, EOL};
  tc_reject_symbols(at_end, sizeof at_end, 4, 2, HC_SIL_BINARY,
                    HC_REJ_RUN_BOUNDS);
  const uint8_t left[] = {H, 1, H, 0, EOL, V0 - 2, V0, EOL};
  tc_reject_symbols(left, sizeof left, 4, 2, HC_SIL_BINARY, HC_REJ_RUN_BOUNDS);
  const uint8_t open[] = {H, 1, EOL, EOL};
  tc_reject_symbols(open, sizeof open, 4, 2, HC_SIL_BINARY, HC_REJ_RUN_OPEN);
  /* Decoded length: one row short, one row long, cut inside a row. */
  tc_reject_symbols(ok, sizeof ok, 4, 3, HC_SIL_BINARY, HC_REJ_SHORT);
  tc_reject_symbols(ok, sizeof ok, 4, 1, HC_SIL_BINARY, HC_REJ_LONG);
  tc_reject_symbols(ok, 3, 4, 2, HC_SIL_BINARY, HC_REJ_SHORT);
  /* Shadow plane: foreground [1,3), shadow [2,4). */
  const uint8_t lap[] = {H, 1, H, 1, EOL, H, 2, H, 1, EOL};
  tc_reject_symbols(lap, sizeof lap, 4, 1, HC_SIL_SHADOW, HC_REJ_OVERLAP);
  /* The same stream read as binary is one row too many. */
  tc_reject_symbols(lap, sizeof lap, 4, 1, HC_SIL_BINARY, HC_REJ_LONG);
}

static void test_reject_container(void **state) {
  (void)state;
  hc_image m = tc_mask(40, 30);
  tc_ellipse(&m, 20, 15, 12, 9, HC_FG);
  uint8_t buf[512], bad[600];
  size_t len;
  assert_int_equal(
      hc_silhouette_encode(NULL, &m, HC_SIL_BINARY, buf, sizeof buf, &len),
      HC_OK);
  tc_expect_reject(buf, len, 40, 30, HC_SIL_BINARY, HC_REJ_NONE);
  /* Wrong sizes from the caller (header): out of range, rows off. */
  tc_expect_reject(buf, len, 0, 30, HC_SIL_BINARY, HC_REJ_DIMENSIONS);
  tc_expect_reject(buf, len, 40, HC_IMAGE_MAX_SIDE + 1, HC_SIL_BINARY,
                   HC_REJ_DIMENSIONS);
  tc_expect_reject(buf, len, 40, 31, HC_SIL_BINARY, HC_REJ_SHORT);
  tc_expect_reject(buf, len, 40, 29, HC_SIL_BINARY, HC_REJ_LONG);
  tc_expect_reject(buf, len, 31, 30, HC_SIL_BINARY, HC_REJ_RUN_BOUNDS);
  /* Not zstd at all, empty, truncated at every length, trailing byte. */
  memcpy(bad, buf, len);
  bad[0] ^= 0xFF;
  tc_expect_reject(bad, len, 40, 30, HC_SIL_BINARY, HC_REJ_ZSTD);
  tc_expect_reject(buf, 0, 40, 30, HC_SIL_BINARY, HC_REJ_ZSTD);
  for (size_t cut = 1; cut < len; cut++)
    tc_expect_reject(buf, len - cut, 40, 30, HC_SIL_BINARY, HC_REJ_ZSTD);
  memcpy(bad, buf, len);
  bad[len] = 0;
  tc_expect_reject(bad, len + 1, 40, 30, HC_SIL_BINARY, HC_REJ_TRAILING);
  memcpy(bad + len, buf, len); /* a second frame */
  tc_expect_reject(bad, 2 * len, 40, 30, HC_SIL_BINARY, HC_REJ_TRAILING);
  /* A frame that declares more symbol bytes than a 1x1 mask can need is
   * refused from its header, before anything is decoded. */
  uint8_t many[4096];
  memset(many, EOL, sizeof many);
  tc_reject_symbols(many, sizeof many, 1, 1, HC_SIL_BINARY, HC_REJ_LONG);
  hc_image_release(&m);
}

static void test_bad_arguments(void **state) {
  (void)state;
  hc_sil_coder *c = NULL;
  assert_int_equal(hc_sil_coder_new(&c, ZSTD_maxCLevel() + 1), HC_E_INVAL);
  assert_null(c);
  hc_image rgb, m = tc_mask(8, 8);
  assert_int_equal(hc_image_new(&rgb, 8, 8, 3), HC_OK);
  uint8_t buf[256];
  size_t len;
  assert_int_equal(
      hc_silhouette_encode(NULL, &rgb, HC_SIL_BINARY, buf, sizeof buf, &len),
      HC_E_INVAL);
  assert_int_equal(
      hc_silhouette_encode(NULL, &m, (hc_sil_levels)3, buf, sizeof buf, &len),
      HC_E_INVAL);
  assert_int_equal(hc_silhouette_encode(NULL, &m, HC_SIL_BINARY, NULL, 0, &len),
                   HC_E_INVAL);
  /* A noise mask cannot fit in 16 bytes. */
  uint32_t seed = 5;
  for (int i = 0; i < 64; i++)
    m.data[i] = tu_rand(&seed) & 1 ? HC_FG : HC_BG;
  assert_int_equal(hc_silhouette_encode(NULL, &m, HC_SIL_BINARY, buf, 16, &len),
                   HC_E_SIZE);
  assert_int_equal(
      hc_silhouette_encode(NULL, &m, HC_SIL_BINARY, buf, sizeof buf, &len),
      HC_OK);
  /* Output image of another size. */
  hc_image other = tc_mask(8, 7);
  assert_int_equal(
      hc_silhouette_decode(NULL, buf, len, 8, 8, HC_SIL_BINARY, &other, NULL),
      HC_E_SIZE);
  assert_int_equal(hc_silhouette_bound(0, 8, HC_SIL_BINARY), 0);
  assert_int_equal(hc_silhouette_bound(8, 8, (hc_sil_levels)0), 0);
  hc_image_release(&other);
  hc_image_release(&rgb);
  hc_image_release(&m);
}

/* ---- size on studio-like silhouettes ------------------------------------- */

static size_t tc_packed_zstd(const hc_image *m) {
  size_t pw = ((size_t)m->width + 7) / 8, n = pw * (size_t)m->height;
  uint8_t *bits = calloc(n, 1), *out = malloc(ZSTD_compressBound(n));
  assert_true(bits && out);
  for (int y = 0; y < m->height; y++)
    for (int x = 0; x < m->width; x++)
      if (*hc_image_px(m, x, y) == HC_FG)
        bits[(size_t)y * pw + (size_t)x / 8] |= (uint8_t)(1u << (x & 7));
  size_t len = ZSTD_compress(out, ZSTD_compressBound(n), bits, n, 3);
  assert_false(ZSTD_isError(len));
  free(bits);
  free(out);
  return len;
}

/* DESIGN.md measured 795 B for zstd-3 on packed bits of real 1024x768
 * masks and sets a goal of 1 KB. Every generated actor must fit in 1 KB
 * and beat zstd-3 on its own packed bits (the row predictor's reason to
 * exist); with shadow labels, 1.5 KB (a second, simpler plane). */
static void test_size_1024x768(void **state) {
  (void)state;
  hc_sil_coder *c = tc_coder();
  uint32_t seed = 2024;
  size_t total = 0;
  for (int k = 0; k < 8; k++) {
    hc_image m = tc_mask(1024, 768);
    tc_person(&m, &seed, 1);
    size_t sh = tc_roundtrip(c, &m, HC_SIL_SHADOW);
    size_t bin = tc_roundtrip(c, &m, HC_SIL_BINARY);
    size_t packed = tc_packed_zstd(&m);
    print_message("actor %d: %zu B binary, %zu B with shadow, zstd on packed "
                  "bits %zu B\n",
                  k, bin, sh, packed);
    assert_true(bin <= 1024);
    assert_true(bin < packed);
    assert_true(sh <= 1536);
    total += bin;
    hc_image_release(&m);
  }
  print_message("mean %zu B\n", total / 8);
  hc_sil_coder_free(c);
}

/* ---- CRC-32C ------------------------------------------------------------- */

static void test_crc32c_vectors(void **state) {
  (void)state;
  /* The standard check value, and RFC 3720 (iSCSI) appendix B.4. */
  assert_int_equal(hc_crc32c(0, "123456789", 9), 0xE3069283u);
  assert_int_equal(hc_crc32c_sw(0, "123456789", 9), 0xE3069283u);
  assert_int_equal(hc_crc32c(0, "", 0), 0);
  uint8_t b[32];
  memset(b, 0, sizeof b);
  assert_int_equal(hc_crc32c(0, b, 32), 0x8A9136AAu);
  memset(b, 0xFF, sizeof b);
  assert_int_equal(hc_crc32c(0, b, 32), 0x62A8AB43u);
  for (int i = 0; i < 32; i++)
    b[i] = (uint8_t)i;
  assert_int_equal(hc_crc32c(0, b, 32), 0x46DD794Eu);
  for (int i = 0; i < 32; i++)
    b[i] = (uint8_t)(31 - i);
  assert_int_equal(hc_crc32c(0, b, 32), 0x113FDB5Cu);
  /* Chaining: "1234" then "56789". */
  assert_int_equal(hc_crc32c(hc_crc32c(0, "1234", 4), "56789", 5), 0xE3069283u);
}

/* Both paths agree at every length and alignment (tails, 8-byte blocks). */
static void test_crc32c_paths(void **state) {
  (void)state;
  uint8_t b[300];
  uint32_t seed = 31;
  for (size_t i = 0; i < sizeof b; i++)
    b[i] = (uint8_t)tu_rand(&seed);
  for (size_t off = 0; off < 8; off++)
    for (size_t n = 0; n + off <= sizeof b; n++) {
      uint32_t sw = hc_crc32c_sw(0, b + off, n);
      assert_int_equal(hc_crc32c(0, b + off, n), sw);
      size_t h = n / 3;
      assert_int_equal(
          hc_crc32c_sw(hc_crc32c(0, b + off, h), b + off + h, n - h), sw);
    }
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_crc32c_vectors),
      cmocka_unit_test(test_crc32c_paths),
      cmocka_unit_test(test_encode_by_hand),
      cmocka_unit_test(test_decode_by_hand),
      cmocka_unit_test(test_roundtrip_simple),
      cmocka_unit_test(test_roundtrip_lines_blobs),
      cmocka_unit_test(test_roundtrip_noise),
      cmocka_unit_test(test_roundtrip_shadow),
      cmocka_unit_test(test_roundtrip_max),
      cmocka_unit_test(test_binary_drops_other_labels),
      cmocka_unit_test(test_reject_stream),
      cmocka_unit_test(test_reject_container),
      cmocka_unit_test(test_bad_arguments),
      cmocka_unit_test(test_size_1024x768),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
