/* Transport and receiving path: PUSH/PULL over inproc and tcp 127.0.0.1,
 * the sender's drop-oldest queue, bad messages counted by reason, CURVE
 * refusing an unknown node (also with several CURVE sockets in one
 * process), node status messages, the JSON report, the control channel
 * (message codec, bad messages counted, publisher to subscriber). */
#include "testutil.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/stat.h>

#include <string.h>
#include <unistd.h>

#include <zmq.h>

#include "../src/codec/crc32c.h"
#include "../src/codec/silhouette.h"
#include "../src/net/control.h"
#include "../src/net/rx.h"
#include "../src/net/transport.h"

typedef struct {
  uint8_t h[HC_PACKET_HEADER_SIZE];
  uint8_t p[4096];
  size_t len;
} pkt;

/* A w x h mask with a foreground rectangle whose left edge is at x0,
 * captured at ts (ns). */
static void make_sil_at(pkt *k, int cam, uint64_t seq, int w, int h, int x0,
                        uint64_t ts) {
  hc_image m;
  assert_int_equal(hc_image_new(&m, w, h, 1), HC_OK);
  memset(m.data, 0, m.stride * (size_t)h);
  tu_rect(&m, x0, 2, x0 + 5, h - 2, 255, 0, 0);
  assert_int_equal(
      hc_silhouette_encode(NULL, &m, HC_SIL_BINARY, k->p, sizeof k->p, &k->len),
      HC_OK);
  hc_packet_header hd;
  hc_packet_header_init(&hd, HC_MSG_SILHOUETTE, (uint16_t)cam, seq, ts,
                        (uint32_t)w, (uint32_t)h);
  assert_int_equal(hc_packet_encode(&hd, k->p, k->len, k->h, NULL), HC_OK);
  hc_image_release(&m);
}

static void make_sil(pkt *k, int cam, uint64_t seq, int w, int h, int x0) {
  make_sil_at(k, cam, seq, w, h, x0, 1000 + seq);
}

typedef struct {
  int frames, complete;
  uint64_t last_seq;
  int x0[4]; /* first foreground column per camera of the last frame */
} sink;

static void on_frame(void *user, const hc_sync_frame *f) {
  sink *s = user;
  s->frames++;
  s->complete += f->complete;
  s->last_seq = f->seq;
  for (int c = 0; c < f->ncameras && c < 4; c++) {
    s->x0[c] = -1;
    if (!f->have[c])
      continue;
    const uint8_t *row = hc_image_row(&f->masks[c], 3);
    for (int x = 0; x < f->masks[c].width; x++)
      if (row[x] == 255) {
        s->x0[c] = x;
        break;
      }
  }
}

static hc_rx *make_rx(int ncams, sink *s) {
  hc_rx_options o = {{ncams, ncams, 100000000ull, 0}, 0, NULL};
  hc_rx *rx;
  assert_int_equal(hc_rx_new(&rx, &o, on_frame, s), HC_OK);
  return rx;
}

static int recv_into(hc_receiver *r, hc_rx *rx, int timeout_ms) {
  hc_message m;
  int got;
  assert_int_equal(hc_receiver_recv(r, timeout_ms, &m, &got), HC_OK);
  if (got)
    hc_rx_handle(rx, &m, 0, NULL);
  return got;
}

/* Two cameras over inproc, 5 frames: every frame complete, each camera's
 * mask decoded with its own rectangle (x0 = 3 for camera 0, 9 for 1). */
static void test_send_receive(void **state) {
  (void)state;
  hc_receiver_options ro = {"inproc://test-net-1", 0, NULL, NULL};
  hc_receiver *r;
  assert_int_equal(hc_receiver_new(&r, &ro), HC_OK);
  hc_sender_options so = {.endpoint = "inproc://test-net-1"};
  hc_sender *tx[2];
  for (int c = 0; c < 2; c++)
    assert_int_equal(hc_sender_new(&tx[c], &so), HC_OK);
  sink s = {0};
  hc_rx *rx = make_rx(2, &s);
  for (int f = 0; f < 5; f++)
    for (int c = 0; c < 2; c++) {
      pkt k;
      make_sil(&k, c, (uint64_t)f, 37, 23, 3 + 6 * c);
      assert_int_equal(hc_sender_push(tx[c], k.h, sizeof k.h, k.p, k.len),
                       HC_OK);
      assert_int_equal(hc_sender_drain(tx[c], 1000), 0);
    }
  for (int i = 0; i < 10; i++)
    assert_true(recv_into(r, rx, 1000));
  assert_int_equal(s.frames, 5);
  assert_int_equal(s.complete, 5);
  assert_int_equal(s.x0[0], 3);
  assert_int_equal(s.x0[1], 9);
  assert_int_equal(hc_rx_camera_stats(rx, 1)->silhouettes, 5);
  assert_int_equal(hc_rx_camera_stats(rx, 1)->width, 37);
  hc_sender_stats st;
  hc_sender_get_stats(tx[0], &st);
  assert_int_equal(st.sent, 5);
  assert_int_equal(st.dropped, 0);
  for (int c = 0; c < 2; c++)
    hc_sender_free(tx[c]);
  hc_receiver_free(r);
  hc_rx_free(rx);
}

/* A host that does not keep up (it reads nothing here): its socket takes
 * a bounded backlog, then the node's own queue holds the newest messages
 * and drops the oldest, counted. The host's queue took 10000 messages a
 * node first (minutes of frames, gigabytes with colour frames), so the
 * node dropped nothing and the host worked through ever older frames. */
static void test_slow_host_pushes_back(void **state) {
  (void)state;
  hc_receiver_options ro = {"inproc://test-net-slow", 0, NULL, NULL};
  hc_receiver *r;
  assert_int_equal(hc_receiver_new(&r, &ro), HC_OK);
  hc_sender_options so = {.endpoint = "inproc://test-net-slow", .queue = 8};
  hc_sender *tx;
  assert_int_equal(hc_sender_new(&tx, &so), HC_OK);
  pkt k;
  make_sil(&k, 0, 1, 16, 8, 1);
  for (int i = 0; i < 1000; i++)
    assert_int_equal(hc_sender_push(tx, k.h, sizeof k.h, k.p, k.len), HC_OK);
  hc_sender_stats st;
  hc_sender_get_stats(tx, &st);
  assert_int_equal(st.queued, 1000);
  assert_true(st.sent <= 2 * HC_RECEIVER_HWM);
  assert_int_equal(st.depth, 8);
  assert_int_equal(st.dropped, 1000 - 8 - st.sent);
  hc_sender_free(tx);
  hc_receiver_free(r);
}

/* A peer that sends a frame one byte over HC_MESSAGE_MAX_FRAME is cut
 * off before the host allocates it: nothing arrives, and a node sending
 * a good packet afterwards still gets through. The node's own sender
 * refuses such a frame and keeps its queue. */
