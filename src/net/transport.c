#define _GNU_SOURCE
#include "transport.h"

#include <errno.h>
#include <fcntl.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include <zmq.h>

/* ---- context ---------------------------------------------------------- */

static void *zctx;
static pthread_mutex_t zctx_lock = PTHREAD_MUTEX_INITIALIZER;

void *hc_zmq_context(void) {
  pthread_mutex_lock(&zctx_lock);
  if (!zctx)
    zctx = zmq_ctx_new();
  void *c = zctx;
  pthread_mutex_unlock(&zctx_lock);
  return c;
}

void hc_zmq_shutdown(void) {
  pthread_mutex_lock(&zctx_lock);
  if (zctx)
    zmq_ctx_term(zctx);
  zctx = NULL;
  pthread_mutex_unlock(&zctx_lock);
}

hc_status hc_zmq_fail(const char *what) {
  return hc_fail(HC_E_IO, "%s: %s", what, zmq_strerror(zmq_errno()));
}

hc_status hc_zmq_setopt_int(void *sock, int opt, int v, const char *what) {
  return zmq_setsockopt(sock, opt, &v, sizeof v) == 0 ? HC_OK
                                                      : hc_zmq_fail(what);
}

hc_status hc_zmq_bind(void *sock, const char *endpoint, char *out, size_t len) {
  if (zmq_bind(sock, endpoint) != 0)
    return hc_fail(HC_E_IO, "bind %s: %s", endpoint, zmq_strerror(zmq_errno()));
  zmq_getsockopt(sock, ZMQ_LAST_ENDPOINT, out, &len);
  return HC_OK;
}

/* tcp://HOST:PORT with a port of 1..65535 (ZeroMQ's "SRC;HOST:PORT" and
 * [IPv6] hosts too): the host part is left to the resolver. */
static int tcp_connect_ok(const char *a) {
  const char *colon = strrchr(a, ':');
  if (!colon || colon == a || colon[-1] == ';' || !colon[1])
    return 0;
  long port = 0;
  for (const char *p = colon + 1; *p; p++) {
    if (*p < '0' || *p > '9' || port > 65535)
      return 0;
    port = port * 10 + (*p - '0');
  }
  return port >= 1 && port <= 65535;
}

hc_status hc_zmq_check_connect(const char *endpoint, const char *what) {
  static const char *const other[] = {"ipc://", "inproc://"};
  if (endpoint && !strncmp(endpoint, "tcp://", 6)) {
    if (tcp_connect_ok(endpoint + 6))
      return HC_OK;
  } else {
    for (size_t i = 0; endpoint && i < sizeof other / sizeof other[0]; i++)
      if (!strncmp(endpoint, other[i], strlen(other[i])) &&
          endpoint[strlen(other[i])])
        return HC_OK;
  }
  return hc_fail(HC_E_INVAL,
                 "%s '%s': expected tcp://HOST:PORT (port 1..65535)", what,
                 endpoint ? endpoint : "");
}

/* ---- key files -------------------------------------------------------- */

static int is_z85(const char *s, size_t n) {
  static const char alpha[] = "0123456789abcdefghijklmnopqrstuvwxyzABCDEFGHIJ"
                              "KLMNOPQRSTUVWXYZ.-:+=^!/*?&<>()[]{}@%$#";
  for (size_t i = 0; i < n; i++)
    if (!s[i] || !strchr(alpha, s[i]))
      return 0;
  return 1;
}

/* Parses "name = KEY" (spaces optional); 1 when the line names `name`. */
static int key_line(const char *line, const char *name, char *out) {
  while (*line == ' ' || *line == '\t')
    line++;
  size_t n = strlen(name);
  if (strncmp(line, name, n) != 0)
    return 0;
  line += n;
  line += strspn(line, " \t");
  if (*line++ != '=')
    return 0; /* "publicity = ..." names another setting */
  /* One '=' only: a key may begin with '=' (it is a Z85 character). */
  line += strspn(line, " \t");
  if (!is_z85(line, HC_Z85_KEY_LEN) || is_z85(line + HC_Z85_KEY_LEN, 1))
    return -1;
  memcpy(out, line, HC_Z85_KEY_LEN);
  out[HC_Z85_KEY_LEN] = '\0';
  return 1;
}

