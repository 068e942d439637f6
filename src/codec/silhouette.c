#include "silhouette.h"

#include "../core/runs.h"

#include <stdarg.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <zstd.h>
#include <zstd_errors.h>

/* Symbol bytes handed to zstd at a time: small masks go in one call (zstd
 * then knows the size and picks a small window), huge ones stream. */
#define SIL_CHUNK (64u << 10)
#define SIL_VARINT_MAX 3 /* 21 bits: more than any position up to 16384 */
/* Symbols of one row of one plane at most: n <= w + 1 boundaries cost at
 * most 4 bytes each (H and a 3-byte varint); each PASS moves j by 2 up to
 * m <= w + 1 and only an H moves it back (by 1), so (m + n) / 2 PASS at
 * most; one EOL. */
#define SIL_ROW_BOUND(w) (5 * ((size_t)(w) + 2) + 8)

struct hc_sil_coder {
  ZSTD_CCtx *cctx;
  ZSTD_DCtx *dctx;
  int *rows; /* 4 boundary lists of width + 2 entries */
  size_t rows_cap;
  uint8_t *buf; /* symbols (encode) or a decompressed chunk (decode) */
  size_t buf_cap;
};

static const uint8_t sil_plane_value[2] = {HC_FG, HC_SHADOW};

static hc_status sil_zstd_param(size_t r, const char *what) {
  if (ZSTD_isError(r))
    return hc_fail(HC_E_INVAL, "zstd %s: %s", what, ZSTD_getErrorName(r));
  return HC_OK;
}

hc_status hc_sil_coder_new(hc_sil_coder **out, int level) {
  *out = NULL;
  if (level < ZSTD_minCLevel() || level > ZSTD_maxCLevel())
    return hc_fail(HC_E_INVAL, "zstd level %d out of range (%d..%d)", level,
                   ZSTD_minCLevel(), ZSTD_maxCLevel());
  hc_sil_coder *c = calloc(1, sizeof *c);
  if (!c)
    return hc_fail(HC_E_NOMEM, "cannot allocate silhouette coder");
  c->cctx = ZSTD_createCCtx();
  c->dctx = ZSTD_createDCtx();
  if (!c->cctx || !c->dctx) {
    hc_sil_coder_free(c);
    return hc_fail(HC_E_NOMEM, "cannot allocate zstd contexts");
  }
  /* The payload CRC already guards the bytes: no zstd checksum. */
  hc_status s = sil_zstd_param(
      ZSTD_CCtx_setParameter(c->cctx, ZSTD_c_compressionLevel, level), "level");
  if (s == HC_OK)
    s = sil_zstd_param(
        ZSTD_CCtx_setParameter(c->cctx, ZSTD_c_windowLog, HC_SIL_WINDOW_LOG),
        "window");
  if (s == HC_OK)
    s = sil_zstd_param(ZSTD_CCtx_setParameter(c->cctx, ZSTD_c_checksumFlag, 0),
                       "checksum");
  if (s == HC_OK)
    s = sil_zstd_param(
        ZSTD_DCtx_setParameter(c->dctx, ZSTD_d_windowLogMax, HC_SIL_WINDOW_LOG),
        "window limit");
  if (s != HC_OK) {
    hc_sil_coder_free(c);
    return s;
  }
  *out = c;
  return HC_OK;
}

void hc_sil_coder_free(hc_sil_coder *c) {
  if (!c)
    return;
  ZSTD_freeCCtx(c->cctx);
  ZSTD_freeDCtx(c->dctx);
  free(c->rows);
  free(c->buf);
  free(c);
}

/* Grows the row lists to 4 x (w + 2) and the byte buffer to bytes. */
static hc_status sil_reserve(hc_sil_coder *c, int w, size_t bytes) {
  size_t need = 4 * ((size_t)w + 2);
  if (c->rows_cap < need) {
    int *r = realloc(c->rows, need * sizeof *r);
    if (!r)
      return hc_fail(HC_E_NOMEM, "cannot allocate row buffers");
    c->rows = r;
    c->rows_cap = need;
  }
  if (c->buf_cap < bytes) {
    uint8_t *b = realloc(c->buf, bytes);
    if (!b)
      return hc_fail(HC_E_NOMEM, "cannot allocate symbol buffer");
    c->buf = b;
    c->buf_cap = bytes;
  }
  return HC_OK;
}