static void test_oversized_frame(void **state) {
  (void)state;
  hc_receiver_options ro = {"tcp://127.0.0.1:0", 0, NULL, NULL};
  hc_receiver *r;
  assert_int_equal(hc_receiver_new(&r, &ro), HC_OK);
  void *raw = zmq_socket(hc_zmq_context(), ZMQ_PUSH);
  assert_non_null(raw);
  assert_int_equal(zmq_connect(raw, hc_receiver_endpoint(r)), 0);
  size_t n = HC_MESSAGE_MAX_FRAME + 1;
  uint8_t *huge = calloc(n, 1);
  assert_non_null(huge);
  assert_int_equal(zmq_send(raw, huge, n, 0), (int)n);
  hc_message m;
  int got = 1;
  assert_int_equal(hc_receiver_recv(r, 500, &m, &got), HC_OK);
  assert_int_equal(got, 0);
  hc_sender_options so = {.endpoint = hc_receiver_endpoint(r)};
  hc_sender *tx;
  assert_int_equal(hc_sender_new(&tx, &so), HC_OK);
  pkt k;
  make_sil(&k, 0, 1, 16, 8, 1);
  assert_int_equal(hc_sender_push(tx, k.h, sizeof k.h, huge, n), HC_E_INVAL);
  assert_int_equal(hc_sender_push(tx, k.h, sizeof k.h, k.p, k.len), HC_OK);
  assert_int_equal(hc_sender_drain(tx, 2000), 0);
  assert_int_equal(hc_receiver_recv(r, 2000, &m, &got), HC_OK);
  assert_int_equal(got, 1);
  assert_int_equal(m.parts, 2);
  assert_int_equal(m.len[1], k.len);
  hc_sender_stats st;
  hc_sender_get_stats(tx, &st);
  assert_int_equal(st.queued, 1);
  assert_int_equal(st.dropped, 0);
  free(huge);
  zmq_close(raw);
  hc_sender_free(tx);
  hc_receiver_free(r);
}

/* 1 once a TCP connect to the port of endpoint "tcp://127.0.0.1:P" is
 * refused (nobody listens), within 2 s. */
static int wait_port_closed(const char *ep) {
  const char *colon = strrchr(ep, ':');
  struct sockaddr_in a = {.sin_family = AF_INET,
                          .sin_port = htons((uint16_t)atoi(colon + 1)),
                          .sin_addr.s_addr = htonl(INADDR_LOOPBACK)};
  for (int k = 0; k < 200; k++) {
    int fd = socket(AF_INET, SOCK_STREAM, 0);
    if (fd < 0)
      return 0;
    int up = connect(fd, (struct sockaddr *)&a, sizeof a) == 0;
    close(fd);
    if (!up)
      return 1;
    usleep(10000);
  }
  return 0;
}

/* Nobody listens: with a queue of 8, 20 pushes drop the 12 oldest; when a
 * receiver binds, exactly sequences 12..19 arrive, in order. */
static void test_drop_oldest(void **state) {
  (void)state;
  /* A free port below the ephemeral range: a sender that keeps
   * reconnecting to an ephemeral port can connect to itself and take it. */
  char ep[256];
  hc_receiver_options ro = {ep, 0, NULL, NULL};
  hc_receiver *r = NULL;
  for (int k = 0; k < 50 && !r; k++) {
    snprintf(ep, sizeof ep, "tcp://127.0.0.1:%d",
             20000 +
                 (int)((unsigned)getpid() * 7u + (unsigned)k * 131u) % 12000);
    if (hc_receiver_new(&r, &ro) != HC_OK)
      r = NULL;
  }
  assert_non_null(r);
  hc_receiver_free(r);
  /* zmq_close stops listening in ZeroMQ's I/O thread, later: until then a
   * sender could connect to the old socket (ZeroMQ then takes SNDHWM
   * messages and fewer are dropped). Wait until nobody listens. */
  assert_true(wait_port_closed(ep));
  hc_sender_options so = {.endpoint = ep, .queue = 8};
  hc_sender *tx;
  assert_int_equal(hc_sender_new(&tx, &so), HC_OK);
  for (int i = 0; i < 20; i++) {
    pkt k;
    make_sil(&k, 0, (uint64_t)i, 16, 8, 1);
    assert_int_equal(hc_sender_push(tx, k.h, sizeof k.h, k.p, k.len), HC_OK);
  }
  hc_sender_stats st;
  hc_sender_get_stats(tx, &st);
  assert_int_equal(st.queued, 20);
  assert_int_equal(st.dropped, 12);
  assert_int_equal(st.depth, 8);
  assert_int_equal(st.sent, 0);
  /* zmq_close releases the port in ZeroMQ's I/O thread: retry a while. */
  hc_status bs = HC_E_IO;
  for (int k = 0; k < 100 && bs != HC_OK; k++)
    if ((bs = hc_receiver_new(&r, &ro)) != HC_OK)
      usleep(20000);
  assert_int_equal(bs, HC_OK);
  assert_int_equal(hc_sender_drain(tx, 3000), 0);
  for (int i = 12; i < 20; i++) {
    hc_message m;
    int got;
    assert_int_equal(hc_receiver_recv(r, 2000, &m, &got), HC_OK);
    assert_true(got);
    hc_packet_header h;
    assert_int_equal(
        hc_packet_parse(m.data[0], m.len[0], m.data[1], m.len[1], &h, NULL),
        HC_OK);
    assert_int_equal(h.sequence, i);
  }
  hc_sender_free(tx);
  hc_receiver_free(r);
}

static void feed(hc_rx *rx, int parts, const void *a, size_t la, const void *b,
                 size_t lb) {
  hc_message m = {parts, {a, b, b}, {la, lb, lb}};
  int valid = 7;
  hc_rx_handle(rx, &m, 0, &valid);
  assert_true(valid == 0 || valid == 1);
}

/* One bad message of each kind, by hand: each lands in its own reason,
 * attributed to camera 0 once its header passed the header CRC. */
