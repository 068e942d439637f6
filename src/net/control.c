#define _GNU_SOURCE
#include "control.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <zmq.h>

#include "../codec/crc32c.h"
#include "../codec/packet.h"
#include "transport.h"
#include "../core/le.h"

/* ---- codec ------------------------------------------------------------ */

static const char *const reject_names[HC_CTL_REJ_COUNT] = {
    "none",         "not one frame",     "wrong size",
    "bad magic",    "other version",     "CRC mismatch",
    "unknown type", "reserved bits set", "camera out of range"};

const char *hc_control_reject_name(hc_control_reject r) {
  return (int)r >= 0 && r < HC_CTL_REJ_COUNT ? reject_names[r]
                                             : "unknown reason";
}

static hc_status reject(hc_control_reject *why, hc_control_reject r) {
  if (why)
    *why = r;
  return hc_fail(HC_E_FORMAT, "control message: %s", hc_control_reject_name(r));
}

static int camera_ok(unsigned camera) {
  return camera < HC_PACKET_MAX_CAMERAS || camera == HC_CONTROL_ALL_CAMERAS;
}

hc_status hc_control_encode(const hc_control_msg *m,
                            uint8_t out[HC_CONTROL_SIZE]) {
  if (m->type != HC_CTL_JPEG)
    return reject(NULL, HC_CTL_REJ_TYPE);
  if (!camera_ok(m->camera))
    return reject(NULL, HC_CTL_REJ_CAMERA);
  memset(out, 0, HC_CONTROL_SIZE);
  hc_put32(out, HC_CONTROL_MAGIC);
  hc_put16(out + 4, HC_CONTROL_VERSION);
  out[6] = m->type;
  hc_put16(out + 8, m->camera);
  hc_put32(out + 12, m->id);
  hc_put64(out + 16, m->sequence);
  hc_put32(out + 24, hc_crc32c(0, out, 24));
  return HC_OK;
}

hc_status hc_control_decode(const void *buf, size_t len, hc_control_msg *m,
                            hc_control_reject *why) {
  const uint8_t *p = buf;
  if (why)
    *why = HC_CTL_REJ_NONE;
  if (len != HC_CONTROL_SIZE)
    return reject(why, HC_CTL_REJ_SIZE);
  if (hc_get32(p) != HC_CONTROL_MAGIC)
    return reject(why, HC_CTL_REJ_MAGIC);
  if (hc_get16(p + 4) != HC_CONTROL_VERSION)
    return reject(why, HC_CTL_REJ_VERSION);
  if (hc_get32(p + 24) != hc_crc32c(0, p, 24))
    return reject(why, HC_CTL_REJ_CRC);
  if (p[6] != HC_CTL_JPEG)
    return reject(why, HC_CTL_REJ_TYPE);
  if (p[7] || hc_get16(p + 10))
    return reject(why, HC_CTL_REJ_RESERVED);
  if (!camera_ok(hc_get16(p + 8)))
    return reject(why, HC_CTL_REJ_CAMERA);
  m->type = p[6];
  m->camera = hc_get16(p + 8);
  m->id = hc_get32(p + 12);
  m->sequence = hc_get64(p + 16);
  return HC_OK;
}

/* ---- publisher -------------------------------------------------------- */

struct hc_control_pub {
  void *sock;
  hc_zap_domain *zap;
  uint32_t next_id;
  uint64_t sent;
  char endpoint[256];
};

static hc_status pub_socket(hc_control_pub *p,
                            const hc_control_pub_options *o) {
  p->sock = zmq_socket(hc_zmq_context(), ZMQ_PUB);
  if (!p->sock)
    return hc_zmq_fail("PUB socket");
  /* Requests are small and rare; a node away long enough to fill this
   * misses them rather than the host holding them. */
  HC_TRY(hc_zmq_setopt_int(p->sock, ZMQ_SNDHWM, 1000, "SNDHWM"));
  HC_TRY(hc_zmq_setopt_int(p->sock, ZMQ_LINGER, 0, "LINGER"));
  if (o->server_keys)
    HC_TRY(hc_curve_server(p->sock, o->server_keys, o->allowed_keys, &p->zap));
  return hc_zmq_bind(p->sock, o->endpoint, p->endpoint, sizeof p->endpoint);
}

hc_status hc_control_pub_new(hc_control_pub **out,
                             const hc_control_pub_options *opt) {
  *out = NULL;
  if (!opt->endpoint)
    return hc_fail(HC_E_INVAL, "control: no endpoint");
  hc_control_pub *p = calloc(1, sizeof *p);
  if (!p)
    return hc_fail(HC_E_NOMEM, "control publisher");
  hc_status s = pub_socket(p, opt);
  if (s != HC_OK) {
    hc_control_pub_free(p);
    return s;
  }
  *out = p;
  return HC_OK;
}

void hc_control_pub_free(hc_control_pub *p) {
  if (!p)
    return;
  if (p->sock)
    zmq_close(p->sock);
  hc_zap_domain_free(p->zap);
  free(p);
}

const char *hc_control_pub_endpoint(const hc_control_pub *p) {
  return p->endpoint;
}

