/* hullcast-node learning its plate on a GPIO trigger, against a fake GPIO
 * chip (libgpiod wrapped at link time: -Wl,--wrap=gpiod_chip_open_lookup,
 * --wrap=gpiod_chip_close,--wrap=gpiod_chip_num_lines,
 * --wrap=gpiod_chip_get_line,--wrap=gpiod_line_request_rising_edge_events,
 * --wrap=gpiod_line_event_wait,--wrap=gpiod_line_event_read,
 * --wrap=gpiod_line_release) and a replay of files standing in for the
 * camera. The trigger starts after the node, as the firmware notes say:
 * the plate frames wait for their edges, so a camera on an external
 * trigger is not read before it has anything to send. Also the frames a
 * node takes but cannot send, and the messages it drops while the host is
 * away: counted, and warned without a line for each one or each status
 * message. */
#define _GNU_SOURCE
#include "testutil.h"

#include <errno.h>
#include <gpiod.h>
#include <pthread.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "../src/capture/hwutil.h"
#include "../src/codec/packet.h"
#include "../src/core/log.h"
#include "../src/net/node.h"
#include "../src/net/transport.h"
#include "../src/shim/opencv_shim.h"

static char dir[] = "/tmp/hc_nodeplate_XXXXXX";
static int chip_token, line_token;

/* The trigger is silent for the first `idle` waits (not started yet),
 * then every wait has an edge; idle < 0: silent for ever. */
static struct { int idle, waits, pending, edges; } F;

struct gpiod_chip *__wrap_gpiod_chip_open_lookup(const char *descr) {
  (void)descr;
  return (struct gpiod_chip *)&chip_token;
}
void __wrap_gpiod_chip_close(struct gpiod_chip *chip) { (void)chip; }
unsigned int __wrap_gpiod_chip_num_lines(struct gpiod_chip *chip) {
  (void)chip;
  return 54;
}
struct gpiod_line *__wrap_gpiod_chip_get_line(struct gpiod_chip *chip,
                                              unsigned int offset) {
  (void)chip;
  (void)offset;
  return (struct gpiod_line *)&line_token;
}
int __wrap_gpiod_line_request_rising_edge_events(struct gpiod_line *line,
                                                 const char *consumer) {
  (void)line;
  (void)consumer;
  return 0;
}
void __wrap_gpiod_line_release(struct gpiod_line *line) { (void)line; }

int __wrap_gpiod_line_event_wait(struct gpiod_line *line,
                                 const struct timespec *timeout) {
  (void)line;
  (void)timeout;
  if (F.idle < 0 || F.waits++ < F.idle) {
    usleep(1000); /* a timeout, shortened */
    return 0;
  }
  F.pending = 1;
  return 1;
}

int __wrap_gpiod_line_event_read(struct gpiod_line *line,
                                 struct gpiod_line_event *event) {
  (void)line;
  assert_true(F.pending);
  F.pending = 0;
  F.edges++;
  uint64_t t = hc_clock_ns(CLOCK_MONOTONIC);
  event->event_type = GPIOD_LINE_EVENT_RISING_EDGE;
  event->ts.tv_sec = (time_t)(t / 1000000000u);
  event->ts.tv_nsec = (long)(t % 1000000000u);
  return 0;
}

/* stderr captured by tu_capture_start/tu_capture_end. */
static tu_capture cap;

/* A w x h green frame (with noise: seed, else flat) at folder/name. */
static void write_green(const char *folder, const char *name, int w, int h,
                        int noise) {
  hc_image im;
  assert_int_equal(hc_image_new(&im, w, h, 4), HC_OK);
  uint32_t seed = 7;
  tu_fill(&im, 40, 200, 60, noise, &seed);
  char p[400];
  snprintf(p, sizeof p, "%s/%s", folder, name);
  assert_int_equal(hc_imwrite(p, &im), HC_OK);
  hc_image_release(&im);
}

