/* PNG writer (png.h): signature, IHDR, one IDAT, IEND (PNG spec, 2nd ed.,
 * sections 5 and 11). */
#include "png.h"

#include "huffdeflate.h"

#include <errno.h>
#include <libdeflate.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static void put_be32(uint8_t *p, uint32_t v) {
  p[0] = (uint8_t)(v >> 24);
  p[1] = (uint8_t)(v >> 16);
  p[2] = (uint8_t)(v >> 8);
  p[3] = (uint8_t)v;
}

/* Writes a chunk's length and type at p; the data follows at p + 8 and
 * the CRC (over type and data) after it. Returns the chunk's size. */
static size_t close_chunk(uint8_t *p, const char type[4], size_t n) {
  put_be32(p, (uint32_t)n);
  memcpy(p + 4, type, 4);
  put_be32(p + 8 + n, libdeflate_crc32(0, p + 4, n + 4));
  return n + 12;
}

/* Row y as the file stores it (1 or 3 channels); RGBA drops alpha. */
static const uint8_t *raw_row(const hc_image *im, int y, uint8_t *tmp) {
  const uint8_t *s = hc_image_row(im, y);
  if (im->channels != 4)
    return s;
  for (int x = 0; x < im->width; x++)
    memcpy(tmp + 3 * x, s + 4 * x, 3);
  return tmp;
}

/* d = c - p bytewise, 16 bytes a step (GCC vector extensions: SSE2 or
 * NEON where there is one, plain code elsewhere): byte by byte this loop
 * was a tenth of a synthetic take's CPU. */
static void sub_row(uint8_t *d, const uint8_t *c, const uint8_t *p, size_t n) {
  typedef uint8_t v16 __attribute__((vector_size(16)));
  size_t i = 0;
  for (; i + 16 <= n; i += 16) {
    v16 a, b;
    memcpy(&a, c + i, 16);
    memcpy(&b, p + i, 16);
    a -= b;
    memcpy(d + i, &a, 16);
  }
  for (; i < n; i++)
    d[i] = (uint8_t)(c[i] - p[i]);
}

/* The filtered scanlines: filter type 2 (Up) on every row, the byte minus
 * the byte above (the row above the first is zero); type 0 (None) when
 * the rows are stored uncompressed (level 0), where a filter buys nothing. */
static void filter_rows(const hc_image *im, size_t row, int up, uint8_t *out,
                        uint8_t *tmp[2]) {
  const uint8_t *prev = NULL;
  for (int y = 0; y < im->height; y++) {
    const uint8_t *cur = raw_row(im, y, tmp[y & 1]);
    uint8_t *d = out + (size_t)y * (row + 1);
    d[0] = up ? 2 : 0;
    if (prev && up)
      sub_row(d + 1, cur, prev, row);
    else
      memcpy(d + 1, cur, row);
    prev = cur;
  }
}

static hc_status check_image(const hc_image *im, int level) {
  if (!im || !im->data || im->width <= 0 || im->height <= 0)
    return hc_fail(HC_E_INVAL, "png: empty image");
  if (im->channels != 1 && im->channels != 3 && im->channels != 4)
    return hc_fail(HC_E_INVAL, "png: %d channels (want 1, 3 or 4)",
                   im->channels);
  if (level < HC_PNG_RLE || level > 12)
    return hc_fail(HC_E_INVAL,
                   "png: compression level %d (want 0-12, %d: Huffman only, "
                   "or %d: runs only)",
                   level, HC_PNG_HUFFMAN, HC_PNG_RLE);
  return HC_OK;
}

/* The compressor of a level: libdeflate's (z), or with z NULL the
 * literals-only or the runs-only coder. */
typedef struct {
  struct libdeflate_compressor *z;
  int level;
} png_deflater;

static hc_status deflater_new(png_deflater *d, int level) {
  d->z = NULL;
  d->level = level;
  if (level == HC_PNG_HUFFMAN || level == HC_PNG_RLE)
    return HC_OK;
  d->z = libdeflate_alloc_compressor(level);
  if (!d->z) /* no memory, or a libdeflate without this level (0 is new) */
    return hc_fail(HC_E_INVAL, "png: libdeflate has no compressor at level %d",
                   level);
  return HC_OK;
}

/* Runs that shrink the rows less than this many times: not a mask. */
#define RLE_FALLBACK_RATIO 8

/* The runs-only level's room holds the fast level's output too. */
static size_t deflater_bound(const png_deflater *d, size_t n) {
  if (d->z)
    return libdeflate_zlib_compress_bound(d->z, n);
  if (d->level != HC_PNG_RLE)
    return hc_huff_zlib_bound(n);
  size_t rle = hc_rle_zlib_bound(n),
         fast = libdeflate_zlib_compress_bound(NULL, n);
  return fast > rle ? fast : rle;
}