static int sil_dims_ok(int w, int h) {
  return w >= 1 && h >= 1 && w <= HC_IMAGE_MAX_SIDE && h <= HC_IMAGE_MAX_SIDE;
}

/* Symbol bytes of a valid stream at most. */
static uint64_t sil_symbol_bound(int w, int h, hc_sil_levels lv) {
  return (uint64_t)h * (uint64_t)lv * SIL_ROW_BOUND(w);
}

size_t hc_silhouette_bound(int width, int height, hc_sil_levels lv) {
  if (!sil_dims_ok(width, height) ||
      (lv != HC_SIL_BINARY && lv != HC_SIL_SHADOW))
    return 0;
  uint64_t n = sil_symbol_bound(width, height, lv);
  if (n > SIZE_MAX / 2)
    return 0;
  return ZSTD_compressBound((size_t)n);
}

/* ---- encoder ---------------------------------------------------------- */

/* Run boundaries of the pixels equal to v; memchr skips the background
 * (most of a silhouette) at the speed of the C library's vector code. */
static int sil_transitions(const uint8_t *row, int w, uint8_t v, int *t) {
  int n = 0;
  for (int x = hc_run_start(row, 0, w, v); x < w;
       x = hc_run_start(row, x, w, v)) {
    t[n++] = x;
    x = hc_run_end(row, x, w, v);
    t[n++] = x;
  }
  return n;
}

/* Reference index after an explicit boundary x: the first one of the other
 * parity (same direction as the next boundary) right of x, searched from
 * j - 1, the nearest of that parity (G4's b1 after a0 = x). */
static int sil_after_h(const int *r, int m, int j, int x) {
  j = j > 0 ? j - 1 : j + 1;
  while (j < m && r[j] <= x)
    j += 2;
  return j;
}

static uint8_t *sil_put_varint(uint8_t *o, unsigned v) {
  while (v >= 0x80) {
    *o++ = (uint8_t)(v | 0x80);
    v >>= 7;
  }
  *o++ = (uint8_t)v;
  return o;
}

/* Codes boundaries c[0..n) against the row above r[0..m) (format in the
 * header). Boundaries that moved by at most VMAX cost one symbol. */
static uint8_t *sil_code_row(uint8_t *o, const int *r, int m, const int *c,
                             int n) {
  int i = 0, j = 0;
  while (i < n) {
    /* A reference pair wholly left of c[i] has vanished (or was bridged). */
    while (j + 1 < m && r[j + 1] < c[i]) {
      *o++ = HC_SIL_SYM_PASS;
      j += 2;
    }
    int d = j < m ? c[i] - r[j] : HC_SIL_VMAX + 1;
    if (d >= -HC_SIL_VMAX && d <= HC_SIL_VMAX) {
      *o++ = (uint8_t)(HC_SIL_SYM_V0 + d);
      i++;
      j++;
      continue;
    }
    *o++ = HC_SIL_SYM_H;
    o = sil_put_varint(o, (unsigned)(c[i] - (i ? c[i - 1] + 1 : 0)));
    j = sil_after_h(r, m, j, c[i]);
    i++;
  }
  *o++ = HC_SIL_SYM_EOL;
  return o;
}

/* Feeds n symbol bytes to zstd; ZSTD_e_end finishes the frame. */
static hc_status sil_compress(ZSTD_CCtx *z, const uint8_t *src, size_t n,
                              ZSTD_outBuffer *out, ZSTD_EndDirective mode) {
  ZSTD_inBuffer in = {src, n, 0};
  for (;;) {
    size_t left = ZSTD_compressStream2(z, out, &in, mode);
    if (ZSTD_isError(left)) {
      if (ZSTD_getErrorCode(left) == ZSTD_error_dstSize_tooSmall)
        return hc_fail(HC_E_SIZE, "encoded silhouette exceeds %zu bytes",
                       out->size);
      return hc_fail(HC_E_NOMEM, "zstd: %s", ZSTD_getErrorName(left));
    }
    if (mode == ZSTD_e_end ? left == 0 : in.pos == in.size)
      return HC_OK;
    if (out->pos == out->size)
      return hc_fail(HC_E_SIZE, "encoded silhouette exceeds %zu bytes",
                     out->size);
  }
}