static void write_frames(int n) {
  for (int i = 0; i < n; i++) {
    hc_image im;
    assert_int_equal(hc_image_new(&im, 32, 24, 4), HC_OK);
    uint32_t seed = 7;
    tu_fill(&im, 40, 200, 60, 4, &seed);
    char p[300];
    snprintf(p, sizeof p, "%s/%06d.png", dir, i);
    assert_int_equal(hc_imwrite(p, &im), HC_OK);
    hc_image_release(&im);
  }
}

static void config(hc_node_config *c, char *src, size_t len, const char *ep) {
  hc_node_config_defaults(c);
  snprintf(src, len, "files:%s", dir);
  c->camera = 0;
  c->source = src;
  c->connect = ep;
  c->trigger = "gpiod:gpiochip0:17";
  c->plate_frames = 2;
  c->cpu = 1;
  c->status_ms = 100000;
  c->drain_ms = 1000;
}

/* The plate read its frames straight from the source, before any edge:
 * on a camera waiting for its trigger nothing came and the node gave up.
 * Now plate frames take edges 0 and 1, and the first silhouette is
 * frame 2. */
static void test_plate_waits_for_edges(void **state) {
  (void)state;
  memset(&F, 0, sizeof F);
  F.idle = 20;
  hc_receiver *r;
  hc_receiver_options ro = {"tcp://127.0.0.1:0", 0, NULL, NULL};
  assert_int_equal(hc_receiver_new(&r, &ro), HC_OK);
  hc_node_config c;
  char src[400];
  config(&c, src, sizeof src, hc_receiver_endpoint(r));
  c.max_frames = 2;
  volatile sig_atomic_t stop = 0;
  hc_node_result res;
  if (hc_node_run(&c, &stop, &res) != HC_OK)
    fail_msg("node: %s", hc_last_error());
  assert_int_equal(res.frames, 2);
  assert_int_equal(F.edges, 4);
  uint64_t seqs[8];
  int n = 0;
  for (int got = 1; got && n < 8;) {
    hc_message m;
    assert_int_equal(hc_receiver_recv(r, 1000, &m, &got), HC_OK);
    hc_packet_header h;
    if (got &&
        hc_packet_parse(m.data[0], m.len[0], m.data[1], m.len[1], &h, NULL) ==
            HC_OK &&
        (h.type == HC_MSG_SILHOUETTE || h.type == HC_MSG_SILHOUETTE_SHADOW))
      seqs[n++] = h.sequence;
  }
  assert_int_equal(n, 2);
  assert_int_equal(seqs[0], 2);
  assert_int_equal(seqs[1], 3);
  hc_receiver_free(r);
}

static volatile sig_atomic_t stop_flag;
static void *set_stop(void *arg) {
  (void)arg;
  usleep(300000);
  stop_flag = 1;
  return NULL;
}

/* A stop while waiting for the trigger ends the run cleanly: no plate,
 * no error. */
static void test_stop_while_waiting(void **state) {
  (void)state;
  memset(&F, 0, sizeof F);
  F.idle = -1;
  hc_node_config c;
  char src[400];
  config(&c, src, sizeof src, "tcp://127.0.0.1:1");
  stop_flag = 0;
  pthread_t t;
  assert_int_equal(pthread_create(&t, NULL, set_stop, NULL), 0);
  hc_node_result res;
  hc_status s = hc_node_run(&c, &stop_flag, &res);
  pthread_join(t, NULL);
  if (s != HC_OK)
    fail_msg("node: %s", hc_last_error());
  assert_int_equal(res.frames, 0);
  assert_int_equal(F.edges, 0);
}

/* The last status message's text among what r has, and the sequences
 * of the silhouettes (up to 8) in *seqs, their count in *n. */
static void drain_receiver(hc_receiver *r, char *status, size_t len,
                           uint64_t *seqs, int *n) {
  *n = 0;
  status[0] = '\0';
  for (int got = 1; got;) {
    hc_message m;
    assert_int_equal(hc_receiver_recv(r, 1000, &m, &got), HC_OK);
    hc_packet_header h;
    if (!got || hc_packet_parse(m.data[0], m.len[0], m.data[1], m.len[1], &h,
                                NULL) != HC_OK)
      continue;
    if (h.type == HC_MSG_STATUS)
      snprintf(status, len, "%.*s", (int)m.len[1], (const char *)m.data[1]);
    else if ((h.type == HC_MSG_SILHOUETTE ||
              h.type == HC_MSG_SILHOUETTE_SHADOW) &&
             *n < 8)
      seqs[(*n)++] = h.sequence;
  }
}