hc_status hc_control_request_jpeg(hc_control_pub *p, int camera, uint64_t seq) {
  if (camera < -1 || camera >= HC_PACKET_MAX_CAMERAS)
    return hc_fail(HC_E_INVAL, "control: camera %d out of -1..%d", camera,
                   HC_PACKET_MAX_CAMERAS - 1);
  hc_control_msg m = {HC_CTL_JPEG,
                      camera < 0 ? HC_CONTROL_ALL_CAMERAS : (uint16_t)camera,
                      ++p->next_id, seq};
  uint8_t b[HC_CONTROL_SIZE];
  HC_TRY(hc_control_encode(&m, b));
  /* PUB never blocks: past the HWM ZeroMQ drops the message. */
  if (zmq_send(p->sock, b, sizeof b, ZMQ_DONTWAIT) < 0 && zmq_errno() != EAGAIN)
    return hc_zmq_fail("control send");
  p->sent++;
  return HC_OK;
}

uint64_t hc_control_pub_sent(const hc_control_pub *p) { return p->sent; }
uint64_t hc_control_pub_refused(const hc_control_pub *p) {
  return p->zap ? hc_zap_domain_refused(p->zap) : 0;
}

/* ---- subscriber ------------------------------------------------------- */

struct hc_control_sub {
  void *sock;
  uint64_t accepted;
  uint64_t refused[HC_CTL_REJ_COUNT];
};

static hc_status sub_socket(hc_control_sub *s,
                            const hc_control_sub_options *o) {
  s->sock = zmq_socket(hc_zmq_context(), ZMQ_SUB);
  if (!s->sock)
    return hc_zmq_fail("SUB socket");
  HC_TRY(hc_zmq_setopt_int(s->sock, ZMQ_LINGER, 0, "LINGER"));
  HC_TRY(hc_zmq_setopt_int(s->sock, ZMQ_RECONNECT_IVL, 100, "RECONNECT_IVL"));
  HC_TRY(hc_zmq_setopt_int(s->sock, ZMQ_RECONNECT_IVL_MAX, 2000,
                           "RECONNECT_IVL_MAX"));
  /* Everything: the camera field is checked after validation, so a bad
   * message is counted rather than filtered away unseen. */
  if (zmq_setsockopt(s->sock, ZMQ_SUBSCRIBE, "", 0) != 0)
    return hc_zmq_fail("SUBSCRIBE");
  if (o->server_key)
    HC_TRY(hc_curve_client(s->sock, o->server_key, o->client_keys));
  if (zmq_connect(s->sock, o->endpoint) != 0)
    return hc_fail(HC_E_INVAL, "connect %s: %s", o->endpoint,
                   zmq_strerror(zmq_errno()));
  return HC_OK;
}

hc_status hc_control_sub_new(hc_control_sub **out,
                             const hc_control_sub_options *opt) {
  *out = NULL;
  if (!opt->endpoint)
    return hc_fail(HC_E_INVAL, "control: no endpoint");
  hc_control_sub *s = calloc(1, sizeof *s);
  if (!s)
    return hc_fail(HC_E_NOMEM, "control subscriber");
  hc_status st = sub_socket(s, opt);
  if (st != HC_OK) {
    hc_control_sub_free(s);
    return st;
  }
  *out = s;
  return HC_OK;
}

void hc_control_sub_free(hc_control_sub *s) {
  if (!s)
    return;
  if (s->sock)
    zmq_close(s->sock);
  free(s);
}

/* Receives every frame of one message; the first is kept in *first. */
static int recv_all(void *sock, zmq_msg_t *first) {
  int parts = 0;
  for (int more = 1; more; parts++) {
    zmq_msg_t tmp;
    zmq_msg_init(&tmp);
    zmq_msg_t *dst = parts ? &tmp : first;
    if (zmq_msg_recv(dst, sock, 0) < 0) {
      zmq_msg_close(&tmp);
      return parts ? parts : -1;
    }
    more = zmq_msg_more(dst);
    zmq_msg_close(&tmp);
  }
  return parts;
}

hc_status hc_control_sub_recv(hc_control_sub *s, int timeout_ms,
                              hc_control_msg *m, int *got,
                              hc_control_reject *why) {
  *got = 0;
  *why = HC_CTL_REJ_NONE;
  zmq_pollitem_t it = {s->sock, 0, ZMQ_POLLIN, 0};
  int n = zmq_poll(&it, 1, timeout_ms);
  if (n < 0 && zmq_errno() != EINTR)
    return hc_zmq_fail("control poll");
  if (n <= 0)
    return HC_OK;
  zmq_msg_t f;
  zmq_msg_init(&f);
  int parts = recv_all(s->sock, &f);
  if (parts < 0) {
    zmq_msg_close(&f);
    return zmq_errno() == EINTR || zmq_errno() == EAGAIN
               ? HC_OK
               : hc_zmq_fail("control");
  }
  if (parts != 1)
    *why = HC_CTL_REJ_PARTS;
  else if (hc_control_decode(zmq_msg_data(&f), zmq_msg_size(&f), m, why) ==
           HC_OK)
    *got = 1;
  zmq_msg_close(&f);
  if (*got)
    s->accepted++;
  else
    s->refused[*why]++;
  return HC_OK;
}

uint64_t hc_control_sub_accepted(const hc_control_sub *s) {
  return s->accepted;
}
uint64_t hc_control_sub_refused(const hc_control_sub *s, int reason) {
  return reason > 0 && reason < HC_CTL_REJ_COUNT ? s->refused[reason] : 0;
}
uint64_t hc_control_sub_refused_total(const hc_control_sub *s) {
  uint64_t t = 0;
  for (int r = 1; r < HC_CTL_REJ_COUNT; r++)
    t += s->refused[r];
  return t;
}
