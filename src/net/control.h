/* Control channel from the host to the nodes: the host binds a PUB socket
 * (hullcast-fuse --control), every node connects a SUB socket
 * (hullcast-node --control) and acts on the messages meant for its camera.
 * CURVE as on the data path: the host is the server with its key pair and
 * the allowed node keys, a node the client with the host's public key.
 *
 * A control message is one frame of HC_CONTROL_SIZE little-endian bytes:
 *   0  u32 magic "HCCT"        12 u32 request id (host counter, for logs)
 *   4  u16 version (1)         16 u64 frame sequence
 *   6  u8  type                24 u32 CRC-32C of bytes 0..23
 *   7  u8  flags (0)
 *   8  u16 camera (HC_CONTROL_ALL_CAMERAS: every node)
 *  10  u16 reserved (0)
 * The node validates every field before it acts and counts what it
 * refuses; a refused message changes nothing.
 *
 * HC_CTL_JPEG: "send the colour frame of this camera for this sequence, or
 * the next one": the node answers with an HC_MSG_JPEG packet of the first
 * frame it still holds (or captures next) whose sequence is >= S. */
#ifndef HC_NET_CONTROL_H
#define HC_NET_CONTROL_H

#include <stddef.h>
#include <stdint.h>

#include "../core/status.h"

#define HC_CONTROL_MAGIC 0x54434348u /* "HCCT" read as a little-endian u32 */
#define HC_CONTROL_VERSION 1
#define HC_CONTROL_SIZE 28
#define HC_CONTROL_ALL_CAMERAS 0xFFFFu

typedef enum hc_control_type {
  HC_CTL_JPEG = 1, /* colour frame request */
} hc_control_type;

typedef struct hc_control_msg {
  uint8_t type;    /* hc_control_type */
  uint16_t camera; /* 0 .. HC_PACKET_MAX_CAMERAS - 1 or ALL_CAMERAS */
  uint32_t id;
  uint64_t sequence;
} hc_control_msg;

typedef enum hc_control_reject {
  HC_CTL_REJ_NONE = 0,
  HC_CTL_REJ_PARTS,    /* not exactly one frame */
  HC_CTL_REJ_SIZE,     /* frame is not HC_CONTROL_SIZE bytes */
  HC_CTL_REJ_MAGIC,    /* not a control message */
  HC_CTL_REJ_VERSION,  /* another format version */
  HC_CTL_REJ_CRC,      /* damaged */
  HC_CTL_REJ_TYPE,     /* unknown type */
  HC_CTL_REJ_RESERVED, /* flags or reserved bits set */
  HC_CTL_REJ_CAMERA,   /* camera out of range */
  HC_CTL_REJ_COUNT
} hc_control_reject;

const char *hc_control_reject_name(hc_control_reject r);

/* Checks m as a node would and serialises it. */
hc_status hc_control_encode(const hc_control_msg *m,
                            uint8_t out[HC_CONTROL_SIZE]);
/* Validates one received frame field by field (order of the enum) and
 * fills *m only when all pass; why (may be NULL) gets the reason. */
hc_status hc_control_decode(const void *buf, size_t len, hc_control_msg *m,
                            hc_control_reject *why);

/* ---- host side: the publisher ---------------------------------------- */

typedef struct hc_control_pub_options {
  const char *endpoint;     /* tcp://HOST:PORT to bind; port 0 picks */
  const char *server_keys;  /* host key pair file: enables CURVE */
  const char *allowed_keys; /* node public keys (required with CURVE) */
} hc_control_pub_options;

typedef struct hc_control_pub hc_control_pub;

hc_status hc_control_pub_new(hc_control_pub **out,
                             const hc_control_pub_options *opt);
void hc_control_pub_free(hc_control_pub *p);
const char *hc_control_pub_endpoint(const hc_control_pub *p);
/* Asks camera (-1: every camera) for the colour frame of sequence seq or
 * the next one. Never waits: a node that is not connected misses it. The
 * library call the reconstruction uses to get texture frames. */
hc_status hc_control_request_jpeg(hc_control_pub *p, int camera, uint64_t seq);
/* Messages published; CURVE handshakes refused. */
uint64_t hc_control_pub_sent(const hc_control_pub *p);
uint64_t hc_control_pub_refused(const hc_control_pub *p);

/* ---- node side: the subscriber --------------------------------------- */

typedef struct hc_control_sub_options {
  const char *endpoint;    /* the host's --control endpoint */
  const char *server_key;  /* host public key file: enables CURVE */
  const char *client_keys; /* this node's key pair file */
} hc_control_sub_options;

typedef struct hc_control_sub hc_control_sub;

hc_status hc_control_sub_new(hc_control_sub **out,
                             const hc_control_sub_options *opt);
void hc_control_sub_free(hc_control_sub *s);
/* Waits up to timeout_ms for one message. *got = 1 with a valid message
 * in *m; a refused message is counted (see below), sets *why and returns
 * HC_OK with *got = 0, as do a timeout and a signal. */
hc_status hc_control_sub_recv(hc_control_sub *s, int timeout_ms,
                              hc_control_msg *m, int *got,
                              hc_control_reject *why);
/* Messages accepted, and refused by reason (index hc_control_reject). */
uint64_t hc_control_sub_accepted(const hc_control_sub *s);
uint64_t hc_control_sub_refused(const hc_control_sub *s, int reason);
uint64_t hc_control_sub_refused_total(const hc_control_sub *s);

#endif
