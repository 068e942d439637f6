/* libFuzzer target for the packet parser and the silhouette decoder. The
 * first input byte picks what the rest is:
 *   0: a received message, header frame (48 bytes) then payload frame;
 *      parsed, and decoded when it is a silhouette.
 *   1: the same, but payload length and both CRCs are re-sealed first, so
 *      that every field check and the decoder see arbitrary values.
 *   2: 2 size bytes, then a raw symbol stream, zstd-compressed here and
 *      decoded; whatever decodes must survive encode + decode unchanged.
 *   3: 2 size bytes, then mask pixels: encode + decode must give the mask
 *      back (with labels the levels do not carry read as background).
 * Build (not part of the cmocka tests):
 *   clang -g -O1 -fsanitize=fuzzer,address,undefined
 *     -fno-sanitize-recover=undefined -std=gnu11 tests/fuzz_packet.c
 *     src/codec/crc32c.c src/codec/packet.c src/codec/silhouette.c
 *     src/core/status.c src/core/image.c -lzstd -lpthread -o fuzz_packet */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <zstd.h>

#include "../src/codec/crc32c.h"
#include "../src/codec/silhouette.h"

/* Decodes of huge masks are valid but slow: keep the fuzzer fast. */
#define FZ_MAX_PIXELS (1u << 22)

static hc_sil_coder *fz_coder(void) {
  static hc_sil_coder *c;
  if (!c && hc_sil_coder_new(&c, HC_SIL_DEFAULT_LEVEL) != HC_OK)
    abort();
  return c;
}

static void fz_check(int ok, const char *what) {
  if (!ok) {
    fprintf(stderr, "fuzz_packet: %s\n", what);
    abort();
  }
}

/* Every reject must come with a reason and its status. */
static void fz_check_reject(hc_status s, hc_codec_reject why) {
  if (s != HC_OK && why != HC_REJ_NONE)
    fz_check(s == hc_codec_reject_status(why), "status does not fit reason");
  if (s == HC_OK)
    fz_check(why == HC_REJ_NONE, "success with a reason");
}

static void fz_message(const uint8_t *hdr, const uint8_t *pay, size_t len) {
  hc_packet_header h;
  hc_codec_reject why = HC_REJ_COUNT;
  hc_status s = hc_packet_parse(hdr, HC_PACKET_HEADER_SIZE, pay, len, &h, &why);
  fz_check_reject(s, why);
  if (s != HC_OK ||
      (h.type != HC_MSG_SILHOUETTE && h.type != HC_MSG_SILHOUETTE_SHADOW))
    return;
  fz_check(h.width >= 1 && h.height >= 1, "parse let a silhouette of no size");
  if ((uint64_t)h.width * h.height > FZ_MAX_PIXELS)
    return;
  hc_image d = {0};
  s = hc_silhouette_decode_packet(fz_coder(), &h, pay, &d, &why);
  fz_check_reject(s, why);
  fz_check((s == HC_OK) == (d.data != NULL), "image left after a failure");
  hc_image_release(&d);
}

static void fz_resealed(const uint8_t *data, size_t size) {
  uint8_t hdr[HC_PACKET_HEADER_SIZE];
  memcpy(hdr, data, sizeof hdr);
  hc_packet_header h;
  memset(&h, 0, sizeof h);
  h.version = (uint16_t)(hdr[4] | hdr[5] << 8);
  h.type = hdr[6];
  h.codec = hdr[7];
  h.camera = (uint16_t)(hdr[8] | hdr[9] << 8);
  h.flags = (uint16_t)(hdr[10] | hdr[11] << 8);
  h.width = (uint32_t)(hdr[32] | hdr[33] << 8) | (uint32_t)hdr[34] << 16;
  h.height = (uint32_t)(hdr[36] | hdr[37] << 8) | (uint32_t)hdr[38] << 16;
  const uint8_t *pay = data + sizeof hdr;
  size_t len = size - sizeof hdr;
  h.payload_len = (uint32_t)len;
  h.payload_crc = hc_crc32c(0, pay, len);
  hc_packet_write(&h, hdr);
  fz_message(hdr, pay, len);
}