static void test_bad_messages(void **state) {
  (void)state;
  sink s = {0};
  hc_rx *rx = make_rx(2, &s);
  pkt k;
  make_sil(&k, 0, 1, 16, 8, 1);
  feed(rx, 1, k.h, sizeof k.h, NULL, 0);    /* one frame */
  feed(rx, 3, k.h, sizeof k.h, k.p, k.len); /* three frames */
  feed(rx, 2, k.h, 40, k.p, k.len);         /* short header */
  uint8_t bad[HC_PACKET_HEADER_SIZE];
  memcpy(bad, k.h, sizeof bad);
  bad[0] ^= 1;
  feed(rx, 2, bad, sizeof bad, k.p, k.len); /* magic */
  memcpy(bad, k.h, sizeof bad);
  bad[20] ^= 1;
  feed(rx, 2, bad, sizeof bad, k.p, k.len); /* sequence: header CRC */
  uint8_t p2[4096];
  memcpy(p2, k.p, k.len);
  p2[0] ^= 0xff;
  feed(rx, 2, k.h, sizeof k.h, p2, k.len); /* payload CRC */
  pkt o;
  make_sil(&o, 1, 1, 16, 8, 1);
  hc_packet_header hd;
  hc_packet_header_init(&hd, HC_MSG_SILHOUETTE, 5, 1, 0, 16, 8);
  uint8_t h5[HC_PACKET_HEADER_SIZE];
  assert_int_equal(hc_packet_encode(&hd, o.p, o.len, h5, NULL), HC_OK);
  feed(rx, 2, h5, sizeof h5, o.p, o.len); /* camera 5 of 2 */
  hc_packet_header_init(&hd, HC_MSG_SILHOUETTE, 0, 2, 0, 16, 8);
  uint8_t junk[32];
  memset(junk, 0x5a, sizeof junk);
  assert_int_equal(hc_packet_encode(&hd, junk, sizeof junk, h5, NULL), HC_OK);
  feed(rx, 2, h5, sizeof h5, junk, sizeof junk); /* CRC fine, not zstd */
  feed(rx, 2, k.h, sizeof k.h, k.p, k.len);      /* good, 16x8 */
  pkt big;
  make_sil(&big, 0, 3, 32, 8, 1);
  feed(rx, 2, big.h, sizeof big.h, big.p, big.len); /* size changed */
  const uint64_t *u = hc_rx_unattributed(rx);
  const hc_rx_camera *c0 = hc_rx_camera_stats(rx, 0);
  assert_int_equal(u[HC_RX_REJ_PARTS], 2);
  assert_int_equal(u[HC_REJ_HEADER_SIZE], 1);
  assert_int_equal(u[HC_REJ_MAGIC], 1);
  assert_int_equal(u[HC_REJ_HEADER_CRC], 1);
  assert_int_equal(u[HC_RX_REJ_CAMERA], 1);
  assert_int_equal(c0->rejected[HC_REJ_PAYLOAD_CRC], 1);
  assert_int_equal(c0->rejected[HC_REJ_ZSTD], 1);
  assert_int_equal(c0->rejected[HC_RX_REJ_SIZE], 1);
  assert_int_equal(c0->silhouettes, 3); /* junk, good, 32x8 */
  assert_int_equal(hc_sync_camera(hc_rx_sync(rx), 0)->accepted, 1);
  hc_rx_free(rx);
}

/* With the rig's sizes (16x8 for both cameras) a camera that first sends
 * 32x8 is refused by the rig's size, not locked to it: its 16x8 packets
 * after are accepted and frames complete. */
static void test_rig_size(void **state) {
  (void)state;
  sink s = {0};
  const int sizes[] = {16, 8, 16, 8};
  hc_rx_options o = {{2, 2, 100000000ull, 0}, 0, sizes};
  hc_rx *rx;
  assert_int_equal(hc_rx_new(&rx, &o, on_frame, &s), HC_OK);
  pkt k;
  for (uint64_t q = 0; q < 3; q++) {
    make_sil(&k, 0, q, 32, 8, 1);
    feed(rx, 2, k.h, sizeof k.h, k.p, k.len);
  }
  for (uint64_t q = 3; q < 6; q++)
    for (int c = 0; c < 2; c++) {
      make_sil(&k, c, q, 16, 8, 1);
      feed(rx, 2, k.h, sizeof k.h, k.p, k.len);
    }
  const hc_rx_camera *c0 = hc_rx_camera_stats(rx, 0);
  assert_int_equal(c0->rejected[HC_RX_REJ_RIG_SIZE], 3);
  assert_int_equal(c0->rejected[HC_RX_REJ_SIZE], 0);
  assert_int_equal(c0->width, 16);
  assert_int_equal(s.complete, 3);
  char *buf = NULL;
  size_t len = 0;
  FILE *f = open_memstream(&buf, &len);
  hc_rx_report_json(rx, f, NULL);
  fclose(f);
  assert_non_null(strstr(buf, "\"size differs from the rig's\": 3"));
  free(buf);
  hc_rx_free(rx);
}

/* stderr captured by tu_capture_start/tu_capture_end. */
static tu_capture cap;

/* Two nodes sending as one camera, or a node numbered past --cameras,
 * were only counted (the report comes at the end of the session), while
 * the mixed views went into the hulls all day: now each is named in the
 * log once, and still counted. */
static void test_wrong_camera_warned(void **state) {
  (void)state;
  sink s = {0};
  hc_rx *rx = make_rx(2, &s);
  pkt k;
  tu_capture_start(&cap);
  for (uint64_t q = 1; q <= 3; q++) {
    make_sil(&k, 0, q, 16, 8, 1);
    feed(rx, 2, k.h, sizeof k.h, k.p, k.len);
    feed(rx, 2, k.h, sizeof k.h, k.p, k.len); /* the second sender */
  }
  for (int c = 5; c <= 7; c += 2)
    for (int i = 0; i < 2; i++) {
      make_sil(&k, c, 1, 16, 8, 1);
      feed(rx, 2, k.h, sizeof k.h, k.p, k.len);
    }
  char *log = tu_capture_end(&cap);
  assert_int_equal(tu_count_of(log, "arrived twice"), 1);
  assert_non_null(strstr(log, "camera 0: frame 1 arrived twice"));
  assert_int_equal(tu_count_of(log, "--cameras 2 takes ids 0..1"), 2);
  assert_non_null(strstr(log, "camera 5 sends"));
  assert_non_null(strstr(log, "camera 7 sends"));
  assert_int_equal(hc_sync_camera(hc_rx_sync(rx), 0)->duplicate, 3);
  assert_int_equal(hc_rx_unattributed(rx)[HC_RX_REJ_CAMERA], 4);
  free(log);
  hc_rx_free(rx);
}

/* Without a rig: one 32x8 packet among 16x8 ones is refused; three in a
 * row are a new node session, and the size changes (counted); the old
 * size is then the stray one. */
static void test_size_change(void **state) {
  (void)state;
  sink s = {0};
  hc_rx *rx = make_rx(1, &s);
  static const int w[] = {16, 32, 16, 32, 32, 32, 32, 16};
  for (uint64_t q = 0; q < 8; q++) {
    pkt k;
    make_sil(&k, 0, q, w[q], 8, 1);
    feed(rx, 2, k.h, sizeof k.h, k.p, k.len);
  }
  const hc_rx_camera *c0 = hc_rx_camera_stats(rx, 0);
  assert_int_equal(c0->rejected[HC_RX_REJ_SIZE], 4); /* 1, 3, 4, 7 */
  assert_int_equal(c0->size_changes, 1);
  assert_int_equal(c0->width, 32);
  assert_int_equal(s.frames, 4); /* 0, 2, 5, 6 */
  assert_int_equal(s.last_seq, 6);
  hc_rx_free(rx);
}

/* Without a rig, a node restarted at another size: 3 cameras every 33 ms,
 * camera 1 off for frames 30..39 and then numbering from 0 again with
 * 32x8 silhouettes instead of 16x8. Its first two are refused by size,
 * the third switches the size (size_changes) and is the first of the run
 * out of line below its own sequences (stale), and the fifth re-bases the
 * camera onto frame 44 by capture time (restarts, offset 40): frames
 * 0..29 and 44..59 complete, camera 1 with its new mask. */