static hc_status sil_encode(hc_sil_coder *c, const hc_image *mask,
                            hc_sil_levels lv, ZSTD_outBuffer *out) {
  int w = mask->width, planes = (int)lv;
  HC_TRY(sil_reserve(c, w, SIL_CHUNK + (size_t)planes * SIL_ROW_BOUND(w)));
  size_t reset = ZSTD_CCtx_reset(c->cctx, ZSTD_reset_session_only);
  if (ZSTD_isError(reset))
    return hc_fail(HC_E_INVAL, "zstd reset: %s", ZSTD_getErrorName(reset));
  int *prev[2], *cur[2], m[2] = {0, 0};
  for (int k = 0; k < 2; k++) {
    prev[k] = c->rows + (size_t)(2 * k) * ((size_t)w + 2);
    cur[k] = prev[k] + (size_t)w + 2;
  }
  uint8_t *o = c->buf;
  for (int y = 0; y < mask->height; y++) {
    const uint8_t *row = hc_image_row(mask, y);
    for (int k = 0; k < planes; k++) {
      int n = sil_transitions(row, w, sil_plane_value[k], cur[k]);
      o = sil_code_row(o, prev[k], m[k], cur[k], n);
      int *t = prev[k];
      prev[k] = cur[k];
      cur[k] = t;
      m[k] = n;
    }
    if ((size_t)(o - c->buf) >= SIL_CHUNK) {
      HC_TRY(sil_compress(c->cctx, c->buf, (size_t)(o - c->buf), out,
                          ZSTD_e_continue));
      o = c->buf;
    }
  }
  return sil_compress(c->cctx, c->buf, (size_t)(o - c->buf), out, ZSTD_e_end);
}

hc_status hc_silhouette_encode(hc_sil_coder *c, const hc_image *mask,
                               hc_sil_levels lv, void *dst, size_t cap,
                               size_t *len) {
  if (!mask || !mask->data || mask->channels != 1 ||
      !sil_dims_ok(mask->width, mask->height))
    return hc_fail(HC_E_INVAL,
                   "silhouette encode needs a 1-channel mask "
                   "of 1..%d per side",
                   HC_IMAGE_MAX_SIDE);
  if (lv != HC_SIL_BINARY && lv != HC_SIL_SHADOW)
    return hc_fail(HC_E_INVAL, "unknown silhouette levels %d", (int)lv);
  if (!dst || !len)
    return hc_fail(HC_E_INVAL, "silhouette encode needs an output buffer");
  if (!c) {
    HC_TRY(hc_sil_coder_new(&c, HC_SIL_DEFAULT_LEVEL));
    hc_status s = hc_silhouette_encode(c, mask, lv, dst, cap, len);
    hc_sil_coder_free(c);
    return s;
  }
  ZSTD_outBuffer out = {dst, cap, 0};
  HC_TRY(sil_encode(c, mask, lv, &out));
  *len = out.pos;
  return HC_OK;
}

/* ---- decoder ---------------------------------------------------------- */

enum { RD_END = -1, RD_ERR = -2 };

/* Pulls symbol bytes out of the zstd frame a chunk at a time, so that the
 * decoder never holds the whole symbol stream. */
typedef struct sil_reader {
  ZSTD_DCtx *z;
  ZSTD_inBuffer in;
  uint8_t *buf;
  size_t cap, pos, end;
  int done;         /* zstd frame complete */
  int y;            /* row being decoded, for messages */
  hc_status status; /* when RD_ERR was returned */
  hc_codec_reject *why;
} sil_reader;

