/* The packet format (DESIGN.md "Packet and transport"): one message is a
 * fixed-size little-endian header frame plus a payload frame. The receiver
 * checks every header field, the payload length and its CRC-32C before it
 * allocates or decodes anything; every rejection has its own reason.
 *
 * Header layout, HC_PACKET_HEADER_SIZE bytes, all little-endian:
 *   0  u32 magic "HCPK"        24 u64 capture timestamp (ns)
 *   4  u16 version (1)         32 u32 width  (pixels; 0 for status)
 *   6  u8  message type        36 u32 height (pixels; 0 for status)
 *   7  u8  codec               40 u32 CRC-32C of the payload
 *   8  u16 camera id           44 u32 CRC-32C of header bytes 0..43
 *  10  u16 flags (0)
 *  12  u32 payload length
 *  16  u64 frame sequence (trigger count)
 * The header CRC is an addition to DESIGN.md's list: without it a flipped
 * bit in the sequence or timestamp (any value is plausible) would pass. */
#ifndef HC_CODEC_PACKET_H
#define HC_CODEC_PACKET_H

#include <stddef.h>
#include <stdint.h>

#include "../core/status.h"

#define HC_PACKET_MAGIC 0x4B504348u /* "HCPK" read as a little-endian u32 */
#define HC_PACKET_VERSION 1
#define HC_PACKET_HEADER_SIZE 48
/* Camera ids are 0 .. HC_PACKET_MAX_CAMERAS - 1 (a studio has 13). */
#define HC_PACKET_MAX_CAMERAS 256

/* One flag per camera id, for things said once per camera. */
typedef uint8_t hc_camera_flags[HC_PACKET_MAX_CAMERAS / 8];

/* Sets camera's flag; 1 when it was not set before (say it now), 0 when
 * it was or the id is out of range. */
static inline int hc_camera_flag_first(hc_camera_flags f, unsigned camera) {
  if (camera >= HC_PACKET_MAX_CAMERAS)
    return 0;
  uint8_t bit = (uint8_t)(1u << (camera & 7));
  int first = !(f[camera >> 3] & bit);
  f[camera >> 3] |= bit;
  return first;
}
/* Payload caps per type; silhouettes are further bounded by their size. */
#define HC_PACKET_MAX_SILHOUETTE (16u << 20)
#define HC_PACKET_MAX_JPEG (32u << 20)
#define HC_PACKET_MAX_STATUS (64u << 10)

typedef enum hc_msg_type {
  HC_MSG_SILHOUETTE = 1,        /* binary mask, 0/255 */
  HC_MSG_SILHOUETTE_SHADOW = 2, /* mask with shadow labels, 0/50/255 */
  HC_MSG_JPEG = 3,              /* colour frame */
  HC_MSG_STATUS = 4,            /* node status text (fps, times, drops) */
} hc_msg_type;

typedef enum hc_codec_id {
  HC_CODEC_SIL_ROWZ = 1, /* silhouette.h: row-predictive symbols + zstd */
  HC_CODEC_JPEG = 2,
  HC_CODEC_TEXT = 3, /* UTF-8 text */
} hc_codec_id;

/* Why a packet or a silhouette payload was refused. */
typedef enum hc_codec_reject {
  HC_REJ_NONE = 0,
  /* header */
  HC_REJ_HEADER_SIZE,    /* header frame is not HC_PACKET_HEADER_SIZE bytes */
  HC_REJ_MAGIC,          /* not a hullcast packet */
  HC_REJ_VERSION,        /* another format version */
  HC_REJ_HEADER_CRC,     /* header bytes damaged */
  HC_REJ_TYPE,           /* unknown message type */
  HC_REJ_CODEC,          /* unknown codec */
  HC_REJ_TYPE_CODEC,     /* codec does not carry this message type */
  HC_REJ_FLAGS,          /* reserved flag bits set */
  HC_REJ_CAMERA,         /* camera id out of range */
  HC_REJ_WIDTH,          /* width out of range for the type */
  HC_REJ_HEIGHT,         /* height out of range for the type */
  HC_REJ_PAYLOAD_EMPTY,  /* declared payload length 0 */
  HC_REJ_PAYLOAD_BOUND,  /* declared payload longer than the type allows */
  HC_REJ_PAYLOAD_LENGTH, /* payload frame length differs from the header */
  HC_REJ_PAYLOAD_CRC,    /* payload damaged */
  /* silhouette payload */
  HC_REJ_DIMENSIONS, /* decode asked for a size out of range */
  HC_REJ_ZSTD,       /* not a zstd frame, corrupt or truncated */
  HC_REJ_TRAILING,   /* bytes after the zstd frame */
  HC_REJ_SYMBOL,     /* unknown row symbol */
  HC_REJ_VARINT,     /* run length varint too long */
  HC_REJ_REFERENCE,  /* symbol refers past the row above */
  HC_REJ_RUN_ORDER,  /* run boundaries not increasing */
  HC_REJ_RUN_BOUNDS, /* run beyond the row end: row longer than width */
  HC_REJ_RUN_OPEN,   /* row ends inside an unclosed run */
  HC_REJ_SHORT,      /* data ends before height rows: fewer than w*h pixels */
  HC_REJ_LONG,       /* data beyond height rows: more than w*h pixels */
  HC_REJ_OVERLAP,    /* foreground and shadow runs overlap */
  HC_REJ_COUNT
} hc_codec_reject;

/* Short fixed name of a reason ("payload CRC mismatch"). */
const char *hc_codec_reject_name(hc_codec_reject r);
/* The hc_status a reason is reported with (HC_E_FORMAT, HC_E_SIZE, ...). */
hc_status hc_codec_reject_status(hc_codec_reject r);

typedef struct hc_packet_header {
  uint16_t version;
  uint8_t type;  /* hc_msg_type */
  uint8_t codec; /* hc_codec_id */
  uint16_t camera;
  uint16_t flags;
  uint32_t payload_len;
  uint64_t sequence;
  uint64_t timestamp_ns;
  uint32_t width, height;
  uint32_t payload_crc;
} hc_packet_header;

/* Fills a header for a message type with its codec and current version;
 * payload length and CRC are set by hc_packet_encode. */
void hc_packet_header_init(hc_packet_header *h, hc_msg_type type,
                           uint16_t camera, uint64_t sequence,
                           uint64_t timestamp_ns, uint32_t width,
                           uint32_t height);

/* Serialises every field as given (magic and header CRC added), without
 * checks: for tests and tools that must write bad packets. */
void hc_packet_write(const hc_packet_header *h,
                     uint8_t out[HC_PACKET_HEADER_SIZE]);

/* Sets h's payload length and CRC from the payload, checks the header as a
 * receiver would, and serialises it. why (may be NULL) gets the reason. */
hc_status hc_packet_encode(hc_packet_header *h, const void *payload,
                           size_t payload_len,
                           uint8_t out[HC_PACKET_HEADER_SIZE],
                           hc_codec_reject *why);

/* Validates a received header frame and payload frame, field by field, in
 * the order of the enum above, and fills *out only when all pass. On
 * rejection returns the reason's status with a message and sets *why (may
 * be NULL). Allocates nothing. */
hc_status hc_packet_parse(const void *hdr, size_t hdr_len, const void *payload,
                          size_t payload_len, hc_packet_header *out,
                          hc_codec_reject *why);

/* Records reason r with a detail message; returns its status. */
hc_status hc_codec_fail(hc_codec_reject *why, hc_codec_reject r,
                        const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

#endif
