#include "packet.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "../core/image.h"
#include "crc32c.h"
#include "silhouette.h"
#include "../core/le.h"

#define HC_PACKET_CRC_SPAN 44 /* header bytes covered by the header CRC */

static const struct {
  const char *name;
  hc_status status;
} reasons[HC_REJ_COUNT] = {
    [HC_REJ_NONE] = {"ok", HC_OK},
    [HC_REJ_HEADER_SIZE] = {"header size", HC_E_SIZE},
    [HC_REJ_MAGIC] = {"bad magic", HC_E_FORMAT},
    [HC_REJ_VERSION] = {"unsupported version", HC_E_UNSUPPORTED},
    [HC_REJ_HEADER_CRC] = {"header CRC mismatch", HC_E_FORMAT},
    [HC_REJ_TYPE] = {"unknown message type", HC_E_FORMAT},
    [HC_REJ_CODEC] = {"unknown codec", HC_E_FORMAT},
    [HC_REJ_TYPE_CODEC] = {"codec does not fit type", HC_E_FORMAT},
    [HC_REJ_FLAGS] = {"reserved flags set", HC_E_FORMAT},
    [HC_REJ_CAMERA] = {"camera id out of range", HC_E_FORMAT},
    [HC_REJ_WIDTH] = {"width out of range", HC_E_SIZE},
    [HC_REJ_HEIGHT] = {"height out of range", HC_E_SIZE},
    [HC_REJ_PAYLOAD_EMPTY] = {"empty payload", HC_E_SIZE},
    [HC_REJ_PAYLOAD_BOUND] = {"payload too long", HC_E_SIZE},
    [HC_REJ_PAYLOAD_LENGTH] = {"payload length mismatch", HC_E_SIZE},
    [HC_REJ_PAYLOAD_CRC] = {"payload CRC mismatch", HC_E_FORMAT},
    [HC_REJ_DIMENSIONS] = {"mask size out of range", HC_E_SIZE},
    [HC_REJ_ZSTD] = {"corrupt zstd data", HC_E_FORMAT},
    [HC_REJ_TRAILING] = {"trailing bytes", HC_E_FORMAT},
    [HC_REJ_SYMBOL] = {"unknown row symbol", HC_E_FORMAT},
    [HC_REJ_VARINT] = {"varint too long", HC_E_FORMAT},
    [HC_REJ_REFERENCE] = {"reference beyond row above", HC_E_FORMAT},
    [HC_REJ_RUN_ORDER] = {"runs out of order", HC_E_FORMAT},
    [HC_REJ_RUN_BOUNDS] = {"row longer than width", HC_E_SIZE},
    [HC_REJ_RUN_OPEN] = {"unclosed run", HC_E_FORMAT},
    [HC_REJ_SHORT] = {"fewer than width x height pixels", HC_E_SIZE},
    [HC_REJ_LONG] = {"more than width x height pixels", HC_E_SIZE},
    [HC_REJ_OVERLAP] = {"foreground and shadow overlap", HC_E_FORMAT},
};

const char *hc_codec_reject_name(hc_codec_reject r) {
  if ((unsigned)r >= HC_REJ_COUNT)
    return "unknown reason";
  return reasons[r].name;
}

hc_status hc_codec_reject_status(hc_codec_reject r) {
  if ((unsigned)r >= HC_REJ_COUNT)
    return HC_E_FORMAT;
  return reasons[r].status;
}

hc_status hc_codec_fail(hc_codec_reject *why, hc_codec_reject r,
                        const char *fmt, ...) {
  char detail[512];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(detail, sizeof detail, fmt, ap);
  va_end(ap);
  if (why)
    *why = r;
  return hc_fail(hc_codec_reject_status(r), "%s: %s", hc_codec_reject_name(r),
                 detail);
}

void hc_packet_header_init(hc_packet_header *h, hc_msg_type type,
                           uint16_t camera, uint64_t sequence,
                           uint64_t timestamp_ns, uint32_t width,
                           uint32_t height) {
  memset(h, 0, sizeof *h);
  h->version = HC_PACKET_VERSION;
  h->type = (uint8_t)type;
  h->codec = type == HC_MSG_JPEG     ? HC_CODEC_JPEG
             : type == HC_MSG_STATUS ? HC_CODEC_TEXT
                                     : HC_CODEC_SIL_ROWZ;
  h->camera = camera;
  h->sequence = sequence;
  h->timestamp_ns = timestamp_ns;
  h->width = width;
  h->height = height;
}