static void test_size_change_restart(void **state) {
  (void)state;
  sink s = {0};
  hc_rx_options o = {{3, 2, 100000000ull, 0}, 0, NULL};
  hc_rx *rx;
  assert_int_equal(hc_rx_new(&rx, &o, on_frame, &s), HC_OK);
  const uint64_t ms = 1000000;
  for (uint64_t f = 0; f < 60; f++) {
    uint64_t ts = 5000000 * ms + 33 * f * ms;
    for (int c = 0; c < 3; c++) {
      if (c == 1 && f >= 30 && f < 40)
        continue;
      int re = c == 1 && f >= 40;
      pkt k;
      make_sil_at(&k, c, re ? f - 40 : f, re ? 32 : 16, 8, re ? 20 : 1, ts);
      hc_message m = {2, {k.h, k.p, NULL}, {sizeof k.h, k.len, 0}};
      hc_rx_handle(rx, &m, (33 * f + (uint64_t)c) * ms, NULL);
    }
  }
  hc_rx_finish(rx, 60 * 33 * ms);
  const hc_rx_camera *c1 = hc_rx_camera_stats(rx, 1);
  const hc_sync_camera_stats *k1 = hc_sync_camera(hc_rx_sync(rx), 1);
  assert_int_equal(c1->rejected[HC_RX_REJ_SIZE], 2);
  assert_int_equal(c1->size_changes, 1);
  assert_int_equal(c1->width, 32);
  assert_int_equal(k1->stale, 2);
  assert_int_equal(k1->restarts, 1);
  assert_int_equal(k1->offset, 40);
  hc_sync_stats st;
  hc_sync_get_stats(hc_rx_sync(rx), &st);
  assert_int_equal(st.complete, 30 + 16);
  assert_int_equal(s.last_seq, 59);
  assert_int_equal(s.x0[1], 20);
  hc_rx_free(rx);
}

/* The default pending table (max_pending 0) holds 16 frames, as sync.h
 * and the README say: 17 frames with 1 of 2 cameras leave 16 pending and
 * decide the first early, an overflow drop. */
static void test_default_pending(void **state) {
  (void)state;
  sink s = {0};
  hc_rx *rx = make_rx(2, &s);
  for (uint64_t q = 0; q < 17; q++) {
    pkt k;
    make_sil(&k, 0, q, 16, 8, 1);
    feed(rx, 2, k.h, sizeof k.h, k.p, k.len);
  }
  hc_sync_stats st;
  hc_sync_get_stats(hc_rx_sync(rx), &st);
  assert_int_equal(hc_sync_pending(hc_rx_sync(rx)), 16);
  assert_int_equal(st.dropped[HC_SYNC_DROP_OVERFLOW], 1);
  hc_rx_free(rx);
}

/* 2000 random messages (random lengths and bytes, and valid packets with
 * one random byte flipped): nothing crashes, every one is counted once. */
static void test_random_garbage(void **state) {
  (void)state;
  sink s = {0};
  hc_rx *rx = make_rx(3, &s);
  uint32_t seed = 99;
  uint8_t a[128], b[512];
  int valid_count = 0;
  for (int i = 0; i < 2000; i++) {
    size_t la, lb;
    if (i % 2) {
      pkt k;
      make_sil(&k, i % 3, (uint64_t)i, 16, 8, 1 + i % 7);
      memcpy(a, k.h, sizeof k.h);
      memcpy(b, k.p, k.len);
      la = sizeof k.h;
      lb = k.len;
      size_t at = (size_t)tu_randi(&seed, 0, (int)(la + lb) - 1);
      (at < la ? a : b)[at < la ? at : at - la] ^=
          (uint8_t)(1u << tu_randi(&seed, 0, 7));
    } else {
      la = (size_t)tu_randi(&seed, 0, 128);
      lb = (size_t)tu_randi(&seed, 0, 512);
      for (size_t j = 0; j < la; j++)
        a[j] = (uint8_t)tu_rand(&seed);
      for (size_t j = 0; j < lb; j++)
        b[j] = (uint8_t)tu_rand(&seed);
    }
    hc_message m = {2, {a, b, NULL}, {la, lb, 0}};
    int valid;
    hc_rx_handle(rx, &m, (uint64_t)i * 1000000ull, &valid);
    valid_count += valid;
  }
  uint64_t rejected = 0;
  for (int r = 0; r < HC_RX_REJ_COUNT; r++) {
    rejected += hc_rx_unattributed(rx)[r];
    for (int c = 0; c < 3; c++)
      rejected += hc_rx_camera_stats(rx, c)->rejected[r];
  }
  assert_int_equal(valid_count, 0); /* one flipped bit never passes */
  assert_int_equal(rejected, 2000);
  hc_rx_free(rx);
}

/* CURVE: the host allows node A's key only. A's message arrives; B (an
 * unknown key pair) is refused by the ZAP handler and nothing arrives. A
 * knows the host by a file of its bare public key, as the firmware notes
 * make it (hullcast-node --gen-key host.key > host.pub): no node needs the
 * host's secret. */
static void test_curve(void **state) {
  (void)state;
  char dir[] = "/tmp/hc_curve_XXXXXX";
  assert_non_null(mkdtemp(dir));
  char host[300], a[300], b[300], allowed[300], pa[41], pb[41], ph[41];
  char hpub[300];
  snprintf(host, sizeof host, "%s/host.key", dir);
  snprintf(hpub, sizeof hpub, "%s/host.pub", dir);
  snprintf(a, sizeof a, "%s/a.key", dir);
  snprintf(b, sizeof b, "%s/b.key", dir);
  snprintf(allowed, sizeof allowed, "%s/allowed", dir);
  assert_int_equal(hc_curve_write_keypair(host, ph), HC_OK);
  assert_int_equal(hc_curve_write_keypair(a, pa), HC_OK);
  assert_int_equal(hc_curve_write_keypair(b, pb), HC_OK);
  char text[200];
  snprintf(text, sizeof text, "# nodes\n%s\n", pa);
  tu_write_text(allowed, text);
  snprintf(text, sizeof text, "%s\n", ph);
  tu_write_text(hpub, text);
  char check[41];
  assert_int_equal(hc_curve_read_keys(a, check, NULL), HC_OK);
  assert_string_equal(check, pa);
  hc_receiver_options ro = {"tcp://127.0.0.1:0", 0, host, allowed};
  hc_receiver *r;
  assert_int_equal(hc_receiver_new(&r, &ro), HC_OK);
  hc_sender_options sa = {.endpoint = hc_receiver_endpoint(r),
                          .server_key = hpub,
                          .client_keys = a};
  hc_sender_options sb = sa;
  sb.server_key = host; /* the pair file also names the public key */
  sb.client_keys = b;
  hc_sender *ta, *tb;
  assert_int_equal(hc_sender_new(&ta, &sa), HC_OK);
  assert_int_equal(hc_sender_new(&tb, &sb), HC_OK);
  pkt k;
  make_sil(&k, 1, 7, 16, 8, 1);
  assert_int_equal(hc_sender_push(tb, k.h, sizeof k.h, k.p, k.len), HC_OK);
  make_sil(&k, 0, 7, 16, 8, 1);
  assert_int_equal(hc_sender_push(ta, k.h, sizeof k.h, k.p, k.len), HC_OK);
  assert_int_equal(hc_sender_drain(ta, 2000), 0);
  hc_sender_drain(tb, 500);
  hc_message m;
  int got, n = 0;
  hc_packet_header h;
  for (;;) {
    assert_int_equal(hc_receiver_recv(r, 700, &m, &got), HC_OK);
    if (!got)
      break;
    assert_int_equal(
        hc_packet_parse(m.data[0], m.len[0], m.data[1], m.len[1], &h, NULL),
        HC_OK);
    assert_int_equal(h.camera, 0);
    n++;
  }
  assert_int_equal(n, 1);
  assert_true(hc_receiver_refused(r) >= 1);
  hc_sender_stats st;
  hc_sender_get_stats(tb, &st);
  assert_int_equal(st.sent, 0);
  hc_sender_free(ta);
  hc_sender_free(tb);
  hc_receiver_free(r);
  /* Bad key files are refused with a message. */
  tu_write_text(b, "public = tooshort\n");
  assert_int_equal(hc_curve_read_keys(b, check, NULL), HC_E_FORMAT);
  assert_int_equal(hc_curve_read_keys(allowed, NULL, check), HC_E_FORMAT);
  unlink(host), unlink(hpub), unlink(a), unlink(b), unlink(allowed);
  rmdir(dir);
}

