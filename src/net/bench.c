#define _GNU_SOURCE
#include "bench.h"

#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "../codec/silhouette.h"
#include "../core/log.h"
#include "rx.h"
#include "transport.h"

#define W 1024
#define H 768
#define NMASKS 30
#define NBINS 200000 /* 2 s */

typedef struct {
  int nodes, fps, seconds;
  uint64_t t0, period;
  long ticks;
  const char *ep;
  uint8_t *payload[NMASKS];
  size_t len[NMASKS];
  /* Latency histogram, 10 us bins (the last one collects the rest);
   * preallocated and touched up front so it does not move the RSS. */
  uint32_t *hist;
  size_t nlat;
  unsigned long long sender_drops;
  int senders_failed;   /* senders that could not start */
  hc_error_note failed; /* the first one's reason */
  pthread_mutex_t lock;
} bench;

static uint64_t real_ns(void) {
  struct timespec ts;
  clock_gettime(CLOCK_REALTIME, &ts);
  return (uint64_t)ts.tv_sec * 1000000000ull + (uint64_t)ts.tv_nsec;
}

static void sleep_until(uint64_t t) {
  struct timespec at = {(time_t)(t / 1000000000ull), (long)(t % 1000000000ull)};
  clock_nanosleep(CLOCK_REALTIME, TIMER_ABSTIME, &at, NULL);
}

/* Masks like a walking actor: an ellipse body moving across the frame. */
static hc_status make_masks(bench *b) {
  hc_image m;
  HC_TRY(hc_image_new(&m, W, H, 1));
  size_t cap = 1 << 20;
  for (int k = 0; k < NMASKS; k++) {
    double cx = 300 + 15.0 * k, cy = 400, rx = 90, ry = 300;
    for (int y = 0; y < H; y++)
      for (int x = 0; x < W; x++) {
        double dx = (x - cx) / rx, dy = (y - cy) / ry;
        m.data[(size_t)y * m.stride + (size_t)x] =
            dx * dx + dy * dy <= 1 ? 255 : 0;
      }
    b->payload[k] = malloc(cap);
    hc_status s = b->payload[k]
                      ? hc_silhouette_encode(NULL, &m, HC_SIL_BINARY,
                                             b->payload[k], cap, &b->len[k])
                      : hc_fail(HC_E_NOMEM, "cannot allocate the masks");
    if (s != HC_OK) {
      hc_image_release(&m);
      return s;
    }
  }
  hc_image_release(&m);
  return HC_OK;
}

typedef struct {
  bench *b;
  int cam;
} node_arg;

static void *node_main(void *arg) {
  node_arg *a = arg;
  bench *b = a->b;
  hc_sender_options so = {.endpoint = b->ep, .queue = 64};
  hc_sender *tx;
  hc_status s = hc_sender_new(&tx, &so);
  if (s != HC_OK) { /* messages are per thread: the host reports it */
    pthread_mutex_lock(&b->lock);
    b->senders_failed++;
    hc_note_keep(&b->failed, s);
    pthread_mutex_unlock(&b->lock);
    return NULL;
  }
  for (long k = 0; k < b->ticks; k++) {
    sleep_until(b->t0 + (uint64_t)k * b->period);
    int i = (int)(k % NMASKS);
    hc_packet_header h;
    uint8_t hb[HC_PACKET_HEADER_SIZE];
    hc_packet_header_init(&h, HC_MSG_SILHOUETTE, (uint16_t)a->cam, (uint64_t)k,
                          real_ns(), W, H);
    if (hc_packet_encode(&h, b->payload[i], b->len[i], hb, NULL) == HC_OK)
      hc_sender_push(tx, hb, sizeof hb, b->payload[i], b->len[i]);
  }
  hc_sender_drain(tx, 2000);
  hc_sender_stats st;
  hc_sender_get_stats(tx, &st);
  pthread_mutex_lock(&b->lock);
  b->sender_drops += st.dropped;
  pthread_mutex_unlock(&b->lock);
  hc_sender_free(tx);
  return NULL;
}