#define SIL_REJECT(rd, r, ...)                                                 \
  ((rd)->status = hc_codec_fail((rd)->why, (r), __VA_ARGS__))

static int rd_refill(sil_reader *rd) {
  rd->pos = rd->end = 0;
  while (!rd->done) {
    ZSTD_outBuffer out = {rd->buf, rd->cap, 0};
    size_t in_before = rd->in.pos;
    size_t ret = ZSTD_decompressStream(rd->z, &out, &rd->in);
    if (ZSTD_isError(ret)) {
      SIL_REJECT(rd, HC_REJ_ZSTD, "row %d: %s", rd->y, ZSTD_getErrorName(ret));
      return RD_ERR;
    }
    rd->done = ret == 0;
    if (out.pos > 0) {
      rd->end = out.pos;
      rd->pos = 1;
      return rd->buf[0];
    }
    if (!rd->done && rd->in.pos == in_before) {
      SIL_REJECT(rd, HC_REJ_ZSTD, "row %d: zstd frame truncated", rd->y);
      return RD_ERR;
    }
  }
  return RD_END;
}

static inline int rd_byte(sil_reader *rd) {
  return rd->pos < rd->end ? rd->buf[rd->pos++] : rd_refill(rd);
}

/* The status for a byte read that failed: the data ended inside a row. */
static hc_status rd_stop(sil_reader *rd, int b) {
  if (b == RD_ERR)
    return rd->status;
  return SIL_REJECT(rd, HC_REJ_SHORT, "data ends inside row %d", rd->y);
}

static hc_status rd_varint(sil_reader *rd, int *v) {
  int x = 0;
  for (int k = 0; k < SIL_VARINT_MAX; k++) {
    int b = rd_byte(rd);
    if (b < 0)
      return rd_stop(rd, b);
    x |= (b & 0x7F) << (7 * k);
    if (!(b & 0x80)) {
      *v = x;
      return HC_OK;
    }
  }
  return SIL_REJECT(rd, HC_REJ_VARINT, "row %d: varint longer than %d bytes",
                    rd->y, SIL_VARINT_MAX);
}

/* Appends boundary v: inside 0..w, after the previous one, and a run may
 * close at w but not start there. This is where a row that would decode
 * longer than width is caught. Strictly increasing values in 0..w also
 * keep n <= w + 1, inside the w + 2 entries of c. */
static hc_status sil_push(sil_reader *rd, int *c, int *n, int v, int w) {
  if (v < 0 || v > w || (v == w && !(*n & 1)))
    return SIL_REJECT(rd, HC_REJ_RUN_BOUNDS,
                      "row %d: run boundary %d outside the row (width %d)",
                      rd->y, v, w);
  if (*n > 0 && v <= c[*n - 1])
    return SIL_REJECT(rd, HC_REJ_RUN_ORDER,
                      "row %d: run boundary %d not after %d", rd->y, v,
                      c[*n - 1]);
  c[(*n)++] = v;
  return HC_OK;
}

static hc_status sil_read_h(sil_reader *rd, int *c, int *n, int w) {
  int a = 0;
  HC_TRY(rd_varint(rd, &a));
  return sil_push(rd, c, n, (*n ? c[*n - 1] + 1 : 0) + a, w);
}

/* Decodes one row of one plane against the row above r[0..m) (format in
 * the header); mirrors sil_code_row. */