/* Public key files: `public = KEY`, or the bare key alone (comments and
 * blank lines around it are fine); a bare key is no secret, and two bare
 * keys or other text are refused. --gen-key refuses an existing file
 * (it truncated it, keeping a 0644 mode) and writes mode 0600. */
static void test_key_file_forms(void **state) {
  (void)state;
  char dir[] = "/tmp/hc_keyforms_XXXXXX";
  assert_non_null(mkdtemp(dir));
  char path[300], pair[300], pub[41], sec[41], text[300];
  snprintf(path, sizeof path, "%s/pub", dir);
  snprintf(pair, sizeof pair, "%s/pair", dir);
  const char *k = "=bcdefghij0123456789ABCDEFGHIJ.-:+=^!/*?";
  snprintf(text, sizeof text, "# the host\n\n  %s  \n", k);
  tu_write_text(path, text);
  assert_int_equal(hc_curve_read_keys(path, pub, NULL), HC_OK);
  assert_string_equal(pub, k);
  assert_int_equal(hc_curve_read_keys(path, pub, sec), HC_E_FORMAT);
  assert_int_equal(hc_curve_read_keys(path, NULL, sec), HC_E_FORMAT);
  snprintf(text, sizeof text, "%s\n%s\n", k, k);
  tu_write_text(path, text);
  assert_int_equal(hc_curve_read_keys(path, pub, NULL), HC_E_FORMAT);
  snprintf(text, sizeof text, "%s\nsomething else\n", k);
  tu_write_text(path, text);
  assert_int_equal(hc_curve_read_keys(path, pub, NULL), HC_E_FORMAT);
  assert_non_null(strstr(hc_last_error(), "bare public key"));

  assert_int_equal(hc_curve_write_keypair(pair, pub), HC_OK);
  struct stat st;
  assert_int_equal(stat(pair, &st), 0);
  assert_int_equal(st.st_mode & 0777, 0600);
  assert_int_equal(hc_curve_read_keys(pair, sec, NULL), HC_OK);
  assert_string_equal(sec, pub);
  char again[41];
  assert_int_equal(hc_curve_write_keypair(pair, again), HC_E_IO);
  assert_non_null(strstr(hc_last_error(), "exists"));
  assert_int_equal(hc_curve_read_keys(pair, sec, NULL), HC_OK);
  assert_string_equal(sec, pub); /* the first key is kept */
  tu_write_text(path, "old\n");
  assert_int_equal(chmod(path, 0644), 0);
  assert_int_equal(hc_curve_write_keypair(path, again), HC_E_IO);
  assert_int_equal(stat(path, &st), 0);
  assert_int_equal(st.st_size, 4); /* untouched */
  unlink(path), unlink(pair), rmdir(dir);
}

/* Z85 has '=' and '#' among its characters: a key may start with either.
 * "public = =K..." is the key "=K..." (one '=' separates), and in a file
 * of allowed keys a 40-character Z85 line starting with '#' is a key, a
 * shorter one a comment. */
static void test_key_files(void **state) {
  (void)state;
  char dir[] = "/tmp/hc_keys_XXXXXX";
  assert_non_null(mkdtemp(dir));
  char path[300], allowed[300], pub[41], sec[41], text[300];
  snprintf(path, sizeof path, "%s/k", dir);
  snprintf(allowed, sizeof allowed, "%s/allowed", dir);
  const char *kp = "=bcdefghij0123456789ABCDEFGHIJ.-:+=^!/*?";
  const char *ks = "#bcdefghij0123456789ABCDEFGHIJ<>()[]{}@%";
  assert_int_equal(strlen(kp), 40);
  assert_int_equal(strlen(ks), 40);
  snprintf(text, sizeof text, "public = %s\nsecret=%s\n", kp, ks);
  tu_write_text(path, text);
  assert_int_equal(hc_curve_read_keys(path, pub, sec), HC_OK);
  assert_string_equal(pub, kp);
  assert_string_equal(sec, ks);
  /* The host key pair file is only parsed here: the receiver needs a
   * real pair, so write one and allow the '#' key plus a comment. */
  char host[300];
  snprintf(host, sizeof host, "%s/host", dir);
  assert_int_equal(hc_curve_write_keypair(host, pub), HC_OK);
  snprintf(text, sizeof text, "# allowed nodes\n%s\n  %s  \n", ks, kp);
  tu_write_text(allowed, text);
  hc_receiver *r;
  hc_receiver_options ro = {"tcp://127.0.0.1:0", 0, host, allowed};
  assert_int_equal(hc_receiver_new(&r, &ro), HC_OK);
  hc_receiver_free(r);
  tu_write_text(allowed, "#short comment\nnot a key\n");
  assert_int_equal(hc_receiver_new(&r, &ro), HC_E_FORMAT);
  unlink(path), unlink(host), unlink(allowed), rmdir(dir);
}

/* A status message fills the node fields (skipped: the frames the node
 * took but could not send); the report names the counts. */