/* Decoded masks hold only the labels of their levels. */
static void fz_check_labels(const hc_image *m, hc_sil_levels lv) {
  for (size_t i = 0; i < (size_t)m->width * (size_t)m->height; i++) {
    uint8_t v = m->data[i];
    fz_check(v == HC_BG || v == HC_FG || (lv == HC_SIL_SHADOW && v == 50),
             "decoded label outside the levels");
  }
}

/* encode(m) then decode must give m (m already holds only coded labels). */
static void fz_roundtrip(const hc_image *m, hc_sil_levels lv,
                         const hc_image *want) {
  size_t cap = hc_silhouette_bound(m->width, m->height, lv), len;
  uint8_t *buf = malloc(cap);
  fz_check(buf != NULL, "out of memory");
  fz_check(hc_silhouette_encode(fz_coder(), m, lv, buf, cap, &len) == HC_OK,
           "encode failed");
  hc_image d = {0};
  hc_codec_reject why;
  fz_check(hc_silhouette_decode(fz_coder(), buf, len, m->width, m->height, lv,
                                &d, &why) == HC_OK,
           "decode of an encoded mask failed");
  fz_check(memcmp(d.data, want->data, (size_t)m->width * m->height) == 0,
           "round trip changed the mask");
  hc_image_release(&d);
  free(buf);
}

static void fz_symbols(const uint8_t *data, size_t size) {
  int w = 1 + data[0] % 64, h = 1 + (data[1] & 0x3F);
  hc_sil_levels lv = data[1] & 0x40 ? HC_SIL_SHADOW : HC_SIL_BINARY;
  size_t cap = ZSTD_compressBound(size - 2);
  uint8_t *buf = malloc(cap);
  fz_check(buf != NULL, "out of memory");
  size_t len = ZSTD_compress(buf, cap, data + 2, size - 2, 1);
  fz_check(!ZSTD_isError(len), "zstd compress failed");
  hc_image d = {0};
  hc_codec_reject why = HC_REJ_COUNT;
  hc_status s = hc_silhouette_decode(fz_coder(), buf, len, w, h, lv, &d, &why);
  fz_check_reject(s, why);
  if (s == HC_OK) {
    fz_check_labels(&d, lv);
    fz_roundtrip(&d, lv, &d);
  }
  hc_image_release(&d);
  free(buf);
}

static void fz_mask(const uint8_t *data, size_t size) {
  int w = 1 + data[0] % 64, h = 1 + (data[1] & 0x3F);
  hc_sil_levels lv = data[1] & 0x40 ? HC_SIL_SHADOW : HC_SIL_BINARY;
  static const uint8_t labels[4] = {HC_BG, HC_SHADOW, HC_FG, 128};
  hc_image m, want;
  if (hc_image_new(&m, w, h, 1) != HC_OK || hc_image_new(&want, w, h, 1))
    abort();
  for (size_t i = 0; i < (size_t)w * h; i++) {
    uint8_t v = size > 2 ? labels[data[2 + i % (size - 2)] & 3] : HC_BG;
    m.data[i] = v;
    want.data[i] =
        v == HC_FG || (v == HC_SHADOW && lv == HC_SIL_SHADOW) ? v : HC_BG;
  }
  fz_roundtrip(&m, lv, &want);
  hc_image_release(&m);
  hc_image_release(&want);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  if (size < 1)
    return 0;
  uint8_t mode = data[0] & 3;
  data++;
  size--;
  if (mode == 0 && size >= HC_PACKET_HEADER_SIZE)
    fz_message(data, data + HC_PACKET_HEADER_SIZE,
               size - HC_PACKET_HEADER_SIZE);
  else if (mode == 1 && size >= HC_PACKET_HEADER_SIZE)
    fz_resealed(data, size);
  else if (mode == 2 && size >= 2)
    fz_symbols(data, size);
  else if (mode == 3 && size >= 2)
    fz_mask(data, size);
  return 0;
}