static void on_frame(void *user, const hc_sync_frame *f) {
  bench *b = user;
  uint64_t now = real_ns();
  for (int c = 0; c < f->ncameras; c++) {
    if (!f->have[c])
      continue;
    uint64_t bin = now > f->ts_ns[c] ? (now - f->ts_ns[c]) / 10000 : 0;
    b->hist[bin < NBINS ? bin : NBINS - 1]++;
    b->nlat++;
  }
}

/* Latency (ms) below which a fraction q of the samples lie. */
static double quantile(const bench *b, double q) {
  if (!b->nlat)
    return NAN;
  size_t want = (size_t)(q * (double)(b->nlat - 1)), seen = 0;
  for (int i = 0; i < NBINS; i++) {
    seen += b->hist[i];
    if (seen > want)
      return (i + 0.5) * 0.01;
  }
  return NBINS * 0.01;
}

static double rss_kib(void) {
  FILE *f = fopen("/proc/self/statm", "r");
  long pages = 0, res = 0;
  if (f) {
    if (fscanf(f, "%ld %ld", &pages, &res) != 2)
      res = 0;
    fclose(f);
  }
  return (double)res * (double)sysconf(_SC_PAGESIZE) / 1024.0;
}

/* Least-squares slope of RSS over time (KiB per minute). */
static double slope(const double *t, const double *v, int n) {
  double st = 0, sv = 0, stt = 0, stv = 0;
  for (int i = 0; i < n; i++) {
    st += t[i], sv += v[i], stt += t[i] * t[i], stv += t[i] * v[i];
  }
  double d = n * stt - st * st;
  return d > 0 ? (n * stv - st * sv) / d * 60.0 : 0.0;
}

/* Receives until every node's last tick plus a second. Samples RSS once a
 * second after a 2-second warm-up. */
static void host_loop(bench *b, hc_receiver *r, hc_rx *rx, double *ts,
                      double *rs, int *nrs) {
  uint64_t end = b->t0 + (uint64_t)b->ticks * b->period + 1000000000ull,
           next_rss = b->t0 + 2000000000ull;
  for (uint64_t now = real_ns(); now < end; now = real_ns()) {
    hc_message m;
    int got;
    if (hc_receiver_recv(r, 5, &m, &got) != HC_OK)
      break;
    now = real_ns();
    if (got)
      hc_rx_handle(rx, &m, now, NULL);
    else
      hc_rx_poll(rx, now);
    if (now >= next_rss && *nrs < b->seconds + 8) {
      ts[*nrs] = (double)(now - b->t0) / 1e9;
      rs[(*nrs)++] = rss_kib();
      next_rss += 1000000000ull;
    }
  }
  hc_rx_finish(rx, real_ns());
}

static void report(bench *b, hc_rx *rx, const double *ts, const double *rs,
                   int nrs, FILE *out) {
  hc_sync_stats st;
  hc_sync_get_stats(hc_rx_sync(rx), &st);
  double p50 = quantile(b, 0.5), p99 = quantile(b, 0.99), mean = 0;
  for (int k = 0; k < NMASKS; k++)
    mean += (double)b->len[k] / NMASKS;
  long lost = b->ticks - (long)st.complete;
  fprintf(out,
          "transport: %d nodes x %d fps x %d s on 127.0.0.1, %dx%d masks "
          "(%.0f B mean payload)\n",
          b->nodes, b->fps, b->seconds, W, H, mean);
  fprintf(out,
          "  latency send -> hand-off: p50 %.2f ms, p99 %.2f ms (%zu "
          "samples)\n",
          p50, p99, b->nlat);
  fprintf(out,
          "  frames: %ld sent per node, %llu complete, %llu partial, "
          "%llu late packets; lost %ld; sender drops %llu\n",
          b->ticks, (unsigned long long)st.complete,
          (unsigned long long)st.partial, (unsigned long long)st.late, lost,
          b->sender_drops);
  fprintf(out,
          "  RSS (whole process, senders included): %.0f KiB at start "
          "of sampling, %.0f KiB at end, slope %.1f KiB/min over %d "
          "samples\n",
          nrs ? rs[0] : 0.0, nrs ? rs[nrs - 1] : 0.0, slope(ts, rs, nrs), nrs);
}