/* A camera whose size changes: in a new folder `top` (a mkdtemp
 * template), a 32x24 plate and n frames, the first 2 of 32x24 and the
 * rest 40x30; a host receiver on a free loopback port (returned: free
 * it); and a segmenting node for it (camera 0, counter trigger, C path)
 * sending there. src and plate hold the paths c points at. */
typedef struct {
  char src[320], plate[320];
} size_change_take;

static hc_receiver *size_change_setup(char *top, int n, size_change_take *t,
                                      hc_node_config *c) {
  hc_receiver *r;
  hc_receiver_options ro = {"tcp://127.0.0.1:0", 0, NULL, NULL};
  assert_int_equal(hc_receiver_new(&r, &ro), HC_OK);
  char frames[300];
  assert_non_null(mkdtemp(top));
  snprintf(frames, sizeof frames, "%s/frames", top);
  assert_int_equal(mkdir(frames, 0700), 0);
  write_green(top, "plate.png", 32, 24, 0);
  for (int i = 0; i < n; i++) {
    char name[32];
    snprintf(name, sizeof name, "%06d.png", i);
    write_green(frames, name, i < 2 ? 32 : 40, i < 2 ? 24 : 30, 4);
  }
  snprintf(t->src, sizeof t->src, "files:%s", frames);
  snprintf(t->plate, sizeof t->plate, "%s/plate.png", top);
  hc_node_config_defaults(c);
  c->camera = 0;
  c->source = t->src;
  c->connect = hc_receiver_endpoint(r);
  c->trigger = "counter";
  c->plate = t->plate;
  c->cpu = 1;
  c->drain_ms = 1000;
  return r;
}

/* Runs the node to its end with its warnings captured; the log (free
 * it). The run must succeed. */
static char *run_warned(const hc_node_config *c, hc_node_result *res) {
  volatile sig_atomic_t stop = 0;
  hc_log_set_level(HC_LOG_WARN);
  tu_capture_start(&cap);
  hc_status s = hc_node_run(c, &stop, res);
  char *log = tu_capture_end(&cap);
  hc_log_set_level(HC_LOG_ERROR);
  if (s != HC_OK)
    fail_msg("node: %s", hc_last_error());
  return log;
}

/* A camera that changes its frame size: frames 0 and 1 are 32x24, the 4
 * after them 40x30. A segmenting node (its plate and pipeline 32x24)
 * sends 0 and 1 and skips the others. It warned of every skipped frame
 * and counted none; now the first is warned, the other 3 are summed up in
 * one line at the end, and the 4 are in the result and the status
 * message (skipped=4). */
static void test_size_change_counted(void **state) {
  (void)state;
  char top[] = "/tmp/hc_nodeskip_XXXXXX";
  size_change_take t;
  hc_node_config c;
  hc_receiver *r = size_change_setup(top, 6, &t, &c);
  c.status_ms = 100000; /* the status message at the end only */
  hc_node_result res;
  char *log = run_warned(&c, &res);
  assert_int_equal(res.frames, 2);
  assert_int_equal(res.skipped, 4);
  assert_int_equal(tu_count_of(log, "frame skipped"), 1);
  assert_int_equal(tu_count_of(log, "frame size changed to 40x30; the node "
                                    "segments 32x24 frames"),
                   2);
  assert_int_equal(tu_count_of(log, "camera 0: 3 more frames skipped: frame "
                                    "size changed to 40x30"),
                   1);
  char status[1024];
  uint64_t seqs[8];
  int n;
  drain_receiver(r, status, sizeof status, seqs, &n);
  assert_int_equal(n, 2);
  assert_int_equal(seqs[0], 0);
  assert_int_equal(seqs[1], 1);
  assert_non_null(strstr(status, "frames=2 "));
  assert_non_null(strstr(status, " skipped=4 "));
  free(log);
  hc_receiver_free(r);
  assert_int_equal(tu_rm_rf(top), 0);
}