/* With the runs-only level, coding that did not pay (a grey photograph,
 * about 1.1x its raw size) is redone at the fast level into the same
 * room, which holds either: a mask's cost stays the runs' alone. */
static hc_status deflater_run(const png_deflater *d, const uint8_t *src,
                              size_t n, uint8_t *dst, size_t cap, size_t *len) {
  if (d->level == HC_PNG_HUFFMAN)
    return hc_huff_zlib(src, n, dst, cap, len);
  if (d->level == HC_PNG_RLE) {
    HC_TRY(hc_rle_zlib(src, n, dst, cap, len));
    if (*len * RLE_FALLBACK_RATIO <= n)
      return HC_OK;
    png_deflater fast;
    HC_TRY(deflater_new(&fast, HC_PNG_LEVEL_FAST));
    hc_status s = deflater_run(&fast, src, n, dst, cap, len);
    libdeflate_free_compressor(fast.z);
    return s;
  }
  *len = libdeflate_zlib_compress(d->z, src, n, dst, cap);
  return *len ? HC_OK : hc_fail(HC_E_FORMAT, "png: deflate failed");
}

/* Filters and compresses into the IDAT chunk's data at *buf + off. */
static hc_status deflate_rows(const hc_image *im, int level, size_t off,
                              uint8_t **buf, size_t *n) {
  int ch = im->channels == 1 ? 1 : 3;
  size_t row = (size_t)im->width * ch, raw = (size_t)im->height * (row + 1);
  *buf = NULL;
  png_deflater z;
  HC_TRY(deflater_new(&z, level));
  uint8_t *f = malloc(raw), *tmp[2] = {malloc(row), malloc(row)};
  size_t cap = deflater_bound(&z, raw);
  *buf = f && tmp[0] && tmp[1] ? malloc(off + cap + 24) : NULL;
  hc_status s = HC_OK;
  if (!*buf) {
    s = hc_fail(HC_E_NOMEM, "png: no memory for %dx%d", im->width, im->height);
  } else {
    filter_rows(im, row, level != 0, f, tmp);
    s = deflater_run(&z, f, raw, *buf + off, cap, n);
  }
  free(f);
  free(tmp[0]);
  free(tmp[1]);
  libdeflate_free_compressor(z.z);
  return s;
}

hc_status hc_png_encode(const hc_image *im, int level, uint8_t **buf,
                        size_t *len) {
  static const uint8_t sig[8] = {137, 'P', 'N', 'G', '\r', '\n', 26, '\n'};
  *buf = NULL;
  *len = 0;
  HC_TRY(check_image(im, level));
  size_t n = 0, idat = 8 + 25; /* signature, IHDR chunk */
  uint8_t *b = NULL;
  hc_status s = deflate_rows(im, level, idat + 8, &b, &n);
  if (s != HC_OK) {
    free(b);
    return s;
  }
  memcpy(b, sig, 8);
  uint8_t *h = b + 8 + 8;
  put_be32(h, (uint32_t)im->width);
  put_be32(h + 4, (uint32_t)im->height);
  h[8] = 8;                         /* bit depth */
  h[9] = im->channels == 1 ? 0 : 2; /* grey or RGB */
  h[10] = h[11] = h[12] = 0; /* deflate, adaptive filters, no interlace */
  close_chunk(b + 8, "IHDR", 13);
  size_t end = idat + close_chunk(b + idat, "IDAT", n);
  *len = end + close_chunk(b + end, "IEND", 0);
  *buf = b;
  return HC_OK;
}

hc_status hc_png_write(const char *path, const hc_image *im, int level) {
  uint8_t *buf;
  size_t len;
  HC_TRY(hc_png_encode(im, level, &buf, &len));
  FILE *f = fopen(path, "wb");
  if (!f) {
    free(buf);
    return hc_fail(HC_E_IO, "%s: cannot create: %s", path, strerror(errno));
  }
  struct stat st;
  int regular = fstat(fileno(f), &st) == 0 && S_ISREG(st.st_mode);
  size_t w = fwrite(buf, 1, len, f);
  int err = w != len ? errno : 0;
  free(buf);
  if (fclose(f) != 0 && !err)
    err = errno ? errno : EIO;
  if (w != len || err) {
    if (regular) /* a truncated PNG is worse than none */
      remove(path);
    return hc_fail(HC_E_IO, "%s: write failed: %s", path,
                   strerror(err ? err : EIO));
  }
  return HC_OK;
}