static void test_status_and_report(void **state) {
  (void)state;
  sink s = {0};
  hc_rx *rx = make_rx(2, &s);
  const char *text = "camera=1 seq=42 frames=43 fps=24.50 sent=40 dropped=3 "
                     "skipped=5 queue=2 seg_ms=1.000";
  hc_packet_header hd;
  uint8_t h[HC_PACKET_HEADER_SIZE];
  hc_packet_header_init(&hd, HC_MSG_STATUS, 1, 42, 0, 0, 0);
  assert_int_equal(hc_packet_encode(&hd, text, strlen(text), h, NULL), HC_OK);
  feed(rx, 2, h, sizeof h, text, strlen(text));
  const hc_rx_camera *c = hc_rx_camera_stats(rx, 1);
  assert_int_equal(c->status, 1);
  assert_true(c->node.have);
  assert_true(c->node.fps > 24.49 && c->node.fps < 24.51);
  assert_int_equal(c->node.dropped, 3);
  assert_int_equal(c->node.skipped, 5);
  assert_int_equal(c->node.queue, 2);
  assert_int_equal(c->node.seq, 42);
  pkt k;
  make_sil(&k, 0, 5, 16, 8, 1);
  feed(rx, 2, k.h, sizeof k.h, k.p, k.len);
  hc_rx_finish(rx, 1000000000ull); /* 1 of 2, min 2: dropped */
  char *buf = NULL;
  size_t len = 0;
  FILE *f = open_memstream(&buf, &len);
  hc_rx_report_extra x = {.meshes = 7,
                          .recon_failed = 2,
                          .write_failed = 6,
                          .latency_skipped_clock = 3,
                          .dump_errors = 4,
                          .record_errors = 5};
  hc_rx_report_json(rx, f, &x);
  fclose(f);
  assert_non_null(strstr(buf,
                         "\"outputs\": {\"meshes\": 7, "
                         "\"reconstructions_failed\": 2, "
                         "\"meshes_not_written\": 6, "
                         "\"latency_skipped_clock\": 3, "
                         "\"mask_dump_errors\": 4, \"record_errors\": 5}"));
  assert_non_null(strstr(buf, "\"seen\": 1, \"complete\": 0, \"partial\": 0, "
                              "\"dropped\": 1"));
  assert_non_null(strstr(buf, "\"too few cameras at shutdown\": 1"));
  assert_non_null(strstr(buf, "\"fps\": 24.50"));
  assert_non_null(strstr(buf, "\"sent\": 40, \"dropped\": 3, \"skipped\": 5, "
                              "\"queue\": 2"));
  free(buf);
  hc_rx_free(rx);
}

/* A status text the node did not format (another build, a damaged node):
 * "fps=nan" printed as nan, and bytes that are not UTF-8, made the whole
 * report invalid JSON; the queue depth overflowed an int. The report
 * stays JSON: fps null, the bytes as U+FFFD, the depth clamped. */
static void test_status_hostile(void **state) {
  (void)state;
  sink s = {0};
  hc_rx *rx = make_rx(1, &s);
  const char *text = "camera=0 fps=nan queue=99999999999 name=\xff\xfe";
  hc_packet_header hd;
  uint8_t h[HC_PACKET_HEADER_SIZE];
  hc_packet_header_init(&hd, HC_MSG_STATUS, 0, 1, 0, 0, 0);
  assert_int_equal(hc_packet_encode(&hd, text, strlen(text), h, NULL), HC_OK);
  feed(rx, 2, h, sizeof h, text, strlen(text));
  const hc_rx_camera *c = hc_rx_camera_stats(rx, 0);
  assert_int_equal(c->status, 1);
  assert_int_equal(c->node.queue, INT_MAX);
  char *buf = NULL;
  size_t len = 0;
  FILE *f = open_memstream(&buf, &len);
  hc_rx_report_json(rx, f, NULL);
  fclose(f);
  assert_non_null(strstr(buf, "\"fps\": null,"));
  assert_null(strstr(buf, ": nan"));
  assert_non_null(strstr(buf, "name=\\ufffd\\ufffd\""));
  for (size_t i = 0; i < len; i++)
    assert_true((unsigned char)buf[i] < 0x80);
  free(buf);
  hc_rx_free(rx);
}

/* ---- control channel --------------------------------------------------- */

static void fix_crc(uint8_t *b) {
  uint32_t c = hc_crc32c(0, b, 24);
  for (int i = 0; i < 4; i++)
    b[24 + i] = (uint8_t)(c >> (8 * i));
}

static hc_control_reject decode_why(const uint8_t *b, size_t len) {
  hc_control_msg m;
  hc_control_reject why = HC_CTL_REJ_NONE;
  hc_status st = hc_control_decode(b, len, &m, &why);
  assert_int_equal(st == HC_OK, why == HC_CTL_REJ_NONE);
  return why;
}

/* The layout by hand: camera 3, request 7, sequence 0x0102030405060708
 * gives "HCCT", 01 00, 01, 00, 03 00, 00 00, 07 00 00 00, 08 07 .. 01 and
 * the CRC-32C of those 24 bytes. Then each field damaged in turn (the CRC
 * made right again where a later check is meant) is refused with its own
 * reason, and the encoder refuses what a node would. */
static void test_control_codec(void **state) {
  (void)state;
  hc_control_msg m = {HC_CTL_JPEG, 3, 7, 0x0102030405060708ull}, d;
  uint8_t b[HC_CONTROL_SIZE], x[HC_CONTROL_SIZE + 1];
  assert_int_equal(hc_control_encode(&m, b), HC_OK);
  static const uint8_t want[24] = {'H', 'C', 'C', 'T', 1, 0, 1, 0, 3, 0, 0, 0,
                                   7,   0,   0,   0,   8, 7, 6, 5, 4, 3, 2, 1};
  assert_memory_equal(b, want, 24);
  uint32_t crc = hc_crc32c(0, want, 24);
  assert_int_equal(b[24] | b[25] << 8 | b[26] << 16 | (uint32_t)b[27] << 24,
                   crc);
  assert_int_equal(hc_control_decode(b, sizeof b, &d, NULL), HC_OK);
  assert_int_equal(d.type, HC_CTL_JPEG);
  assert_int_equal(d.camera, 3);
  assert_int_equal(d.id, 7);
  assert_true(d.sequence == 0x0102030405060708ull);
  m.camera = HC_CONTROL_ALL_CAMERAS;
  assert_int_equal(hc_control_encode(&m, b), HC_OK);
  assert_int_equal(hc_control_decode(b, sizeof b, &d, NULL), HC_OK);
  assert_int_equal(d.camera, HC_CONTROL_ALL_CAMERAS);
  /* Sizes. */
  memcpy(x, b, sizeof b);
  x[HC_CONTROL_SIZE] = 0;
  assert_int_equal(decode_why(x, sizeof x), HC_CTL_REJ_SIZE);
  assert_int_equal(decode_why(b, sizeof b - 1), HC_CTL_REJ_SIZE);
  assert_int_equal(decode_why(b, 0), HC_CTL_REJ_SIZE);
  /* Fields: offset, new byte, CRC fixed, expected reason. */
  static const struct {
    int off, val, fix;
    hc_control_reject why;
  } cases[] = {
      {0, 'X', 1, HC_CTL_REJ_MAGIC},   {4, 2, 1, HC_CTL_REJ_VERSION},
      {5, 1, 1, HC_CTL_REJ_VERSION},   {16, 0x09, 0, HC_CTL_REJ_CRC},
      {25, 0x00, 0, HC_CTL_REJ_CRC},   {6, 0, 1, HC_CTL_REJ_TYPE},
      {6, 2, 1, HC_CTL_REJ_TYPE},      {7, 1, 1, HC_CTL_REJ_RESERVED},
      {10, 1, 1, HC_CTL_REJ_RESERVED}, {11, 0x80, 1, HC_CTL_REJ_RESERVED},
  };
  for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
    memcpy(x, b, sizeof b);
    x[cases[i].off] = (uint8_t)cases[i].val;
    if (x[cases[i].off] == b[cases[i].off])
      x[cases[i].off] ^= 0xFF; /* the value must change */
    if (cases[i].fix)
      fix_crc(x);
    assert_int_equal(decode_why(x, HC_CONTROL_SIZE), cases[i].why);
  }
  /* Camera 256 (00 01) and 0xFFFE are out of range; 255 is the last. */
  memcpy(x, b, sizeof b);
  x[8] = 0, x[9] = 1, fix_crc(x);
  assert_int_equal(decode_why(x, HC_CONTROL_SIZE), HC_CTL_REJ_CAMERA);
  x[8] = 0xFE, x[9] = 0xFF, fix_crc(x);
  assert_int_equal(decode_why(x, HC_CONTROL_SIZE), HC_CTL_REJ_CAMERA);
  x[8] = 0xFF, x[9] = 0, fix_crc(x);
  assert_int_equal(decode_why(x, HC_CONTROL_SIZE), HC_CTL_REJ_NONE);
  /* The encoder refuses the same. */
  hc_control_msg bad = {HC_CTL_JPEG, 256, 1, 0};
  assert_int_equal(hc_control_encode(&bad, b), HC_E_FORMAT);
  bad.camera = 1, bad.type = 9;
  assert_int_equal(hc_control_encode(&bad, b), HC_E_FORMAT);
  assert_string_equal(hc_control_reject_name(HC_CTL_REJ_CRC), "CRC mismatch");
}