static hc_status sil_read_row(sil_reader *rd, int w, const int *r, int m,
                              int *c, int *n_out) {
  int n = 0, j = 0;
  for (;;) {
    int b = rd_byte(rd);
    if (b < 0)
      return rd_stop(rd, b);
    if (b <= HC_SIL_SYM_V0 + HC_SIL_VMAX) {
      if (j >= m)
        return SIL_REJECT(rd, HC_REJ_REFERENCE,
                          "row %d: V refers to boundary %d of %d above", rd->y,
                          j, m);
      HC_TRY(sil_push(rd, c, &n, r[j++] + b - HC_SIL_SYM_V0, w));
    } else if (b == HC_SIL_SYM_PASS) {
      if (j + 2 > m)
        return SIL_REJECT(rd, HC_REJ_REFERENCE,
                          "row %d: PASS beyond the %d boundaries above", rd->y,
                          m);
      j += 2;
    } else if (b == HC_SIL_SYM_H) {
      HC_TRY(sil_read_h(rd, c, &n, w));
      j = sil_after_h(r, m, j, c[n - 1]);
    } else if (b == HC_SIL_SYM_EOL) {
      if (n & 1)
        return SIL_REJECT(rd, HC_REJ_RUN_OPEN, "row %d ends inside a run",
                          rd->y);
      *n_out = n;
      return HC_OK;
    } else {
      return SIL_REJECT(rd, HC_REJ_SYMBOL, "row %d: unknown symbol %d", rd->y,
                        b);
    }
  }
}

/* Writes runs [c[k], c[k+1]) as v over a row, everything else 0. */
static void sil_fill(uint8_t *row, int w, const int *c, int n, uint8_t v) {
  int x = 0;
  for (int k = 0; k < n; k += 2) {
    memset(row + x, HC_BG, (size_t)(c[k] - x));
    memset(row + c[k], v, (size_t)(c[k + 1] - c[k]));
    x = c[k + 1];
  }
  memset(row + x, HC_BG, (size_t)(w - x));
}

/* True when a run of a[] and a run of b[] share a pixel (both sorted). */
static int sil_overlap(const int *a, int na, const int *b, int nb) {
  int i = 0, k = 0;
  while (i < na && k < nb) {
    if (a[i + 1] <= b[k])
      i += 2;
    else if (b[k + 1] <= a[i])
      k += 2;
    else
      return 1;
  }
  return 0;
}

static hc_status sil_decode_rows(hc_sil_coder *c, sil_reader *rd, hc_image *out,
                                 int planes) {
  int w = out->width;
  int *prev[2], *cur[2], m[2] = {0, 0};
  for (int k = 0; k < 2; k++) {
    prev[k] = c->rows + (size_t)(2 * k) * ((size_t)w + 2);
    cur[k] = prev[k] + (size_t)w + 2;
  }
  for (rd->y = 0; rd->y < out->height; rd->y++) {
    int n[2] = {0, 0};
    for (int k = 0; k < planes; k++)
      HC_TRY(sil_read_row(rd, w, prev[k], m[k], cur[k], &n[k]));
    uint8_t *row = hc_image_row(out, rd->y);
    sil_fill(row, w, cur[0], n[0], HC_FG);
    if (planes == 2) {
      if (sil_overlap(cur[0], n[0], cur[1], n[1]))
        return SIL_REJECT(rd, HC_REJ_OVERLAP,
                          "row %d: foreground and shadow runs overlap", rd->y);
      for (int i = 0; i < n[1]; i += 2)
        memset(row + cur[1][i], HC_SHADOW, (size_t)(cur[1][i + 1] - cur[1][i]));
    }
    for (int k = 0; k < planes; k++) {
      int *t = prev[k];
      prev[k] = cur[k];
      cur[k] = t;
      m[k] = n[k];
    }
  }
  int b = rd_byte(rd);
  if (b == RD_ERR)
    return rd->status;
  if (b >= 0)
    return SIL_REJECT(rd, HC_REJ_LONG,
                      "data continues after the last of %d "
                      "rows",
                      out->height);
  if (rd->in.pos < rd->in.size)
    return SIL_REJECT(rd, HC_REJ_TRAILING, "%zu bytes after the zstd frame",
                      rd->in.size - rd->in.pos);
  return HC_OK;
}