/* A line holding one bare Z85 key (what --gen-key prints), spaces
 * around allowed. */
static int bare_key_line(const char *line, char *out) {
  line += strspn(line, " \t");
  if (!is_z85(line, HC_Z85_KEY_LEN) ||
      line[HC_Z85_KEY_LEN + strspn(line + HC_Z85_KEY_LEN, " \t\r\n")])
    return 0;
  memcpy(out, line, HC_Z85_KEY_LEN);
  out[HC_Z85_KEY_LEN] = '\0';
  return 1;
}

static int blank_line(const char *line) {
  return !line[strspn(line, " \t\r\n")];
}

hc_status hc_curve_read_keys(const char *path, char *public_key,
                             char *secret_key) {
  FILE *f = fopen(path, "r");
  if (!f)
    return hc_fail(HC_E_IO, "%s: %s", path, strerror(errno));
  int have_pub = 0, have_sec = 0, bad = 0, bare = 0, other = 0;
  char line[512], tmp[HC_Z85_KEY_LEN + 1] = {0}, key[HC_Z85_KEY_LEN + 1];
  while (fgets(line, sizeof line, f)) {
    int p = key_line(line, "public", public_key ? public_key : tmp);
    int s = key_line(line, "secret", secret_key ? secret_key : tmp);
    bad |= p < 0 || s < 0;
    have_pub |= p > 0;
    have_sec |= s > 0;
    if (p || s || blank_line(line))
      continue;
    if (bare_key_line(line, key))
      bare++;
    else if (line[strspn(line, " \t")] != '#') /* # comments */
      other++;
  }
  int err = ferror(f);
  fclose(f);
  if (err)
    return hc_fail(HC_E_IO, "%s: read error", path);
  if (bad)
    return hc_fail(HC_E_FORMAT, "%s: a key is not 40 Z85 characters", path);
  /* A public key file may be the bare key alone (--gen-key's output). */
  if (public_key && !secret_key && !have_pub && !have_sec && bare == 1 &&
      !other) {
    memcpy(public_key, key, sizeof key);
    return HC_OK;
  }
  if ((public_key && !have_pub) || (secret_key && !have_sec))
    return hc_fail(HC_E_FORMAT, "%s: no '%s = KEY' line%s", path,
                   public_key && !have_pub ? "public" : "secret",
                   public_key && !secret_key ? " (or a bare public key alone)"
                                             : "");
  return HC_OK;
}