/* Frames in flight fail together: two colour frames, then four grey
 * ones (refused against the colour plate), segmented two at a time. The
 * warning names the frames a failure skipped (2), and the summary counts
 * frames, not failures (it said "frame skipped", then "1 more"). */
static void test_inflight_skips_counted(void **state) {
  (void)state;
  char top[] = "/tmp/hc_nodeskip_XXXXXX";
  size_change_take t;
  hc_node_config c;
  hc_receiver *r = size_change_setup(top, 2, &t, &c);
  for (int i = 2; i < 6; i++) {
    hc_image g;
    assert_int_equal(hc_image_new(&g, 32, 24, 1), HC_OK);
    memset(g.data, 90, g.stride * 24);
    char p[400];
    snprintf(p, sizeof p, "%s/frames/%06d.png", top, i);
    assert_int_equal(hc_imwrite(p, &g), HC_OK);
    hc_image_release(&g);
  }
  c.inflight = 2;
  c.status_ms = 100000;
  hc_node_result res;
  char *log = run_warned(&c, &res);
  assert_int_equal(res.frames, 2);
  assert_int_equal(res.skipped, 4);
  assert_int_equal(tu_count_of(log, "camera 0: 2 frames skipped: "), 1);
  assert_int_equal(tu_count_of(log, "camera 0: 2 more frames skipped: "), 1);
  assert_int_equal(tu_count_of(log, "the frame is grey"), 2);
  free(log);
  hc_receiver_free(r);
  assert_int_equal(tu_rm_rf(top), 0);
}

/* The same camera paced at 50 frames a second, with a status message due
 * at every frame: while every frame was skipped the node sent no status
 * message at all (the skip returned before it), so the host saw skipped=0
 * until the end; now the messages go on and their count grows. */
static void test_status_while_skipping(void **state) {
  (void)state;
  char top[] = "/tmp/hc_nodeskipst_XXXXXX";
  size_change_take t;
  hc_node_config c;
  hc_receiver *r = size_change_setup(top, 8, &t, &c);
  c.fps = 50;
  c.status_ms = 10;
  volatile sig_atomic_t stop = 0;
  hc_node_result res;
  tu_capture_start(&cap);
  hc_status s = hc_node_run(&c, &stop, &res);
  free(tu_capture_end(&cap));
  if (s != HC_OK)
    fail_msg("node: %s", hc_last_error());
  assert_int_equal(res.frames, 2);
  assert_int_equal(res.skipped, 6);
  int during = 0, statuses = 0;
  for (int got = 1; got;) {
    hc_message m;
    assert_int_equal(hc_receiver_recv(r, 1000, &m, &got), HC_OK);
    hc_packet_header h;
    if (!got ||
        hc_packet_parse(m.data[0], m.len[0], m.data[1], m.len[1], &h, NULL) !=
            HC_OK ||
        h.type != HC_MSG_STATUS)
      continue;
    char text[1024];
    snprintf(text, sizeof text, "%.*s", (int)m.len[1], (const char *)m.data[1]);
    const char *f = strstr(text, " skipped=");
    assert_non_null(f);
    long k = strtol(f + 9, NULL, 10);
    statuses++;
    during += k > 0 && k < 6;
  }
  if (!during)
    fail_msg("%d status messages, none while frames were skipped", statuses);
  hc_receiver_free(r);
  assert_int_equal(tu_rm_rf(top), 0);
}

/* The host that binds late: after 150 ms, reads until told to stop. */
typedef struct {
  const char *endpoint;
  volatile int done;
  int got;
} late_host;

static void *late_host_run(void *arg) {
  late_host *h = arg;
  usleep(150000);
  hc_receiver *r;
  hc_receiver_options ro = {h->endpoint, 0, NULL, NULL};
  assert_int_equal(hc_receiver_new(&r, &ro), HC_OK);
  for (int got; !h->done;) {
    hc_message m;
    assert_int_equal(hc_receiver_recv(r, 20, &m, &got), HC_OK);
    h->got += got;
  }
  hc_receiver_free(r);
  return NULL;
}