/* Checks that need no allocation: size, zstd frame header, output shape. */
static hc_status sil_precheck(const void *src, size_t len, int w, int h,
                              hc_sil_levels lv, const hc_image *out,
                              hc_codec_reject *why) {
  if (!sil_dims_ok(w, h))
    return hc_codec_fail(why, HC_REJ_DIMENSIONS,
                         "silhouette size %dx%d out of range (1..%d)", w, h,
                         HC_IMAGE_MAX_SIDE);
  unsigned long long fcs = ZSTD_getFrameContentSize(src, len);
  if (fcs == ZSTD_CONTENTSIZE_ERROR)
    return hc_codec_fail(why, HC_REJ_ZSTD,
                         "payload of %zu bytes is not a zstd frame", len);
  if (fcs != ZSTD_CONTENTSIZE_UNKNOWN && fcs > sil_symbol_bound(w, h, lv))
    return hc_codec_fail(why, HC_REJ_LONG,
                         "frame declares %llu symbol bytes, more than any "
                         "%dx%d mask needs",
                         fcs, w, h);
  if (out->data && (out->width != w || out->height != h || out->channels != 1))
    return hc_fail(HC_E_SIZE, "output mask is %dx%dx%d, payload is %dx%dx1",
                   out->width, out->height, out->channels, w, h);
  return HC_OK;
}

static hc_status sil_decode(hc_sil_coder *c, const void *src, size_t len,
                            hc_sil_levels lv, hc_image *out,
                            hc_codec_reject *why) {
  HC_TRY(sil_reserve(c, out->width, SIL_CHUNK));
  size_t reset = ZSTD_DCtx_reset(c->dctx, ZSTD_reset_session_only);
  if (ZSTD_isError(reset))
    return hc_fail(HC_E_INVAL, "zstd reset: %s", ZSTD_getErrorName(reset));
  sil_reader rd = {.z = c->dctx,
                   .in = {src, len, 0},
                   .buf = c->buf,
                   .cap = c->buf_cap,
                   .status = HC_OK,
                   .why = why};
  return sil_decode_rows(c, &rd, out, (int)lv);
}

hc_status hc_silhouette_decode(hc_sil_coder *c, const void *src, size_t len,
                               int width, int height, hc_sil_levels lv,
                               hc_image *out, hc_codec_reject *why) {
  if (why)
    *why = HC_REJ_NONE;
  if (!out || (!src && len) || (lv != HC_SIL_BINARY && lv != HC_SIL_SHADOW))
    return hc_fail(HC_E_INVAL, "silhouette decode: bad arguments");
  HC_TRY(sil_precheck(src, len, width, height, lv, out, why));
  hc_sil_coder *tmp = NULL;
  if (!c) {
    HC_TRY(hc_sil_coder_new(&tmp, HC_SIL_DEFAULT_LEVEL));
    c = tmp;
  }
  int own = !out->data;
  hc_status s = own ? hc_image_new(out, width, height, 1) : HC_OK;
  if (s == HC_OK)
    s = sil_decode(c, src, len, lv, out, why);
  if (s != HC_OK && own)
    hc_image_release(out);
  hc_sil_coder_free(tmp);
  return s;
}

hc_status hc_silhouette_decode_packet(hc_sil_coder *c,
                                      const hc_packet_header *h,
                                      const void *payload, hc_image *out,
                                      hc_codec_reject *why) {
  if (why)
    *why = HC_REJ_NONE;
  if (!h)
    return hc_fail(HC_E_INVAL, "silhouette decode: no header");
  if (h->type != HC_MSG_SILHOUETTE && h->type != HC_MSG_SILHOUETTE_SHADOW)
    return hc_codec_fail(why, HC_REJ_TYPE, "message type %u is no silhouette",
                         h->type);
  if (h->codec != HC_CODEC_SIL_ROWZ)
    return hc_codec_fail(why, HC_REJ_TYPE_CODEC,
                         "codec %u does not carry silhouettes", h->codec);
  if (h->width > HC_IMAGE_MAX_SIDE || h->height > HC_IMAGE_MAX_SIDE)
    return hc_codec_fail(why, HC_REJ_DIMENSIONS,
                         "silhouette size %ux%u out of range (1..%d)", h->width,
                         h->height, HC_IMAGE_MAX_SIDE);
  hc_sil_levels lv =
      h->type == HC_MSG_SILHOUETTE ? HC_SIL_BINARY : HC_SIL_SHADOW;
  return hc_silhouette_decode(c, payload, h->payload_len, (int)h->width,
                              (int)h->height, lv, out, why);
}
