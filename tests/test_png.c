/* The PNG writer: hand-worked scanlines and chunk CRCs, and round trips
 * through OpenCV's decoder (an independent reader). */
#define _GNU_SOURCE /* mkdtemp, mkfifo, truncate */
#include "testutil.h"

#include <libdeflate.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "../src/core/png.h"
#include "../src/shim/opencv_shim.h"

static uint32_t be32(const uint8_t *p) {
  return (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 |
         p[3];
}

/* CRC-32 bit by bit (polynomial 0xEDB88320), independent of the writer's. */
static uint32_t crc32_bitwise(const uint8_t *p, size_t n) {
  uint32_t c = 0xFFFFFFFFu;
  for (size_t i = 0; i < n; i++) {
    c ^= p[i];
    for (int k = 0; k < 8; k++)
      c = c & 1 ? c >> 1 ^ 0xEDB88320u : c >> 1;
  }
  return ~c;
}

/* Checks the chunk at p (its CRC too) and returns a pointer to its data. */
static const uint8_t *chunk(const uint8_t *p, const char *type, uint32_t *n) {
  *n = be32(p);
  assert_memory_equal(p + 4, type, 4);
  assert_int_equal(be32(p + 8 + *n), crc32_bitwise(p + 4, *n + 4));
  return p + 8;
}

/* A 2x2 grey image [[10, 20], [15, 5]]: Up filter, so the scanlines are
 * 2 10 20 (row 0 minus a zero row) and 2 5 241 (15-10, 5-20 mod 256). */
static void test_hand_worked_grey(void **state) {
  (void)state;
  hc_image im;
  assert_int_equal(hc_image_new(&im, 2, 2, 1), HC_OK);
  uint8_t px[4] = {10, 20, 15, 5};
  memcpy(hc_image_row(&im, 0), px, 2);
  memcpy(hc_image_row(&im, 1), px + 2, 2);
  uint8_t *b;
  size_t len;
  assert_int_equal(hc_png_encode(&im, 6, &b, &len), HC_OK);
  static const uint8_t sig[8] = {137, 80, 78, 71, 13, 10, 26, 10};
  assert_memory_equal(b, sig, 8);
  uint32_t n;
  const uint8_t *h = chunk(b + 8, "IHDR", &n);
  assert_int_equal(n, 13);
  assert_int_equal(be32(h), 2);
  assert_int_equal(be32(h + 4), 2);
  assert_int_equal(h[8], 8); /* bit depth */
  assert_int_equal(h[9], 0); /* grey */
  const uint8_t *d = chunk(b + 33, "IDAT", &n);
  uint8_t rows[6];
  size_t got = 0;
  struct libdeflate_decompressor *z = libdeflate_alloc_decompressor();
  assert_int_equal(libdeflate_zlib_decompress(z, d, n, rows, 6, &got), 0);
  libdeflate_free_decompressor(z);
  static const uint8_t want[6] = {2, 10, 20, 2, 5, 241};
  assert_int_equal(got, 6);
  assert_memory_equal(rows, want, 6);
  chunk(b + 33 + 12 + n, "IEND", &n);
  assert_int_equal(n, 0);
  assert_int_equal(len, 33 + 12 + be32(b + 33) + 12);
  free(b);
  /* Level 0: filter None, so the scanlines are the rows behind a 0 byte,
   * in one stored deflate block: the zlib header (2 bytes), the block
   * header (final, stored: 1), LEN 6 and NLEN ~6 (little-endian), the 6
   * bytes, Adler-32: IDAT data of 2 + 1 + 4 + 6 + 4 = 17 bytes. */
  assert_int_equal(hc_png_encode(&im, 0, &b, &len), HC_OK);
  d = chunk(b + 33, "IDAT", &n);
  assert_int_equal(n, 17);
  static const uint8_t stored[5] = {1, 6, 0, 0xf9, 0xff};
  assert_memory_equal(d + 2, stored, 5);
  static const uint8_t none[6] = {0, 10, 20, 0, 15, 5};
  assert_memory_equal(d + 7, none, 6);
  free(b);
  hc_image_release(&im);
}

/* Odd sizes, a padded stride and fixed-seed noise over a gradient: every
 * pixel comes back through OpenCV's reader, alpha dropped for RGBA. */
static void round_trip(int channels, int level) {
  hc_image im = {37, 23, channels, 0, NULL};
  im.stride = (size_t)37 * channels + 5;
  im.data = calloc(im.stride * 23, 1);
  uint32_t seed = 7u + (uint32_t)channels;
  for (int y = 0; y < 23; y++)
    for (int x = 0; x < 37 * channels; x++)
      hc_image_row(&im, y)[x] =
          (uint8_t)(x * 3 + y * 7 + (tu_rand(&seed) & 15));
  char path[256];
  snprintf(path, sizeof path, "/tmp/hc_test_png_%d_%d_%d.png", (int)getpid(),
           channels, level);
  /* hc_imwrite's .png goes to the same writer at its fast level. */
  for (int via_imwrite = 0; via_imwrite < 2; via_imwrite++) {
    if (via_imwrite)
      assert_int_equal(hc_imwrite(path, &im), HC_OK);
    else
      assert_int_equal(hc_png_write(path, &im, level), HC_OK);
    hc_image back;
    int rch = channels == 1 ? 1 : 3;
    assert_int_equal(hc_imread(path, &back, rch), HC_OK);
    assert_int_equal(back.width, 37);
    assert_int_equal(back.height, 23);
    for (int y = 0; y < 23; y++)
      for (int x = 0; x < 37; x++)
        assert_memory_equal(hc_image_px(&back, x, y), hc_image_px(&im, x, y),
                            rch);
    hc_image_release(&back);
  }
  remove(path);
  free(im.data);
}

static void test_round_trip(void **state) {
  (void)state;
  for (int c = 1; c <= 4; c++)
    if (c != 2)
      for (int level = HC_PNG_RLE; level <= 12; level += level > 0 ? 5 : 1)
        round_trip(c, level); /* runs, Huffman only, 0, 1, 6, 11 */
}

/* The n bytes b as the whole file path. */
static void write_file(const char *path, const uint8_t *b, size_t n) {
  FILE *f = fopen(path, "wb");
  assert_non_null(f);
  assert_int_equal(fwrite(b, 1, n, f), n);
  assert_int_equal(fclose(f), 0);
}

/* The whole (small) file path into b; its length. */
static size_t read_file(const char *path, uint8_t *b, size_t cap) {
  FILE *f = fopen(path, "rb");
  assert_non_null(f);
  size_t n = fread(b, 1, cap, f);
  assert_true(n < cap && feof(f));
  assert_int_equal(fclose(f), 0);
  return n;
}

/* The encoded grey image b (n bytes) written out reads back as im. */
static void expect_reads_back(const uint8_t *b, size_t n, const hc_image *im,
                              const char *tag) {
  char path[256];
  snprintf(path, sizeof path, "/tmp/hc_test_png_%s_%d.png", tag, (int)getpid());
  write_file(path, b, n);
  hc_image back;
  assert_int_equal(hc_imread(path, &back, 1), HC_OK);
  for (int y = 0; y < im->height; y++)
    assert_memory_equal(hc_image_row(&back, y), hc_image_row(im, y),
                        (size_t)im->width);
  hc_image_release(&back);
  remove(path);
}

/* A mask through the runs-only level (round_trip's noise falls back to
 * level 1, so only this reads runs back through a PNG reader): 32 rows
 * of 64 filtered bytes holding one 32 x 24 rectangle take well under an
 * eighth of their 2048 bytes, and OpenCV's reader gives every pixel
 * back. */
static void test_mask_runs_read_back(void **state) {
  (void)state;
  hc_image im;
  assert_int_equal(hc_image_new(&im, 63, 32, 1), HC_OK);
  memset(im.data, 0, im.stride * 32);
  tu_rect(&im, 10, 4, 42, 28, 255, 255, 255);
  uint8_t *b;
  size_t len;
  assert_int_equal(hc_png_encode(&im, HC_PNG_RLE, &b, &len), HC_OK);
  if (len * 8 > 64 * 32)
    fail_msg("%zu bytes for a 63x32 mask", len);
  expect_reads_back(b, len, &im, "mask");
  free(b);
  hc_image_release(&im);
}

/* A grey photograph-like image (noise of 16 levels, fixed seed) through
 * the runs-only level: runs would make it about 1.1x its 3072 pixels, so
 * it is coded again at the fast level, well below them (16 levels need
 * at most 4 bits a pixel), and reads back whole. */
static void test_grey_photo_not_runs(void **state) {
  (void)state;
  hc_image im;
  assert_int_equal(hc_image_new(&im, 64, 48, 1), HC_OK);
  uint32_t seed = 11;
  for (int y = 0; y < 48; y++)
    for (int x = 0; x < 64; x++)
      hc_image_row(&im, y)[x] = (uint8_t)(100 + (tu_rand(&seed) & 15));
  uint8_t *b;
  size_t len;
  assert_int_equal(hc_png_encode(&im, HC_PNG_RLE, &b, &len), HC_OK);
  if (len > 64 * 48 * 3 / 4)
    fail_msg("%zu bytes for 3072 grey pixels", len);
  expect_reads_back(b, len, &im, "grey");
  free(b);
  hc_image_release(&im);
}

static void test_bad_arguments(void **state) {
  (void)state;
  hc_image im, two = {4, 4, 2, 8, NULL};
  assert_int_equal(hc_image_new(&im, 4, 4, 1), HC_OK);
  uint8_t buf[32] = {0};
  two.data = buf;
  uint8_t *b;
  size_t len;
  assert_int_equal(hc_png_encode(&two, 1, &b, &len), HC_E_INVAL);
  assert_null(b);
  assert_int_equal(hc_png_encode(&im, 13, &b, &len), HC_E_INVAL);
  assert_int_equal(hc_png_encode(&im, HC_PNG_RLE - 1, &b, &len), HC_E_INVAL);
  assert_non_null(strstr(hc_last_error(), "level -3"));
  const char *bad = "/nonexistent-dir-hc/x.png";
  assert_int_equal(hc_png_write(bad, &im, 1), HC_E_IO);
  assert_non_null(strstr(hc_last_error(), bad));
  hc_image_release(&im);
}

/* A binary PGM (maxval 255 or 65535: 16-bit big-endian samples), value v
 * everywhere but the last column, 255 there. */
static void write_pgm(const char *path, int w, int h, int maxval, int v) {
  FILE *f = fopen(path, "wb");
  assert_non_null(f);
  fprintf(f, "P5\n%d %d\n%d\n", w, h, maxval);
  for (int i = 0; i < w * h; i++) {
    int x = i % w == w - 1 ? 255 : v;
    if (maxval > 255)
      fputc(x >> 8, f);
    fputc(x & 255, f);
  }
  assert_int_equal(fclose(f), 0);
}

/* Masks as stored: grey and grey-in-RGB read as they are; red on black
 * (grey 76 after conversion: background) and 16-bit 0/255 (1 after
 * scaling) are refused, named, with their depth and channels, while
 * hc_imread still converts them for its other callers. */
static void test_mask_reading(void **state) {
  (void)state;
  char path[256];
  snprintf(path, sizeof path, "/tmp/hc_test_mask_%d.png", (int)getpid());
  hc_image rgb, m;
  assert_int_equal(hc_image_new(&rgb, 6, 4, 3), HC_OK);
  tu_rect(&rgb, 3, 0, 6, 4, 200, 200, 200);
  assert_int_equal(hc_imwrite(path, &rgb), HC_OK);
  assert_int_equal(hc_imread_mask(path, &m), HC_OK);
  assert_int_equal(m.channels, 1);
  assert_int_equal(*hc_image_px(&m, 4, 1), 200);
  assert_int_equal(*hc_image_px(&m, 1, 1), 0);
  hc_image_release(&m);
  tu_rect(&rgb, 3, 0, 6, 4, 255, 0, 0);
  assert_int_equal(hc_imwrite(path, &rgb), HC_OK);
  assert_int_equal(hc_imread_mask(path, &m), HC_E_FORMAT);
  assert_non_null(strstr(hc_last_error(), path));
  assert_non_null(strstr(hc_last_error(), "8-bit, 3 channels"));
  assert_int_equal(hc_imread(path, &m, 1), HC_OK);
  assert_int_equal(*hc_image_px(&m, 4, 1), 76);
  hc_image_release(&m);
  hc_image_release(&rgb);
  remove(path);
  snprintf(path, sizeof path, "/tmp/hc_test_mask_%d.pgm", (int)getpid());
  write_pgm(path, 5, 3, 65535, 0);
  assert_int_equal(hc_imread_mask(path, &m), HC_E_FORMAT);
  assert_non_null(strstr(hc_last_error(), "16-bit, 1 channel"));
  assert_int_equal(hc_imread(path, &m, 1), HC_OK);
  assert_int_equal(*hc_image_px(&m, 4, 0), 1);
  hc_image_release(&m);
  write_pgm(path, 5, 3, 255, 0);
  assert_int_equal(hc_imread_mask(path, &m), HC_OK);
  assert_int_equal(*hc_image_px(&m, 4, 2), 255);
  hc_image_release(&m);
  remove(path);
}

/* An image OpenCV reads but hc_image refuses names the file. */
static void test_oversized_image_named(void **state) {
  (void)state;
  char path[256];
  snprintf(path, sizeof path, "/tmp/hc_test_wide_%d.pgm", (int)getpid());
  write_pgm(path, 100000, 2, 255, 0);
  hc_image m;
  assert_int_equal(hc_imread(path, &m, 1), HC_E_INVAL);
  assert_non_null(strstr(hc_last_error(), path));
  assert_non_null(strstr(hc_last_error(), "100000x2"));
  assert_int_equal(hc_imread_mask(path, &m), HC_E_INVAL);
  assert_non_null(strstr(hc_last_error(), path));
  remove(path);
}

/* Only regular files are read: a FIFO (which used to block the read until
 * a writer came) and a directory fail at once, named. A JPEG cut short,
 * which OpenCV decodes with the missing rows grey, fails as truncated,
 * even one that lacks only its end marker; bytes after the end marker
 * are no harm. */
static void test_special_and_truncated_files(void **state) {
  (void)state;
  char dir[] = "/tmp/hc_test_special_XXXXXX", path[256];
  assert_non_null(mkdtemp(dir));
  hc_image m;
  snprintf(path, sizeof path, "%s/fifo.png", dir);
  assert_int_equal(mkfifo(path, 0600), 0);
  alarm(20); /* a read that blocks fails the test instead of hanging it */
  assert_int_equal(hc_imread(path, &m, 4), HC_E_FORMAT);
  assert_non_null(strstr(hc_last_error(), path));
  assert_non_null(strstr(hc_last_error(), "a FIFO"));
  assert_int_equal(hc_imread_mask(path, &m), HC_E_FORMAT);
  alarm(0);
  snprintf(path, sizeof path, "%s/dir.png", dir);
  assert_int_equal(mkdir(path, 0700), 0);
  assert_int_equal(hc_imread(path, &m, 4), HC_E_FORMAT);
  assert_non_null(strstr(hc_last_error(), "a directory"));
  hc_image im;
  uint32_t seed = 5;
  assert_int_equal(hc_image_new(&im, 48, 32, 3), HC_OK);
  tu_fill(&im, 90, 140, 60, 40, &seed);
  snprintf(path, sizeof path, "%s/f.jpg", dir);
  assert_int_equal(hc_imwrite(path, &im), HC_OK);
  hc_image_release(&im);
  assert_int_equal(hc_imread(path, &m, 4), HC_OK);
  hc_image_release(&m);
  struct stat st;
  assert_int_equal(stat(path, &st), 0);
  FILE *f = fopen(path, "ab"); /* trailing bytes after EOI */
  assert_non_null(f);
  assert_int_equal(fwrite("\0\0\0\0", 1, 4, f), 4);
  assert_int_equal(fclose(f), 0);
  assert_int_equal(hc_imread(path, &m, 4), HC_OK);
  hc_image_release(&m);
  const off_t cut[] = {st.st_size - 2, st.st_size * 2 / 3};
  for (int i = 0; i < 2; i++) {
    assert_int_equal(truncate(path, cut[i]), 0);
    assert_int_not_equal(hc_imread(path, &m, 4), HC_OK);
    assert_null(m.data);
    assert_non_null(strstr(hc_last_error(), path));
    assert_non_null(strstr(hc_last_error(), "truncated"));
    assert_int_not_equal(hc_imread_mask(path, &m), HC_OK);
  }
  assert_int_equal(tu_rm_rf(dir), 0);
}

/* v as k big-endian bytes at p. */
static void put_be(uint8_t *p, int k, uint32_t v) {
  for (int j = 0; j < k; j++)
    p[j] = (uint8_t)(v >> (8 * (k - 1 - j)));
}

/* A header that declares more than HC_IMAGE_MAX_SIDE a side is refused,
 * named with its size, before anything is decoded: OpenCV allocated the
 * declared size first (here 1.2 GB) and only then found the data short. */
static void test_declared_size_too_large(void **state) {
  (void)state;
  char dir[] = "/tmp/hc_test_big_XXXXXX", path[256];
  assert_non_null(mkdtemp(dir));
  hc_image im, m;
  uint32_t seed = 9;
  assert_int_equal(hc_image_new(&im, 48, 32, 3), HC_OK);
  tu_fill(&im, 90, 140, 60, 40, &seed);
  uint8_t b[16384];
  snprintf(path, sizeof path, "%s/big.png", dir);
  assert_int_equal(hc_imwrite(path, &im), HC_OK);
  size_t n = read_file(path, b, sizeof b);
  /* IHDR: width at 16, height at 20, its CRC (type and data) at 29 */
  put_be(b + 16, 4, 20000);
  put_be(b + 20, 4, 20000);
  put_be(b + 29, 4, (uint32_t)libdeflate_crc32(0, b + 12, 17));
  write_file(path, b, n);
  assert_int_equal(hc_imread(path, &m, 4), HC_E_FORMAT);
  assert_non_null(strstr(hc_last_error(), "20000 x 20000 pixels"));
  assert_int_equal(hc_imread_mask(path, &m), HC_E_FORMAT);
  snprintf(path, sizeof path, "%s/big.jpg", dir);
  assert_int_equal(hc_imwrite(path, &im), HC_OK);
  n = read_file(path, b, sizeof b);
  size_t sof = 2; /* our writer's SOF0, past the JFIF and table segments */
  while (sof + 9 < n && !(b[sof] == 0xFF && b[sof + 1] == 0xC0))
    sof += 2 + ((size_t)b[sof + 2] << 8 | b[sof + 3]);
  assert_true(sof + 9 < n);
  put_be(b + sof + 5, 2, 17000); /* height, then width */
  put_be(b + sof + 7, 2, 30000);
  write_file(path, b, n);
  assert_int_equal(hc_imread(path, &m, 3), HC_E_FORMAT);
  assert_non_null(strstr(hc_last_error(), "30000 x 17000 pixels"));
  assert_non_null(strstr(hc_last_error(), "more than 16384 a side"));
  hc_image_release(&im);
  assert_int_equal(tu_rm_rf(dir), 0);
}

/* Little-endian 16- and 32-bit values at p. */
static void le16(uint8_t *p, unsigned v) {
  p[0] = (uint8_t)v;
  p[1] = (uint8_t)(v >> 8);
}
static void le32(uint8_t *p, uint32_t v) {
  for (int i = 0; i < 4; i++)
    p[i] = (uint8_t)(v >> (8 * i));
}

/* An uncompressed W x H TIFF of signed 16-bit grey samples (SampleFormat
 * 2): OpenCV reads it as CV_16S, a depth its colour conversion refuses
 * by throwing cv::Exception. Header, one IFD of 10 entries, the strip. */
static void write_tiff_s16(const char *path, int w, int h) {
  enum { IFD = 8, N = 10, DATA = IFD + 2 + N * 12 + 4 };
  uint8_t b[DATA + 2 * 8 * 8] = {0};
  assert_true(w * h <= 64);
  memcpy(b, "II", 2);
  le16(b + 2, 42);
  le32(b + 4, IFD);
  le16(b + IFD, N);
  const unsigned e[N][3] = {
      {256, 3, (unsigned)w},           /* ImageWidth */
      {257, 3, (unsigned)h},           /* ImageLength */
      {258, 3, 16},                    /* BitsPerSample */
      {259, 3, 1},                     /* Compression: none */
      {262, 3, 1},                     /* Photometric: black is zero */
      {273, 4, DATA},                  /* StripOffsets */
      {277, 3, 1},                     /* SamplesPerPixel */
      {278, 3, (unsigned)h},           /* RowsPerStrip */
      {279, 4, (unsigned)(2 * w * h)}, /* StripByteCounts */
      {339, 3, 2},                     /* SampleFormat: signed */
  };
  for (int i = 0; i < N; i++) {
    uint8_t *d = b + IFD + 2 + 12 * i;
    le16(d, e[i][0]);
    le16(d + 2, e[i][1]);
    le32(d + 4, 1);
    if (e[i][1] == 3)
      le16(d + 8, e[i][2]);
    else
      le32(d + 8, e[i][2]);
  }
  for (int i = 0; i < w * h; i++)
    le16(b + DATA + 2 * i, 1000);
  FILE *f = fopen(path, "wb");
  assert_non_null(f);
  assert_int_equal(fwrite(b, 1, DATA + 2 * (size_t)(w * h), f),
                   DATA + 2 * (size_t)(w * h));
  assert_int_equal(fclose(f), 0);
}

/* A w x h RGB PNG of one colour, stored under path (any extension). */
static void write_frame(const char *dir, const char *name, int w, int h, int r,
                        int g, int b) {
  char png[300], path[300];
  hc_image im;
  assert_int_equal(hc_image_new(&im, w, h, 3), HC_OK);
  tu_rect(&im, 0, 0, w, h, r, g, b);
  snprintf(png, sizeof png, "%s/tmp.png", dir);
  snprintf(path, sizeof path, "%s/%s", dir, name);
  assert_int_equal(hc_imwrite(png, &im), HC_OK);
  assert_int_equal(rename(png, path), 0);
  hc_image_release(&im);
}

/* Videos, read through OpenCV's image-sequence backend (main puts it
 * first: NAME1.avi, NAME2.avi, ... are the frames, any image format), so
 * that a frame can be one OpenCV fails on. A file that opens as no video
 * fails, named; frames come as RGBA in order, then the end. A frame whose
 * conversion throws cv::Exception (a signed 16-bit TIFF) aborted the
 * program; it fails as that frame, named, and the next frame reads. */
static void test_video_frames_and_errors(void **state) {
  (void)state;
  char dir[] = "/tmp/hc_test_video_XXXXXX", path[300];
  assert_non_null(mkdtemp(dir));
  hc_video *v = (hc_video *)1;
  snprintf(path, sizeof path, "%s/nosuch.avi", dir);
  assert_int_equal(hc_video_open(&v, path), HC_E_FORMAT);
  assert_null(v);
  assert_non_null(strstr(hc_last_error(), path));
  assert_non_null(strstr(hc_last_error(), "cannot open as video"));

  write_frame(dir, "clip1.avi", 6, 4, 200, 10, 30);
  write_frame(dir, "clip2.avi", 6, 4, 20, 180, 40);
  snprintf(path, sizeof path, "%s/clip1.avi", dir);
  if (hc_video_open(&v, path) != HC_OK) {
    tu_rm_rf(dir);
    skip(); /* an OpenCV without the image-sequence backend */
  }
  const int want[2][3] = {{200, 10, 30}, {20, 180, 40}};
  hc_image m;
  int eof = 1;
  for (int k = 0; k < 2; k++) {
    assert_int_equal(hc_video_read(v, &m, &eof), HC_OK);
    assert_false(eof);
    assert_int_equal(m.width, 6);
    assert_int_equal(m.height, 4);
    assert_int_equal(m.channels, 4);
    const uint8_t *p = hc_image_px(&m, 5, 3);
    for (int c = 0; c < 3; c++)
      assert_int_equal(p[c], want[k][c]);
    assert_int_equal(p[3], 255);
    hc_image_release(&m);
  }
  assert_int_equal(hc_video_read(v, &m, &eof), HC_OK);
  assert_true(eof);
  hc_video_close(v);

  snprintf(path, sizeof path, "%s/bad1.avi", dir);
  write_tiff_s16(path, 4, 3);
  write_frame(dir, "bad2.avi", 4, 3, 7, 8, 9);
  assert_int_equal(hc_video_open(&v, path), HC_OK);
  assert_int_equal(hc_video_read(v, &m, &eof), HC_E_FORMAT);
  assert_null(m.data);
  assert_false(eof);
  assert_non_null(strstr(hc_last_error(), path));
  assert_non_null(strstr(hc_last_error(), "frame 1"));
  assert_int_equal(hc_video_read(v, &m, &eof), HC_OK);
  assert_false(eof);
  assert_int_equal(m.width, 4);
  assert_int_equal(hc_image_px(&m, 0, 0)[2], 9);
  hc_image_release(&m);
  assert_int_equal(hc_video_read(v, &m, &eof), HC_OK);
  assert_true(eof);
  hc_video_close(v);

  /* 16-bit frames (PGM, maxval 65535) come as hc_imread reads them,
   * scaled by 1/257: 51400 is 200, the last column's 255 is 1; they were
   * copied as 8-bit bytes (garbled). */
  snprintf(path, sizeof path, "%s/deep1.avi", dir);
  write_pgm(path, 5, 2, 65535, 51400);
  assert_int_equal(hc_video_open(&v, path), HC_OK);
  assert_int_equal(hc_video_read(v, &m, &eof), HC_OK);
  assert_false(eof);
  assert_int_equal(m.width, 5);
  for (int x = 0; x < 5; x++)
    for (int c = 0; c < 3; c++)
      assert_int_equal(hc_image_px(&m, x, 1)[c], x == 4 ? 1 : 200);
  hc_image_release(&m);
  hc_video_close(v);
  assert_int_equal(tu_rm_rf(dir), 0);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_hand_worked_grey),
      cmocka_unit_test(test_round_trip),
      cmocka_unit_test(test_grey_photo_not_runs),
      cmocka_unit_test(test_mask_runs_read_back),
      cmocka_unit_test(test_bad_arguments),
      cmocka_unit_test(test_mask_reading),
      cmocka_unit_test(test_oversized_image_named),
      cmocka_unit_test(test_special_and_truncated_files),
      cmocka_unit_test(test_declared_size_too_large),
      cmocka_unit_test(test_video_frames_and_errors),
  };
  /* Before OpenCV's video registry first reads them: the image-sequence
   * backend first, for test_video_frames_and_errors, and no gphoto2
   * (a file that opens as nothing reaches it, and its USB scan leaks in
   * libusb, which LeakSanitizer reports). */
  setenv("OPENCV_VIDEOIO_PRIORITY_LIST", "CV_IMAGES", 1);
  setenv("OPENCV_VIDEOIO_PRIORITY_GPHOTO2", "0", 1);
  return cmocka_run_group_tests(tests, NULL, NULL);
}