hc_status hc_curve_write_keypair(const char *path, char *public_key) {
  char pub[HC_Z85_KEY_LEN + 1], sec[HC_Z85_KEY_LEN + 1];
  if (zmq_curve_keypair(pub, sec) != 0)
    return hc_zmq_fail("CURVE key pair (libzmq without CURVE?)");
  /* O_EXCL: an existing key (maybe in use, maybe world-readable) is
   * neither overwritten nor reused; the new file is 0600. */
  int fd = open(path, O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
  if (fd < 0 && errno == EEXIST)
    return hc_fail(HC_E_IO,
                   "%s exists: not overwriting a key (remove it "
                   "first to replace it)",
                   path);
  if (fd < 0)
    return hc_fail(HC_E_IO, "%s: %s", path, strerror(errno));
  char text[160];
  int n = snprintf(text, sizeof text, "public = %s\nsecret = %s\n", pub, sec);
  ssize_t w = write(fd, text, (size_t)n);
  int closed = close(fd);
  if (w != n || closed != 0) {
    unlink(path); /* no half-written key left behind */
    return hc_fail(HC_E_IO, "%s: write failed", path);
  }
  if (public_key)
    memcpy(public_key, pub, sizeof pub);
  return HC_OK;
}

/* ---- sender ----------------------------------------------------------- */

typedef struct {
  uint8_t *buf;
  size_t cap, hdr_len, payload_len;
} slot;

struct hc_sender {
  void *sock;
  slot *q;
  int cap, head, depth;
  hc_sender_stats st;
};

hc_status hc_curve_client(void *sock, const char *server_key,
                          const char *client_keys) {
  char server[HC_Z85_KEY_LEN + 1], pub[HC_Z85_KEY_LEN + 1],
      sec[HC_Z85_KEY_LEN + 1];
  if (!client_keys)
    return hc_fail(HC_E_INVAL, "CURVE needs this node's key pair file too");
  HC_TRY(hc_curve_read_keys(server_key, server, NULL));
  HC_TRY(hc_curve_read_keys(client_keys, pub, sec));
  if (zmq_setsockopt(sock, ZMQ_CURVE_SERVERKEY, server, HC_Z85_KEY_LEN) ||
      zmq_setsockopt(sock, ZMQ_CURVE_PUBLICKEY, pub, HC_Z85_KEY_LEN) ||
      zmq_setsockopt(sock, ZMQ_CURVE_SECRETKEY, sec, HC_Z85_KEY_LEN))
    return hc_zmq_fail("CURVE keys");
  return HC_OK;
}

static hc_status sender_socket(hc_sender *s, const hc_sender_options *o) {
  s->sock = zmq_socket(hc_zmq_context(), ZMQ_PUSH);
  if (!s->sock)
    return hc_zmq_fail("PUSH socket");
  HC_TRY(hc_zmq_setopt_int(s->sock, ZMQ_SNDHWM, o->sndhwm ? o->sndhwm : 4,
                           "SNDHWM"));
  HC_TRY(hc_zmq_setopt_int(s->sock, ZMQ_IMMEDIATE, o->immediate >= 0,
                           "IMMEDIATE"));
  HC_TRY(hc_zmq_setopt_int(s->sock, ZMQ_RECONNECT_IVL,
                           o->reconnect_ms ? o->reconnect_ms : 100,
                           "RECONNECT_IVL"));
  HC_TRY(hc_zmq_setopt_int(s->sock, ZMQ_RECONNECT_IVL_MAX,
                           o->reconnect_max_ms ? o->reconnect_max_ms : 2000,
                           "RECONNECT_IVL_MAX"));
  HC_TRY(hc_zmq_setopt_int(s->sock, ZMQ_LINGER, 0, "LINGER"));
  if (o->server_key)
    HC_TRY(hc_curve_client(s->sock, o->server_key, o->client_keys));
  if (zmq_connect(s->sock, o->endpoint) != 0)
    return hc_fail(HC_E_INVAL, "connect %s: %s", o->endpoint,
                   zmq_strerror(zmq_errno()));
  return HC_OK;
}

hc_status hc_sender_new(hc_sender **out, const hc_sender_options *opt) {
  *out = NULL;
  if (!opt->endpoint)
    return hc_fail(HC_E_INVAL, "sender: no endpoint");
  if (opt->queue < 0 || opt->queue > 100000 || opt->sndhwm < 0)
    return hc_fail(HC_E_INVAL, "sender: queue length %d out of 0..100000",
                   opt->queue);
  hc_sender *s = calloc(1, sizeof *s);
  if (!s)
    return hc_fail(HC_E_NOMEM, "sender");
  s->cap = opt->queue ? opt->queue : 8;
  s->q = calloc((size_t)s->cap, sizeof *s->q);
  hc_status st = s->q ? sender_socket(s, opt) : hc_fail(HC_E_NOMEM, "queue");
  if (st != HC_OK) {
    hc_sender_free(s);
    return st;
  }
  s->st.capacity = s->cap;
  *out = s;
  return HC_OK;
}

void hc_sender_free(hc_sender *s) {
  if (!s)
    return;
  if (s->sock)
    zmq_close(s->sock);
  for (int i = 0; s->q && i < s->cap; i++)
    free(s->q[i].buf);
  free(s->q);
  free(s);
}

/* Tries to hand the oldest queued message to ZeroMQ; 1 when taken. */
static int send_one(hc_sender *s) {
  slot *m = &s->q[s->head];
  if (zmq_send(s->sock, m->buf, m->hdr_len, ZMQ_DONTWAIT | ZMQ_SNDMORE) < 0)
    return 0;
  /* Multi-part messages are atomic: once the first frame is taken, the
   * rest is. */
  zmq_send(s->sock, m->buf + m->hdr_len, m->payload_len, ZMQ_DONTWAIT);
  s->head = (s->head + 1) % s->cap;
  s->depth--;
  s->st.sent++;
  return 1;
}

hc_status hc_sender_push(hc_sender *s, const void *hdr, size_t hdr_len,
                         const void *payload, size_t payload_len) {
  if (hdr_len > HC_MESSAGE_MAX_FRAME || payload_len > HC_MESSAGE_MAX_FRAME)
    return hc_fail(
        HC_E_INVAL, "message frame of %zu bytes over the host's limit of %zu",
        hdr_len > payload_len ? hdr_len : payload_len, HC_MESSAGE_MAX_FRAME);
  if (s->depth == s->cap) { /* full: the oldest goes */
    s->head = (s->head + 1) % s->cap;
    s->depth--;
    s->st.dropped++;
  }
  slot *m = &s->q[(s->head + s->depth) % s->cap];
  size_t need = hdr_len + payload_len;
  if (need > m->cap) {
    uint8_t *b = realloc(m->buf, need);
    if (!b)
      return hc_fail(HC_E_NOMEM, "send queue");
    m->buf = b;
    m->cap = need;
  }
  memcpy(m->buf, hdr, hdr_len);
  if (payload_len)
    memcpy(m->buf + hdr_len, payload, payload_len);
  m->hdr_len = hdr_len;
  m->payload_len = payload_len;
  s->depth++;
  s->st.queued++;
  return hc_sender_pump(s, 0);
}

hc_status hc_sender_pump(hc_sender *s, int timeout_ms) {
  while (s->depth && send_one(s))
    ;
  if (!s->depth || timeout_ms <= 0)
    return HC_OK;
  zmq_pollitem_t it = {s->sock, 0, ZMQ_POLLOUT, 0};
  if (zmq_poll(&it, 1, timeout_ms) < 0 && zmq_errno() != EINTR)
    return hc_zmq_fail("poll");
  while (s->depth && send_one(s))
    ;
  return HC_OK;
}

int hc_sender_drain(hc_sender *s, int timeout_ms) {
  struct timespec t0, t;
  clock_gettime(CLOCK_MONOTONIC, &t0);
  for (;;) {
    hc_sender_pump(s, 10);
    clock_gettime(CLOCK_MONOTONIC, &t);
    long ms =
        (t.tv_sec - t0.tv_sec) * 1000 + (t.tv_nsec - t0.tv_nsec) / 1000000;
    if (!s->depth || ms >= timeout_ms)
      break;
  }
  hc_zmq_setopt_int(s->sock, ZMQ_LINGER, timeout_ms, "LINGER");
  return s->depth;
}

void hc_sender_get_stats(const hc_sender *s, hc_sender_stats *out) {
  *out = s->st;
  out->depth = s->depth;
}

/* ---- ZAP (RFC 27) ----------------------------------------------------- */

/* libzmq asks every CURVE handshake of a context at the one fixed endpoint
 * inproc://zeromq.zap.01, so a process has one handler. Each CURVE server
 * socket gets its own ZAP domain (a unique name) with its own allowed keys
 * and refusal count; the shared handler answers by domain, so any number
 * of receivers and control publishers can use CURVE in one process. */
struct hc_zap_domain {
  char name[32];
  uint8_t (*allowed)[32];
  int nallowed;
  uint64_t refused;
  hc_zap_domain *next;
};

static struct {
  pthread_mutex_t life; /* users, sock, thread: start and stop */
  pthread_mutex_t lock; /* list, refusal counts: taken by the handler */
  int users;
  unsigned next_id;
  void *sock;
  pthread_t thread;
  atomic_int stop; /* read by the handler thread between polls */
  hc_zap_domain *list;
} zap = {.life = PTHREAD_MUTEX_INITIALIZER, .lock = PTHREAD_MUTEX_INITIALIZER};

static hc_status load_allowed(hc_zap_domain *d, const char *path) {
  FILE *f = fopen(path, "r");
  if (!f)
    return hc_fail(HC_E_IO, "%s: %s", path, strerror(errno));
  char line[512];
  hc_status s = HC_OK;
  while (s == HC_OK && fgets(line, sizeof line, f)) {
    char *p = line + strspn(line, " \t");
    /* '#' is a Z85 character: a line is a key when it is one, else a
     * comment when it starts with '#'. */
    int key = is_z85(p, HC_Z85_KEY_LEN) &&
              !p[HC_Z85_KEY_LEN + strspn(p + HC_Z85_KEY_LEN, " \t\r\n")];
    if (!key && (*p == '#' || *p == '\n' || *p == '\r' || !*p))
      continue;
    if (!key) {
      s = hc_fail(HC_E_FORMAT, "%s: '%.60s' is not a Z85 public key", path, p);
      break;
    }
    void *n = realloc(d->allowed, (size_t)(d->nallowed + 1) * 32);
    if (!n) {
      s = hc_fail(HC_E_NOMEM, "allowed keys");
      break;
    }
    d->allowed = n;
    p[HC_Z85_KEY_LEN] = '\0';
    zmq_z85_decode(d->allowed[d->nallowed++], p);
  }
  fclose(f);
  return s;
}

static int zap_known(const hc_zap_domain *d, zmq_msg_t *key) {
  if (zmq_msg_size(key) != 32)
    return 0;
  for (int i = 0; i < d->nallowed; i++)
    if (!memcmp(d->allowed[i], zmq_msg_data(key), 32))
      return 1;
  return 0;
}

/* Under zap.lock: 1 when the request's domain allows the key; a refusal
 * is counted on its domain. */
static int zap_decide(zmq_msg_t *f, int n) {
  if (n != 7)
    return 0;
  hc_zap_domain *d = zap.list;
  size_t len = zmq_msg_size(&f[2]);
  while (d &&
         (strlen(d->name) != len || memcmp(d->name, zmq_msg_data(&f[2]), len)))
    d = d->next;
  int ok = d && zap_known(d, &f[6]);
  if (d && !ok)
    d->refused++;
  return ok;
}

/* One ZAP request: version, request id, domain, address, identity,
 * mechanism, credentials; reply 200 for known keys, 400 else. */
static void zap_answer(void *sock) {
  zmq_msg_t f[7];
  int n = 0, more = 1;
  while (more) {
    zmq_msg_t m;
    zmq_msg_init(&m);
    if (zmq_msg_recv(&m, sock, 0) < 0) {
      zmq_msg_close(&m);
      break;
    }
    more = zmq_msg_more(&m);
    if (n < 7)
      f[n++] = m;
    else
      zmq_msg_close(&m);
  }
  pthread_mutex_lock(&zap.lock);
  int ok = zap_decide(f, n);
  pthread_mutex_unlock(&zap.lock);
  zmq_send(sock, "1.0", 3, ZMQ_SNDMORE);
  zmq_send(sock, n > 1 ? zmq_msg_data(&f[1]) : "",
           n > 1 ? zmq_msg_size(&f[1]) : 0, ZMQ_SNDMORE);
  zmq_send(sock, ok ? "200" : "400", 3, ZMQ_SNDMORE);
  zmq_send(sock, ok ? "OK" : "unknown key", ok ? 2 : 11, ZMQ_SNDMORE);
  zmq_send(sock, "", 0, ZMQ_SNDMORE);
  zmq_send(sock, "", 0, 0);
  for (int i = 0; i < n; i++)
    zmq_msg_close(&f[i]);
}

static void *zap_main(void *arg) {
  void *sock = arg;
  while (!zap.stop) {
    zmq_pollitem_t it = {sock, 0, ZMQ_POLLIN, 0};
    if (zmq_poll(&it, 1, 100) > 0)
      zap_answer(sock);
  }
  return NULL;
}

/* Under zap.life: the first user starts the handler. */
static hc_status zap_start(void) {
  zap.sock = zmq_socket(hc_zmq_context(), ZMQ_REP);
  if (!zap.sock || zmq_bind(zap.sock, "inproc://zeromq.zap.01") != 0) {
    hc_status s = hc_zmq_fail("ZAP handler");
    if (zap.sock)
      zmq_close(zap.sock);
    zap.sock = NULL;
    return s;
  }
  zap.stop = 0;
  if (pthread_create(&zap.thread, NULL, zap_main, zap.sock) != 0) {
    zmq_close(zap.sock);
    zap.sock = NULL;
    return hc_fail(HC_E_NOMEM, "ZAP thread");
  }
  return HC_OK;
}

static hc_status zap_register(hc_zap_domain *d) {
  pthread_mutex_lock(&zap.life);
  hc_status s = zap.users ? HC_OK : zap_start();
  if (s == HC_OK) {
    zap.users++;
    pthread_mutex_lock(&zap.lock);
    snprintf(d->name, sizeof d->name, "hullcast.%u", ++zap.next_id);
    d->next = zap.list;
    zap.list = d;
    pthread_mutex_unlock(&zap.lock);
  }
  pthread_mutex_unlock(&zap.life);
  return s;
}

void hc_zap_domain_free(hc_zap_domain *d) {
  if (!d)
    return;
  if (d->name[0]) {
    pthread_mutex_lock(&zap.life);
    pthread_mutex_lock(&zap.lock);
    for (hc_zap_domain **p = &zap.list; *p; p = &(*p)->next)
      if (*p == d) {
        *p = d->next;
        break;
      }
    pthread_mutex_unlock(&zap.lock);
    if (--zap.users == 0) { /* the handler takes zap.lock, never life */
      zap.stop = 1;
      pthread_join(zap.thread, NULL);
      zmq_close(zap.sock);
      zap.sock = NULL;
    }
    pthread_mutex_unlock(&zap.life);
  }
  free(d->allowed);
  free(d);
}

uint64_t hc_zap_domain_refused(const hc_zap_domain *d) {
  pthread_mutex_lock(&zap.lock);
  uint64_t n = d->refused;
  pthread_mutex_unlock(&zap.lock);
  return n;
}

const char *hc_zap_domain_name(const hc_zap_domain *d) { return d->name; }

hc_status hc_curve_server(void *sock, const char *server_keys,
                          const char *allowed_keys, hc_zap_domain **out) {
  *out = NULL;
  char pub[HC_Z85_KEY_LEN + 1], sec[HC_Z85_KEY_LEN + 1];
  if (!allowed_keys)
    return hc_fail(HC_E_INVAL, "CURVE needs the file of allowed node keys");
  HC_TRY(hc_curve_read_keys(server_keys, pub, sec));
  hc_zap_domain *d = calloc(1, sizeof *d);
  if (!d)
    return hc_fail(HC_E_NOMEM, "ZAP domain");
  hc_status s = load_allowed(d, allowed_keys);
  if (s == HC_OK)
    s = zap_register(d);
  int one = 1;
  if (s == HC_OK &&
      (zmq_setsockopt(sock, ZMQ_CURVE_SERVER, &one, sizeof one) ||
       zmq_setsockopt(sock, ZMQ_CURVE_SECRETKEY, sec, HC_Z85_KEY_LEN) ||
       zmq_setsockopt(sock, ZMQ_ZAP_DOMAIN, d->name, strlen(d->name))))
    s = hc_zmq_fail("CURVE server");
  if (s != HC_OK) {
    hc_zap_domain_free(d);
    return s;
  }
  *out = d;
  return HC_OK;
}

/* ---- receiver --------------------------------------------------------- */

struct hc_receiver {
  void *sock;
  hc_zap_domain *zap;
  zmq_msg_t parts[3];
  char endpoint[256];
};

static hc_status receiver_socket(hc_receiver *r, const hc_receiver_options *o) {
  r->sock = zmq_socket(hc_zmq_context(), ZMQ_PULL);
  if (!r->sock)
    return hc_zmq_fail("PULL socket");
  HC_TRY(hc_zmq_setopt_int(r->sock, ZMQ_RCVHWM,
                           o->rcvhwm ? o->rcvhwm : HC_RECEIVER_HWM, "RCVHWM"));
  HC_TRY(hc_zmq_setopt_int(r->sock, ZMQ_LINGER, 0, "LINGER"));
  int64_t max = (int64_t)HC_MESSAGE_MAX_FRAME;
  if (zmq_setsockopt(r->sock, ZMQ_MAXMSGSIZE, &max, sizeof max) != 0)
    return hc_zmq_fail("MAXMSGSIZE");
  if (o->server_keys)
    HC_TRY(hc_curve_server(r->sock, o->server_keys, o->allowed_keys, &r->zap));
  return hc_zmq_bind(r->sock, o->endpoint, r->endpoint, sizeof r->endpoint);
}

hc_status hc_receiver_new(hc_receiver **out, const hc_receiver_options *opt) {
  *out = NULL;
  if (!opt->endpoint)
    return hc_fail(HC_E_INVAL, "receiver: no endpoint");
  hc_receiver *r = calloc(1, sizeof *r);
  if (!r)
    return hc_fail(HC_E_NOMEM, "receiver");
  for (int i = 0; i < 3; i++)
    zmq_msg_init(&r->parts[i]);
  hc_status s = receiver_socket(r, opt);
  if (s != HC_OK) {
    hc_receiver_free(r);
    return s;
  }
  *out = r;
  return HC_OK;
}

void hc_receiver_free(hc_receiver *r) {
  if (!r)
    return;
  if (r->sock)
    zmq_close(r->sock);
  hc_zap_domain_free(r->zap);
  for (int i = 0; i < 3; i++)
    zmq_msg_close(&r->parts[i]);
  free(r);
}

const char *hc_receiver_endpoint(const hc_receiver *r) { return r->endpoint; }

hc_status hc_receiver_recv(hc_receiver *r, int timeout_ms, hc_message *m,
                           int *got) {
  *got = 0;
  zmq_pollitem_t it = {r->sock, 0, ZMQ_POLLIN, 0};
  int n = zmq_poll(&it, 1, timeout_ms);
  if (n < 0 && zmq_errno() != EINTR)
    return hc_zmq_fail("poll");
  if (n <= 0)
    return HC_OK;
  memset(m, 0, sizeof *m);
  for (int more = 1; more;) {
    zmq_msg_t tmp;
    zmq_msg_init(&tmp);
    zmq_msg_t *dst = m->parts < 3 ? &r->parts[m->parts] : &tmp;
    if (zmq_msg_recv(dst, r->sock, 0) < 0) {
      zmq_msg_close(&tmp);
      if (zmq_errno() == EINTR && m->parts == 0)
        return HC_OK;
      return hc_zmq_fail("receive");
    }
    more = zmq_msg_more(dst);
    if (m->parts < 3) {
      m->data[m->parts] = zmq_msg_data(dst);
      m->len[m->parts] = zmq_msg_size(dst);
    }
    zmq_msg_close(&tmp); /* frames past the third are only counted */
    m->parts++;
  }
  *got = 1;
  return HC_OK;
}

uint64_t hc_receiver_refused(const hc_receiver *r) {
  return r->zap ? hc_zap_domain_refused(r->zap) : 0;
}