/* Receives until a message with request id `id` arrives (or 2 s pass). */
static int sub_until(hc_control_sub *sub, uint32_t id, hc_control_msg *out) {
  for (int k = 0; k < 200; k++) {
    hc_control_msg m;
    hc_control_reject why;
    int got;
    assert_int_equal(hc_control_sub_recv(sub, 10, &m, &got, &why), HC_OK);
    if (got && m.id == id) {
      *out = m;
      return 1;
    }
  }
  return 0;
}

/* A raw PUB socket sends garbage to a node's subscriber: a short frame, a
 * two-frame message, a damaged CRC. Each is counted under its reason and
 * none is delivered; the valid messages around them are. A PUB socket
 * drops messages until the subscription arrives, so the test sends a
 * valid message until one is seen first. */
static void test_control_bad_messages(void **state) {
  (void)state;
  void *pub = zmq_socket(hc_zmq_context(), ZMQ_PUB);
  assert_non_null(pub);
  assert_int_equal(zmq_bind(pub, "tcp://127.0.0.1:0"), 0);
  char ep[256];
  size_t len = sizeof ep;
  zmq_getsockopt(pub, ZMQ_LAST_ENDPOINT, ep, &len);
  hc_control_sub *sub;
  hc_control_sub_options so = {ep, NULL, NULL};
  assert_int_equal(hc_control_sub_new(&sub, &so), HC_OK);
  hc_control_msg m = {HC_CTL_JPEG, 2, 1, 40}, got;
  uint8_t b[HC_CONTROL_SIZE];
  assert_int_equal(hc_control_encode(&m, b), HC_OK);
  int joined = 0;
  for (int k = 0; k < 100 && !joined; k++) {
    zmq_send(pub, b, sizeof b, 0);
    joined = sub_until(sub, 1, &got) || joined;
  }
  assert_true(joined);
  uint64_t accepted = hc_control_sub_accepted(sub);
  zmq_send(pub, "HCCT", 4, 0);
  zmq_send(pub, b, sizeof b, ZMQ_SNDMORE);
  zmq_send(pub, b, sizeof b, 0);
  uint8_t x[HC_CONTROL_SIZE];
  memcpy(x, b, sizeof b);
  x[20] ^= 1; /* sequence bit: only the CRC notices */
  zmq_send(pub, x, sizeof x, 0);
  m.id = 2, m.sequence = 41;
  assert_int_equal(hc_control_encode(&m, b), HC_OK);
  zmq_send(pub, b, sizeof b, 0);
  assert_true(sub_until(sub, 2, &got));
  assert_true(got.sequence == 41);
  assert_int_equal(hc_control_sub_accepted(sub), accepted + 1);
  assert_int_equal(hc_control_sub_refused(sub, HC_CTL_REJ_SIZE), 1);
  assert_int_equal(hc_control_sub_refused(sub, HC_CTL_REJ_PARTS), 1);
  assert_int_equal(hc_control_sub_refused(sub, HC_CTL_REJ_CRC), 1);
  assert_int_equal(hc_control_sub_refused_total(sub), 3);
  hc_control_sub_free(sub);
  zmq_close(pub);
  /* Bad arguments. */
  hc_control_pub *p;
  hc_control_pub_options po = {NULL, NULL, NULL};
  assert_int_equal(hc_control_pub_new(&p, &po), HC_E_INVAL);
  po.endpoint = "tcp://256.1.1.1:5";
  assert_int_equal(hc_control_pub_new(&p, &po), HC_E_IO);
  so.endpoint = "nonsense://x";
  assert_int_equal(hc_control_sub_new(&sub, &so), HC_E_INVAL);
}

/* Receives on r until nothing comes for 300 ms; counts per camera. */
static int drain_rx(hc_receiver *r, int *per_cam) {
  int n = 0;
  for (;;) {
    hc_message m;
    int got;
    hc_packet_header h;
    assert_int_equal(hc_receiver_recv(r, 300, &m, &got), HC_OK);
    if (!got)
      return n;
    assert_int_equal(
        hc_packet_parse(m.data[0], m.len[0], m.data[1], m.len[1], &h, NULL),
        HC_OK);
    per_cam[h.camera]++;
    n++;
  }
}

static hc_control_sub *curve_sub(const char *ep, const char *host,
                                 const char *keys) {
  hc_control_sub *s;
  hc_control_sub_options o = {ep, host, keys};
  assert_int_equal(hc_control_sub_new(&s, &o), HC_OK);
  return s;
}

/* Three CURVE server sockets in one process: two receivers with different
 * allowed keys and the control publisher. Node A is allowed on receiver 1
 * and the publisher, node B on receiver 2 only. Each receiver gets its own
 * node's packet and refuses the other's; A's subscriber gets the colour
 * request, B's is refused by the publisher. Each socket counts its own
 * refusals (1 each; B's subscriber may retry, so >= 1 there). */