void hc_packet_write(const hc_packet_header *h,
                     uint8_t out[HC_PACKET_HEADER_SIZE]) {
  hc_put32(out + 0, HC_PACKET_MAGIC);
  hc_put16(out + 4, h->version);
  out[6] = h->type;
  out[7] = h->codec;
  hc_put16(out + 8, h->camera);
  hc_put16(out + 10, h->flags);
  hc_put32(out + 12, h->payload_len);
  hc_put64(out + 16, h->sequence);
  hc_put64(out + 24, h->timestamp_ns);
  hc_put32(out + 32, h->width);
  hc_put32(out + 36, h->height);
  hc_put32(out + 40, h->payload_crc);
  hc_put32(out + 44, hc_crc32c(0, out, HC_PACKET_CRC_SPAN));
}

static void packet_read(const uint8_t *p, hc_packet_header *h) {
  h->version = hc_get16(p + 4);
  h->type = p[6];
  h->codec = p[7];
  h->camera = hc_get16(p + 8);
  h->flags = hc_get16(p + 10);
  h->payload_len = hc_get32(p + 12);
  h->sequence = hc_get64(p + 16);
  h->timestamp_ns = hc_get64(p + 24);
  h->width = hc_get32(p + 32);
  h->height = hc_get32(p + 36);
  h->payload_crc = hc_get32(p + 40);
}

/* ---- field checks ------------------------------------------------------ */

static hc_status check_type_codec(const hc_packet_header *h,
                                  hc_codec_reject *why) {
  if (h->type < HC_MSG_SILHOUETTE || h->type > HC_MSG_STATUS)
    return hc_codec_fail(why, HC_REJ_TYPE, "message type %u", h->type);
  if (h->codec < HC_CODEC_SIL_ROWZ || h->codec > HC_CODEC_TEXT)
    return hc_codec_fail(why, HC_REJ_CODEC, "codec %u", h->codec);
  int want = h->type == HC_MSG_JPEG     ? HC_CODEC_JPEG
             : h->type == HC_MSG_STATUS ? HC_CODEC_TEXT
                                        : HC_CODEC_SIL_ROWZ;
  if (h->codec != want)
    return hc_codec_fail(why, HC_REJ_TYPE_CODEC,
                         "codec %u for message type %u (expected %d)", h->codec,
                         h->type, want);
  return HC_OK;
}

/* Images are 1..HC_IMAGE_MAX_SIDE per side; a status message has none. */
static hc_status check_size(const hc_packet_header *h, hc_codec_reject *why) {
  uint32_t lo = 1, hi = HC_IMAGE_MAX_SIDE;
  if (h->type == HC_MSG_STATUS)
    lo = hi = 0;
  if (h->width < lo || h->width > hi)
    return hc_codec_fail(why, HC_REJ_WIDTH,
                         "width %u for message type %u (allowed %u..%u)",
                         h->width, h->type, lo, hi);
  if (h->height < lo || h->height > hi)
    return hc_codec_fail(why, HC_REJ_HEIGHT,
                         "height %u for message type %u (allowed %u..%u)",
                         h->height, h->type, lo, hi);
  return HC_OK;
}

/* Largest payload the type (and for silhouettes the size) allows. */
static size_t payload_bound(const hc_packet_header *h) {
  switch (h->type) {
  case HC_MSG_JPEG:
    return HC_PACKET_MAX_JPEG;
  case HC_MSG_STATUS:
    return HC_PACKET_MAX_STATUS;
  default: {
    size_t b = hc_silhouette_bound(
        (int)h->width, (int)h->height,
        h->type == HC_MSG_SILHOUETTE ? HC_SIL_BINARY : HC_SIL_SHADOW);
    return b < HC_PACKET_MAX_SILHOUETTE ? b : HC_PACKET_MAX_SILHOUETTE;
  }
  }
}

