/* ZeroMQ transport (DESIGN.md "Packet and transport"): a node PUSHes
 * two-frame messages (packet header, payload) to the host's PULL socket.
 *
 * Sender: a bounded queue of its own in front of a socket with a small
 * ZMQ_SNDHWM and ZMQ_IMMEDIATE, so that while the host is away or slow the
 * queue holds the newest frames and drops the oldest, with a count (ZeroMQ
 * itself would keep the oldest and refuse the newest). ZeroMQ reconnects on
 * its own (ZMQ_RECONNECT_IVL .. ZMQ_RECONNECT_IVL_MAX).
 *
 * CURVE: key files hold `public = Z85` and/or `secret = Z85` lines (40
 * characters each, as zmq_curve_keypair writes them); a node's copy of
 * the host's public key may also be the bare key alone. The host takes its
 * secret key and a file of allowed client public keys (one Z85 key per
 * line, # comments); a ZAP handler refuses every other client, so only
 * known nodes can send. Every CURVE server socket (receivers, the control
 * publisher) has its own ZAP domain and allowed keys, so several can live
 * in one process. */
#ifndef HC_NET_TRANSPORT_H
#define HC_NET_TRANSPORT_H

#include <stddef.h>
#include <stdint.h>

#include "../core/status.h"

#define HC_Z85_KEY_LEN 40

/* The process's ZeroMQ context (created on first use; one per process, so
 * that inproc endpoints and the ZAP handler are shared). */
void *hc_zmq_context(void);
/* Ends the context (after every socket is closed). */
void hc_zmq_shutdown(void);

/* Helpers every ZeroMQ socket here uses: a failure with ZeroMQ's message
 * for errno (HC_E_IO), an int option, and a bind that stores the bound
 * address in out[len] (a TCP port of 0 becomes the port chosen). */
hc_status hc_zmq_fail(const char *what);
hc_status hc_zmq_setopt_int(void *sock, int opt, int v, const char *what);
hc_status hc_zmq_bind(void *sock, const char *endpoint, char *out, size_t len);
/* Checks an endpoint to connect to before any socket exists:
 * tcp://HOST:PORT (port 1..65535), ipc://PATH or inproc://NAME; the
 * message names it as `what` ("--connect"). The host is not resolved. */
hc_status hc_zmq_check_connect(const char *endpoint, const char *what);

/* Key files. public_key / secret_key may be NULL when not wanted; a
 * missing requested key fails with the file named. When only the public
 * key is asked for, a file whose one line is a bare Z85 key (what
 * --gen-key prints) is taken too. */
hc_status hc_curve_read_keys(const char *path, char *public_key,
                             char *secret_key);
/* Writes a new key pair to a new file, mode 0600; an existing file is
 * refused (HC_E_IO), never overwritten. */
hc_status hc_curve_write_keypair(const char *path, char *public_key);

/* CURVE on a socket before it connects: client (server_key: the host's
 * public key file; client_keys: this side's key pair file). */
hc_status hc_curve_client(void *sock, const char *server_key,
                          const char *client_keys);
/* CURVE server on a socket before it binds: server_keys is the key pair
 * file, allowed_keys the file of client public keys. *out is the socket's
 * ZAP domain (its allowed keys and refusal count); free it after closing
 * the socket. */
typedef struct hc_zap_domain hc_zap_domain;
hc_status hc_curve_server(void *sock, const char *server_keys,
                          const char *allowed_keys, hc_zap_domain **out);
/* Handshakes refused in this domain (unknown keys). */
uint64_t hc_zap_domain_refused(const hc_zap_domain *d);
/* The unique domain name the socket's handshakes are checked under. */
const char *hc_zap_domain_name(const hc_zap_domain *d);
void hc_zap_domain_free(hc_zap_domain *d);

typedef struct hc_sender_options {
  const char *endpoint;    /* tcp://HOST:PORT (or inproc:// in tests) */
  int queue;               /* frames held while the host is away; 0: 8 */
  int sndhwm;              /* ZeroMQ's own queue (messages); 0: 4 */
  int immediate;           /* -1: off; 0 (default) or 1: on */
  int reconnect_ms;        /* 0: 100 */
  int reconnect_max_ms;    /* 0: 2000 */
  const char *server_key;  /* host's public key file: enables CURVE */
  const char *client_keys; /* this node's key pair file (with CURVE) */
} hc_sender_options;

typedef struct hc_sender_stats {
  uint64_t queued, sent, dropped; /* messages; dropped: oldest discarded */
  int depth, capacity;            /* messages in the queue now */
} hc_sender_stats;

typedef struct hc_sender hc_sender;

hc_status hc_sender_new(hc_sender **out, const hc_sender_options *opt);
void hc_sender_free(hc_sender *s);

/* The largest message frame a host takes, the bound on a take's payload
 * (take.h): ZeroMQ disconnects a peer that sends a bigger frame before it
 * allocates it, so a broken or hostile peer cannot make the host allocate
 * gigabytes. */
#define HC_MESSAGE_MAX_FRAME ((size_t)64 << 20)

/* Queues one message (copies both frames); a full queue drops its oldest
 * message first. Then sends what the socket takes without waiting. A frame
 * over HC_MESSAGE_MAX_FRAME is refused (HC_E_INVAL) and the queue is left
 * as it was: the host would drop the connection instead. */
hc_status hc_sender_push(hc_sender *s, const void *hdr, size_t hdr_len,
                         const void *payload, size_t payload_len);
/* Sends queued messages, waiting up to timeout_ms for the socket to take
 * the first one (0: no wait). */
hc_status hc_sender_pump(hc_sender *s, int timeout_ms);
/* Pumps until the queue is empty or timeout_ms passed; returns the depth
 * left. ZeroMQ's own queue is flushed at close (linger timeout_ms). */
int hc_sender_drain(hc_sender *s, int timeout_ms);
void hc_sender_get_stats(const hc_sender *s, hc_sender_stats *out);

/* Messages the host's socket holds per node before the node's queue
 * holds them instead (and drops its oldest, counted). A host that does
 * not keep up then works on recent frames and its memory stays bounded:
 * a backlog beyond the synchroniser's far bound (64 frames by default)
 * is no use to it anyway. */
#define HC_RECEIVER_HWM 64

typedef struct hc_receiver_options {
  const char *endpoint;     /* tcp://HOST:PORT to bind; port 0 or * picks */
  int rcvhwm;               /* 0: HC_RECEIVER_HWM messages */
  const char *server_keys;  /* host key pair file: enables CURVE */
  const char *allowed_keys; /* client public keys (required with CURVE) */
} hc_receiver_options;

typedef struct hc_receiver hc_receiver;

/* One received message: up to 3 frames are kept (more are counted). */
typedef struct hc_message {
  int parts;
  const void *data[3];
  size_t len[3];
} hc_message;

hc_status hc_receiver_new(hc_receiver **out, const hc_receiver_options *opt);
void hc_receiver_free(hc_receiver *r);
/* The endpoint actually bound (resolves port 0). */
const char *hc_receiver_endpoint(const hc_receiver *r);
/* Waits up to timeout_ms (-1: forever) for a message; *got = 0 on timeout
 * or when a signal interrupted the wait. The message is valid until the
 * next call. */
hc_status hc_receiver_recv(hc_receiver *r, int timeout_ms, hc_message *m,
                           int *got);
/* CURVE handshakes the ZAP handler refused (unknown keys). */
uint64_t hc_receiver_refused(const hc_receiver *r);

#endif