/* Starts the senders and receives until the last tick; the report once
 * every sender ran. */
static hc_status run_nodes(bench *b, hc_receiver *r, hc_rx *rx, FILE *out) {
  pthread_t *th = calloc((size_t)b->nodes, sizeof *th);
  node_arg *args = calloc((size_t)b->nodes, sizeof *args);
  double *ts = calloc((size_t)b->seconds + 8, sizeof *ts);
  double *rs = calloc((size_t)b->seconds + 8, sizeof *rs);
  int nrs = 0, started = 0;
  b->t0 = real_ns() + 500000000ull; /* let every node connect first */
  for (int i = 0; th && args && ts && rs && i < b->nodes; i++) {
    args[i] = (node_arg){b, i};
    if (pthread_create(&th[i], NULL, node_main, &args[i]) != 0)
      break;
    started++;
  }
  if (started == b->nodes)
    host_loop(b, r, rx, ts, rs, &nrs);
  for (int i = 0; i < started; i++)
    pthread_join(th[i], NULL);
  hc_status s = HC_OK;
  if (started < b->nodes)
    s = hc_fail(HC_E_NOMEM, "%d of %d sender threads started", started,
                b->nodes);
  else if (b->senders_failed) {
    report(b, rx, ts, rs, nrs, out); /* what the others did */
    s = hc_note_raise(&b->failed);
    char why[HC_NOTE_LEN / 2]; /* hc_fail must not read its own buffer */
    snprintf(why, sizeof why, "%s", hc_last_error());
    s = hc_fail(s, "%d of %d senders did not start: %s", b->senders_failed,
                b->nodes, why);
  } else
    report(b, rx, ts, rs, nrs, out);
  free(th), free(args), free(ts), free(rs);
  return s;
}

static hc_status run(bench *b, FILE *out) {
  hc_receiver *r;
  hc_receiver_options ro = {"tcp://127.0.0.1:0", 0, NULL, NULL};
  HC_TRY(hc_receiver_new(&r, &ro));
  b->ep = hc_receiver_endpoint(r);
  hc_rx *rx;
  hc_rx_options o = {{b->nodes, b->nodes, 0, 0}, 0, NULL};
  hc_status s = hc_rx_new(&rx, &o, on_frame, b);
  if (s == HC_OK) {
    s = run_nodes(b, r, rx, out);
    hc_rx_free(rx);
  }
  hc_receiver_free(r);
  return s;
}

int hc_bench_transport(int nodes, int fps, int seconds, FILE *out) {
  if (nodes < 1 || nodes > HC_PACKET_MAX_CAMERAS || fps < 1 || fps > 1000 ||
      seconds < 1 || seconds > 86400) {
    hc_fail(HC_E_INVAL,
            "bad arguments (nodes 1..256, fps 1..1000, seconds 1..86400)");
    return 1;
  }
  bench b = {.nodes = nodes, .fps = fps, .seconds = seconds};
  b.period = 1000000000ull / (uint64_t)fps;
  b.ticks = (long)fps * seconds;
  pthread_mutex_init(&b.lock, NULL);
  b.hist = calloc(NBINS, sizeof *b.hist);
  if (b.hist)
    memset(b.hist, 0, NBINS * sizeof *b.hist);
  hc_status s =
      b.hist ? make_masks(&b)
             : hc_fail(HC_E_NOMEM, "cannot allocate the latency histogram");
  if (s == HC_OK)
    s = run(&b, out);
  for (int k = 0; k < NMASKS; k++)
    free(b.payload[k]);
  free(b.hist);
  pthread_mutex_destroy(&b.lock);
  return s != HC_OK;
}