static hc_status check_payload(const hc_packet_header *h, const void *payload,
                               size_t len, hc_codec_reject *why) {
  if (h->payload_len == 0)
    return hc_codec_fail(why, HC_REJ_PAYLOAD_EMPTY, "payload length 0");
  size_t bound = payload_bound(h);
  if (h->payload_len > bound)
    return hc_codec_fail(why, HC_REJ_PAYLOAD_BOUND,
                         "payload of %u bytes, at most %zu for type %u %ux%u",
                         h->payload_len, bound, h->type, h->width, h->height);
  if (!payload || len != h->payload_len)
    return hc_codec_fail(why, HC_REJ_PAYLOAD_LENGTH,
                         "header says %u payload bytes, frame has %zu",
                         h->payload_len, payload ? len : 0);
  uint32_t crc = hc_crc32c(0, payload, len);
  if (crc != h->payload_crc)
    return hc_codec_fail(why, HC_REJ_PAYLOAD_CRC,
                         "payload CRC %08x, header says %08x", crc,
                         h->payload_crc);
  return HC_OK;
}

/* Every field of a decoded header, then the payload against it. */
static hc_status check_fields(const hc_packet_header *h, const void *payload,
                              size_t len, hc_codec_reject *why) {
  if (h->version != HC_PACKET_VERSION)
    return hc_codec_fail(why, HC_REJ_VERSION, "version %u, this build reads %d",
                         h->version, HC_PACKET_VERSION);
  HC_TRY(check_type_codec(h, why));
  if (h->flags != 0)
    return hc_codec_fail(why, HC_REJ_FLAGS, "flags %04x", h->flags);
  if (h->camera >= HC_PACKET_MAX_CAMERAS)
    return hc_codec_fail(why, HC_REJ_CAMERA, "camera %u (at most %d)",
                         h->camera, HC_PACKET_MAX_CAMERAS - 1);
  HC_TRY(check_size(h, why));
  return check_payload(h, payload, len, why);
}

hc_status hc_packet_parse(const void *hdr, size_t hdr_len, const void *payload,
                          size_t payload_len, hc_packet_header *out,
                          hc_codec_reject *why) {
  if (why)
    *why = HC_REJ_NONE;
  if (!hdr || hdr_len != HC_PACKET_HEADER_SIZE)
    return hc_codec_fail(why, HC_REJ_HEADER_SIZE,
                         "header of %zu bytes, "
                         "expected %d",
                         hdr ? hdr_len : 0, HC_PACKET_HEADER_SIZE);
  const uint8_t *p = hdr;
  uint32_t magic = hc_get32(p);
  if (magic != HC_PACKET_MAGIC)
    return hc_codec_fail(why, HC_REJ_MAGIC, "magic %08x", magic);
  /* The version is read before the CRC: another version may lay the
   * header out differently, and deserves its own reason. */
  uint16_t version = hc_get16(p + 4);
  if (version != HC_PACKET_VERSION)
    return hc_codec_fail(why, HC_REJ_VERSION, "version %u, this build reads %d",
                         version, HC_PACKET_VERSION);
  uint32_t crc = hc_crc32c(0, p, HC_PACKET_CRC_SPAN), want = hc_get32(p + 44);
  if (crc != want)
    return hc_codec_fail(why, HC_REJ_HEADER_CRC, "header CRC %08x, stored %08x",
                         crc, want);
  hc_packet_header h;
  packet_read(p, &h);
  HC_TRY(check_fields(&h, payload, payload_len, why));
  if (out)
    *out = h;
  return HC_OK;
}

hc_status hc_packet_encode(hc_packet_header *h, const void *payload,
                           size_t payload_len,
                           uint8_t out[HC_PACKET_HEADER_SIZE],
                           hc_codec_reject *why) {
  if (why)
    *why = HC_REJ_NONE;
  if (payload_len > UINT32_MAX)
    return hc_codec_fail(why, HC_REJ_PAYLOAD_BOUND, "payload of %zu bytes",
                         payload_len);
  h->payload_len = (uint32_t)payload_len;
  h->payload_crc = payload ? hc_crc32c(0, payload, payload_len) : 0;
  HC_TRY(check_fields(h, payload, payload_len, why));
  hc_packet_write(h, out);
  return HC_OK;
}