static void test_curve_several(void **state) {
  (void)state;
  char dir[] = "/tmp/hc_curve2_XXXXXX";
  assert_non_null(mkdtemp(dir));
  char host[300], a[300], b[300], al1[300], al2[300], pa[41], pb[41], ph[41],
      text[100];
  snprintf(host, sizeof host, "%s/host.key", dir);
  snprintf(a, sizeof a, "%s/a.key", dir);
  snprintf(b, sizeof b, "%s/b.key", dir);
  snprintf(al1, sizeof al1, "%s/allowed1", dir);
  snprintf(al2, sizeof al2, "%s/allowed2", dir);
  assert_int_equal(hc_curve_write_keypair(host, ph), HC_OK);
  assert_int_equal(hc_curve_write_keypair(a, pa), HC_OK);
  assert_int_equal(hc_curve_write_keypair(b, pb), HC_OK);
  snprintf(text, sizeof text, "%s\n", pa);
  tu_write_text(al1, text);
  snprintf(text, sizeof text, "%s\n", pb);
  tu_write_text(al2, text);
  hc_receiver *r1, *r2;
  hc_receiver_options o1 = {"tcp://127.0.0.1:0", 0, host, al1}, o2 = o1;
  o2.allowed_keys = al2;
  assert_int_equal(hc_receiver_new(&r1, &o1), HC_OK);
  assert_int_equal(hc_receiver_new(&r2, &o2), HC_OK);
  hc_control_pub *pub;
  hc_control_pub_options po = {"tcp://127.0.0.1:0", host, al1};
  assert_int_equal(hc_control_pub_new(&pub, &po), HC_OK);
  /* Node A (camera 0) and B (camera 1) send to both receivers. */
  hc_sender *tx[4];
  const char *eps[2] = {hc_receiver_endpoint(r1), hc_receiver_endpoint(r2)};
  pkt k;
  for (int i = 0; i < 4; i++) {
    hc_sender_options so = {.endpoint = eps[i / 2],
                            .server_key = host,
                            .client_keys = i % 2 ? b : a};
    assert_int_equal(hc_sender_new(&tx[i], &so), HC_OK);
    make_sil(&k, i % 2, 3, 16, 8, 1);
    assert_int_equal(hc_sender_push(tx[i], k.h, sizeof k.h, k.p, k.len), HC_OK);
  }
  for (int i = 0; i < 4; i++)
    hc_sender_drain(tx[i], i == 0 || i == 3 ? 2000 : 300); /* allowed */
  int c1[2] = {0}, c2[2] = {0};
  assert_int_equal(drain_rx(r1, c1), 1);
  assert_int_equal(drain_rx(r2, c2), 1);
  assert_int_equal(c1[0], 1); /* A on receiver 1 */
  assert_int_equal(c2[1], 1); /* B on receiver 2 */
  assert_true(hc_receiver_refused(r1) >= 1 && hc_receiver_refused(r2) >= 1);
  /* Control: A subscribes and gets the request; B is refused. */
  hc_control_sub *sa = curve_sub(hc_control_pub_endpoint(pub), host, a);
  hc_control_sub *sb = curve_sub(hc_control_pub_endpoint(pub), host, b);
  hc_control_msg m;
  int seen = 0;
  for (int t = 0; t < 100 && !seen; t++) {
    assert_int_equal(hc_control_request_jpeg(pub, -1, 77), HC_OK);
    seen = sub_until(sa, (uint32_t)(t + 1), &m);
  }
  assert_true(seen);
  assert_int_equal(m.camera, HC_CONTROL_ALL_CAMERAS);
  assert_true(m.sequence == 77);
  hc_control_reject why;
  int got;
  assert_int_equal(hc_control_sub_recv(sb, 200, &m, &got, &why), HC_OK);
  assert_int_equal(got, 0);
  assert_int_equal(hc_control_sub_accepted(sb), 0);
  assert_true(hc_control_pub_refused(pub) >= 1);
  assert_int_equal(hc_control_request_jpeg(pub, 256, 1), HC_E_INVAL);
  assert_int_equal(hc_control_request_jpeg(pub, -2, 1), HC_E_INVAL);
  hc_control_sub_free(sa);
  hc_control_sub_free(sb);
  hc_control_pub_free(pub);
  for (int i = 0; i < 4; i++)
    hc_sender_free(tx[i]);
  hc_receiver_free(r1);
  /* The handler lives on for the receiver that is left. */
  hc_sender *t2;
  hc_sender_options so = {
      .endpoint = eps[1], .server_key = host, .client_keys = b};
  assert_int_equal(hc_sender_new(&t2, &so), HC_OK);
  make_sil(&k, 1, 4, 16, 8, 1);
  assert_int_equal(hc_sender_push(t2, k.h, sizeof k.h, k.p, k.len), HC_OK);
  assert_int_equal(hc_sender_drain(t2, 2000), 0);
  assert_int_equal(drain_rx(r2, c2), 1);
  hc_sender_free(t2);
  hc_receiver_free(r2);
  unlink(host), unlink(a), unlink(b), unlink(al1), unlink(al2), rmdir(dir);
}

static void test_bad_options(void **state) {
  (void)state;
  hc_sender *tx;
  hc_sender_options so = {.endpoint = "nonsense://x"};
  assert_int_equal(hc_sender_new(&tx, &so), HC_E_INVAL);
  so.endpoint = NULL;
  assert_int_equal(hc_sender_new(&tx, &so), HC_E_INVAL);
  so.endpoint = "tcp://127.0.0.1:1";
  so.queue = -1;
  assert_int_equal(hc_sender_new(&tx, &so), HC_E_INVAL);
  so.queue = 0;
  so.server_key = "/nonexistent/key";
  so.client_keys = "/nonexistent/key";
  assert_int_equal(hc_sender_new(&tx, &so), HC_E_IO);
  hc_receiver *r;
  hc_receiver_options ro = {"tcp://256.1.1.1:5", 0, NULL, NULL};
  assert_int_equal(hc_receiver_new(&r, &ro), HC_E_IO);
  hc_rx *rx;
  hc_rx_options o = {{2, 3, 0, 0}, 0, NULL};
  assert_int_equal(hc_rx_new(&rx, &o, NULL, NULL), HC_E_INVAL);
}

static int teardown(void **state) {
  (void)state;
  /* No hc_zmq_shutdown(): after a failed check a socket may still be
   * open and zmq_ctx_term would wait for it forever. */
  return 0;
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_send_receive),
      cmocka_unit_test(test_drop_oldest),
      cmocka_unit_test(test_slow_host_pushes_back),
      cmocka_unit_test(test_oversized_frame),
      cmocka_unit_test(test_bad_messages),
      cmocka_unit_test(test_default_pending),
      cmocka_unit_test(test_rig_size),
      cmocka_unit_test(test_wrong_camera_warned),
      cmocka_unit_test(test_size_change),
      cmocka_unit_test(test_size_change_restart),
      cmocka_unit_test(test_random_garbage),
      cmocka_unit_test(test_curve),
      cmocka_unit_test(test_key_files),
      cmocka_unit_test(test_key_file_forms),
      cmocka_unit_test(test_status_and_report),
      cmocka_unit_test(test_status_hostile),
      cmocka_unit_test(test_bad_options),
      cmocka_unit_test(test_control_codec),
      cmocka_unit_test(test_control_bad_messages),
      cmocka_unit_test(test_curve_several),
  };
  return cmocka_run_group_tests(tests, NULL, teardown);
}