/* A node paced at 100 frames a second, with a status message after about
 * every frame, whose host binds 150 ms late: its one-message queue drops
 * while the host is away, then nothing more. The drop warning came with
 * every status message once a drop had happened, its count the same from
 * one to the next; now only when the count grew: the counts warned of
 * rise strictly, and the last is what the node dropped. */
static void test_drops_warned_when_grown(void **state) {
  (void)state;
  char top[] = "/tmp/hc_nodedrop_XXXXXX", frames[300], src[320], ep[320];
  assert_non_null(mkdtemp(top));
  snprintf(frames, sizeof frames, "%s/frames", top);
  assert_int_equal(mkdir(frames, 0700), 0);
  for (int i = 0; i < 4; i++) {
    hc_image m;
    assert_int_equal(hc_image_new(&m, 32, 24, 1), HC_OK);
    memset(m.data, 0, m.stride * 24);
    tu_rect(&m, 4 + i, 4, 20, 20, 255, 0, 0);
    char p[400];
    snprintf(p, sizeof p, "%s/%06d.png", frames, i);
    assert_int_equal(hc_imwrite(p, &m), HC_OK);
    hc_image_release(&m);
  }
  snprintf(src, sizeof src, "files:%s", frames);
  snprintf(ep, sizeof ep, "ipc://%s/host", top);
  hc_node_config c;
  hc_node_config_defaults(&c);
  c.camera = 0;
  c.source = src;
  c.connect = ep;
  c.passthrough = 1;
  c.loop = 1;
  c.fps = 100;
  c.max_frames = 80;
  c.status_ms = 10;
  c.queue = 1;
  c.drain_ms = 1000;
  late_host h = {ep, 0, 0};
  pthread_t t;
  assert_int_equal(pthread_create(&t, NULL, late_host_run, &h), 0);
  volatile sig_atomic_t stop = 0;
  hc_node_result res;
  hc_log_set_level(HC_LOG_WARN);
  tu_capture_start(&cap);
  hc_status s = hc_node_run(&c, &stop, &res);
  char *log = tu_capture_end(&cap);
  hc_log_set_level(HC_LOG_ERROR);
  usleep(100000); /* what the node flushed at the end arrives */
  h.done = 1;
  pthread_join(t, NULL);
  if (s != HC_OK)
    fail_msg("node: %s", hc_last_error());
  assert_int_equal(res.frames, 80);
  assert_true(res.dropped > 0);
  assert_true(h.got > 0);
  unsigned long long prev = 0, count;
  int warnings = 0;
  for (const char *p = log; (p = strstr(p, "camera 0: ")); p++)
    if (sscanf(p, "camera 0: %llu messages dropped", &count) == 1) {
      if (count <= prev)
        fail_msg("warned of %llu drops after %llu", count, prev);
      prev = count;
      warnings++;
    }
  assert_true(warnings >= 1);
  assert_true(prev <= res.dropped); /* the drain at the end may add */
  free(log);
  assert_int_equal(tu_rm_rf(top), 0);
}

static int setup(void **state) {
  (void)state;
  hc_log_set_level(HC_LOG_ERROR);
  if (!mkdtemp(dir))
    return -1;
  write_frames(6);
  return 0;
}

static int teardown(void **state) {
  (void)state;
  /* No hc_zmq_shutdown(): after a failed check a socket may still be
   * open and zmq_ctx_term would wait for it forever. */
  return tu_rm_rf(dir);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_plate_waits_for_edges),
      cmocka_unit_test(test_stop_while_waiting),
      cmocka_unit_test(test_size_change_counted),
      cmocka_unit_test(test_inflight_skips_counted),
      cmocka_unit_test(test_status_while_skipping),
      cmocka_unit_test(test_drops_warned_when_grown),
  };
  return cmocka_run_group_tests(tests, setup, teardown);
}
