/* hullcast-bench: speed of hullcast against the peer a user would pick, in
 * the same run. `seg`: the studio pipeline per 1080p frame against OpenCV's
 * MOG2, with the memory floor. Wiring only; timings are printed, never
 * asserted. */
#include <ctype.h>
#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "../src/core/log.h"
#include "../src/codec/silhouette.h"
#include "../src/hull/bench.h"
#include "../src/net/bench.h"
#include <zstd.h>
#include "../src/core/timing.h"
#include "../src/seg/pipeline.h"
#include "../src/seg/plate.h"
#include "../src/shim/opencv_shim.h"
#include "../src/core/heap.h"
#include "../src/core/parallel.h"

/* seg: rounds of hullcast and MOG2 back to back (--rounds). */
#define HC_BENCH_MAX_ROUNDS 20

typedef struct {
  const char *data, *platform, *device;
  int frames, width, height, threads, cpu_fallback, rounds;
  int nodes, fps, seconds; /* transport */
} bench_args;

/* Copy bandwidth (bytes read + written per second) over a 64 MiB buffer. */
static double copy_bandwidth(void) {
  size_t n = 64u << 20;
  char *a = malloc(n), *b = malloc(n);
  if (!a || !b) {
    free(a);
    free(b);
    return 0;
  }
  memset(a, 1, n);
  memset(b, 2, n);
  double best = 0;
  for (int i = 0; i < 5; i++) {
    uint64_t t0 = hc_now_ns();
    memcpy(b, a, n);
    double s = (double)(hc_now_ns() - t0) / 1e9;
    double bw = 2.0 * (double)n / s;
    best = bw > best ? bw : best;
    a[i] = b[n - 1 - i]; /* keep the copies observable */
  }
  free(a);
  free(b);
  return best;
}

/* Copy bandwidth of `threads` threads at once, each copying its own
 * 64 MiB / threads five times (the same 128 MiB in all as copy_bandwidth's for
 * two threads, so the peak RSS stays the pipeline's): the floor for a pipeline
 * that keeps every core busy. */
typedef struct {
  char *a, *b;
  size_t n;
} copy_job;

static void *copy_five(void *arg) {
  copy_job *j = arg;
  for (int i = 0; i < 5; i++) {
    memcpy(j->b, j->a, j->n);
    j->a[i] = j->b[j->n - 1 - (size_t)i]; /* keep the copies observable */
  }
  return NULL;
}

static int cmp_double(const void *x, const void *y);

static double copy_bandwidth_threads(int threads) {
  enum { MAXT = 8 };
  copy_job j[MAXT] = {{0}};
  threads = threads < 1 ? 1 : threads > MAXT ? MAXT : threads;
  size_t n = (64u << 20) / (size_t)threads;
  double best = 0;
  int ok = 1;
  for (int t = 0; t < threads; t++) {
    j[t] = (copy_job){malloc(n), malloc(n), n};
    ok &= j[t].a && j[t].b;
    if (j[t].a && j[t].b) {
      memset(j[t].a, 1, n);
      memset(j[t].b, 2, n);
    }
  }
  /* The median of 5 sets: one set can land on a moment when the other
   * thread is descheduled and the copy runs from a warm cache. */
  double bw[5];
  for (int k = 0; ok && k < 5; k++) {
    uint64_t t0 = hc_now_ns();
    hc_parallel(copy_five, j, sizeof j[0], threads);
    double sec = (double)(hc_now_ns() - t0) / 1e9;
    bw[k] = 2.0 * 5.0 * (double)n * threads / sec;
  }
  if (ok) {
    qsort(bw, 5, sizeof bw[0], cmp_double);
    best = bw[2];
  }
  for (int t = 0; t < threads; t++) {
    free(j[t].a);
    free(j[t].b);
  }
  return best;
}

/* A bench that could not run: why, and exit status 1. */
static int failed(const char *what) {
  fflush(stdout); /* after what it printed before it stopped */
  fprintf(stderr, "hullcast-bench: %s: %s\n", what, hc_last_error());
  return 1;
}

/* Frames and plate need about this much memory (plus the pipeline's). */
static double frame_bytes(const bench_args *a) {
  return ((double)a->frames + 2) * 4.0 * a->width * a->height;
}

/* Refuses --frames x --size that would not fit in half of the memory
 * (leaving room for the pipeline and the OS): 2, with the numbers. */
static int check_memory(const bench_args *a) {
  long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGESIZE);
  double have = pages > 0 && page > 0 ? (double)pages * (double)page : 0;
  if (have <= 0 || frame_bytes(a) <= have / 2)
    return 0;
  fprintf(stderr,
          "hullcast-bench: --frames %d x --size %dx%d holds %.1f GB of "
          "frames; this machine has %.1f GB: use fewer or smaller frames\n",
          a->frames, a->width, a->height, frame_bytes(a) / 1e9, have / 1e9);
  return 2;
}

/* The real highway take: 30 frames for the plate's median, then the
 * frames from 470 on, upscaled. Returns how many (0: no data), -1 when
 * memory ran out (hc_last_error() says where). */
static int load_cdnet(const bench_args *a, hc_image *frames, hc_image *plate) {
  char path[4096];
  hc_image src[30];
  int nsrc = 0, n = 0, failed = 0;
  for (int i = 1; i <= 30; i++) {
    snprintf(path, sizeof path, "%s/cdnet-highway/input/in%06d.jpg", a->data,
             i);
    struct stat st;
    if (stat(path, &st) != 0 || hc_imread(path, &src[nsrc], 4) != HC_OK)
      break;
    nsrc++;
  }
  hc_image med = {0};
  if (nsrc == 30)
    failed = hc_plate_median(src, nsrc, &med) != HC_OK ||
             hc_resize(&med, plate, a->width, a->height) != HC_OK;
  hc_image_release(&med);
  for (int i = 0; i < nsrc; i++)
    hc_image_release(&src[i]);
  for (int i = 0; nsrc == 30 && !failed && i < a->frames; i++) {
    hc_image f;
    snprintf(path, sizeof path, "%s/cdnet-highway/input/in%06d.jpg", a->data,
             470 + i);
    if (hc_imread(path, &f, 4) != HC_OK)
      break;
    failed = hc_resize(&f, &frames[n], a->width, a->height) != HC_OK;
    n += !failed;
    hc_image_release(&f);
  }
  if (n > 0 && !failed)
    fprintf(stderr, "bench: %d cdnet-highway frames upscaled to %dx%d\n", n,
            a->width, a->height);
  return failed ? -1 : n;
}

/* Generated: green room, a dark block moving 8 pixels a frame and
 * wrapping round inside the image, fixed seed. 0, or -1 out of memory. */
static int generate(const bench_args *a, hc_image *frames, hc_image *plate) {
  uint32_t seed = 42;
  if (hc_image_new(plate, a->width, a->height, 4) != HC_OK)
    return -1;
  for (int y = 0; y < a->height; y++)
    for (int x = 0; x < a->width; x++) {
      uint8_t *p = hc_image_px(plate, x, y);
      seed ^= seed << 13, seed ^= seed >> 17, seed ^= seed << 5;
      p[0] = (uint8_t)(40 + (seed & 7));
      p[1] = (uint8_t)(150 + y * 40 / a->height + ((seed >> 3) & 7));
      p[2] = (uint8_t)(50 + ((seed >> 6) & 7));
      p[3] = 255;
    }
  int bw = a->width / 6, y0 = a->height / 5;
  for (int i = 0; i < a->frames; i++) {
    if (hc_image_copy(&frames[i], plate) != HC_OK)
      return -1;
    int x0 = (int)((a->width / 4 + (long)i * 8) % (a->width - bw + 1));
    for (int y = y0; y < y0 + a->height / 2; y++)
      for (int x = x0; x < x0 + bw; x++) {
        uint8_t *p = hc_image_px(&frames[i], x, y);
        p[0] = 120, p[1] = 60, p[2] = 70;
      }
  }
  fprintf(stderr, "bench: no data under %s; %d generated %dx%d frames\n",
          a->data, a->frames, a->width, a->height);
  return 0;
}

/* Real highway frames upscaled when the data is there, else a generated
 * studio-like take (seeded) so the benchmark always runs. The number of
 * frames, or -1 when memory ran out. */
static int load_frames(const bench_args *a, hc_image *frames, hc_image *plate) {
  int n = load_cdnet(a, frames, plate);
  if (n != 0)
    return n;
  hc_image_release(plate);
  return generate(a, frames, plate) ? -1 : a->frames;
}

/* A failed frame stops the measurement: its status, with the frame. */
static hc_status frame_failed(hc_status s, int i) {
  char why[HC_NOTE_LEN / 2]; /* hc_fail must not read its own buffer */
  snprintf(why, sizeof why, "%s", hc_last_error());
  return hc_fail(s, "frame %d: %s", i, why);
}

/* ms per frame over the n frames, after a warm-up run on the first. */
static hc_status time_pipeline(hc_pipeline *pl, const hc_image *frames, int n,
                               hc_image *mask, double *ms) {
  hc_status s = hc_pipeline_run(pl, &frames[0], mask); /* warm-up */
  if (s != HC_OK)
    return frame_failed(s, 0);
  uint64_t t0 = hc_now_ns();
  for (int i = 0; i < n; i++)
    if ((s = hc_pipeline_run(pl, &frames[i], mask)) != HC_OK)
      return frame_failed(s, i);
  *ms = (double)(hc_now_ns() - t0) / 1e6 / n;
  return HC_OK;
}

/* Two frames in flight (hc_pipeline_set_lanes): pairs of frames, each
 * pair segmented at once, as a node with two frames in flight would. */
static hc_status time_lanes(hc_pipeline *pl, const hc_image *frames, int n,
                            hc_image masks[2], double *ms) {
  hc_status s = hc_pipeline_run_many(pl, frames, masks, n < 2 ? n : 2, NULL);
  if (s != HC_OK)
    return frame_failed(s, 0);
  uint64_t t0 = hc_now_ns();
  for (int i = 0; i < n; i += 2)
    if ((s = hc_pipeline_run_many(pl, &frames[i], masks, n - i < 2 ? n - i : 2,
                                  NULL)) != HC_OK)
      return frame_failed(s, i);
  *ms = (double)(hc_now_ns() - t0) / 1e6 / n;
  return HC_OK;
}

static double time_mog2(const hc_image *frames, int n, hc_image *mask) {
  hc_mog2 *m;
  if (hc_mog2_new(&m, 500, 16, 1) != HC_OK)
    return 0;
  for (int i = 0; i < n && i < 5; i++)
    hc_mog2_apply(m, &frames[i], mask); /* let it learn a little first */
  uint64_t t0 = hc_now_ns();
  for (int i = 0; i < n; i++)
    hc_mog2_apply(m, &frames[i], mask);
  double ms = (double)(hc_now_ns() - t0) / 1e6 / n;
  hc_mog2_release(m);
  return ms;
}

static void print_stage_times(hc_pipeline *pl) {
  const hc_stage_time *t;
  int n = hc_pipeline_times(pl, &t);
  double sum = 0;
  printf("  per stage (ms/frame, profiled run):");
  for (int i = 0; i < n; i++)
    if (t[i].calls) {
      printf(" %s %.2f", t[i].stage, t[i].ms / t[i].calls);
      sum += t[i].ms / t[i].calls;
    }
  printf(" (sum %.2f)\n", sum);
}

/* What a pipeline's times were measured on: the device, or the C path
 * (no platform with --cpu-fallback, or OpenCL failed and it fell back). */
static const char *path_of(const hc_cl *cl, const hc_pipeline *pl) {
  if (!cl)
    return "C reference path (no OpenCL: --cpu-fallback)";
  if (!hc_pipeline_uses_cl(pl))
    return "C reference path (OpenCL failed: see above)";
  return hc_cl_describe(cl);
}

/* The OpenCL runtime. A selector that matches nothing: 2; no platform
 * or device: 1, unless --cpu-fallback (then *cl stays NULL). */
static int open_cl(const bench_args *a, hc_cl **cl) {
  hc_cl_options o = {a->platform, a->device};
  hc_status s = hc_cl_new(cl, &o);
  if (s == HC_OK)
    return 0;
  if (s == HC_E_NODEV && a->cpu_fallback) {
    hc_warn("%s; --cpu-fallback: timing the C reference path", hc_last_error());
    return 0;
  }
  fprintf(stderr, "hullcast-bench: %s%s\n", hc_last_error(),
          s == HC_E_NODEV ? "; --cpu-fallback times the C reference path "
                            "instead"
                          : "");
  return s == HC_E_NOMATCH ? 2 : 1;
}

typedef struct {
  const bench_args *a;
  hc_cl *cl;
  hc_image *frames, plate, mask;
  int n;
  hc_seg_config cfg;
  double ms_mog2;
} seg_bench;

/* One round's times (ms per frame) and the copy bandwidth (bytes/s) of
 * one thread and of two at once. */
typedef struct {
  double one, mog2, two, bw, bw2;
} seg_round;

/* One round: the pipeline one frame at a time, MOG2, then two frames in
 * flight, back to back on the same frames, so that each round's ratios
 * compare runs under the same load. The second lane is made once, before
 * the rounds: hc_pipeline_run uses the first lane alone. */
static hc_status seg_round_run(seg_bench *b, hc_pipeline *pl, hc_image *pair,
                               seg_round *r) {
  HC_TRY(time_pipeline(pl, b->frames, b->n, &b->mask, &r->one));
  r->mog2 = time_mog2(b->frames, b->n, &b->mask);
  HC_TRY(time_lanes(pl, b->frames, b->n, pair, &r->two));
  r->bw = copy_bandwidth();
  r->bw2 = copy_bandwidth_threads(2);
  return HC_OK;
}

static int cmp_double(const void *x, const void *y) {
  double a = *(const double *)x, b = *(const double *)y;
  return (a > b) - (a < b);
}

/* Median, least and most of n values (sorted in place). */
static void spread(double *v, int n, double *med, double *lo, double *hi) {
  qsort(v, (size_t)n, sizeof *v, cmp_double);
  *med = n % 2 ? v[n / 2] : (v[n / 2 - 1] + v[n / 2]) / 2;
  *lo = v[0];
  *hi = v[n - 1];
}

/* "median<unit> (least-most)" of n values (sorted in place) into buf. */
static const char *spread_text(double *v, int n, const char *unit, char *buf,
                               size_t cap) {
  double med, lo, hi;
  spread(v, n, &med, &lo, &hi);
  snprintf(buf, cap, "%.2f%s (%.2f-%.2f)", med, unit, lo, hi);
  return buf;
}

/* The rounds' times, their ratios against MOG2 (MOG2's time over ours)
 * and their multiples of the floor at each round's bandwidth. */
static void print_rounds(const seg_round *r, int n, double floor_bytes) {
  enum {
    ONE,
    MOG2,
    TWO,
    RATIO1,
    RATIO2,
    FLOOR,
    FLOOR1,
    FLOOR2,
    BOTH,
    BOTH2,
    NSERIES
  };
  double v[NSERIES][HC_BENCH_MAX_ROUNDS] = {{0}};
  char b[NSERIES][64];
  for (int i = 0; i < n; i++) {
    double floor_ms = floor_bytes / r[i].bw * 1e3;
    v[ONE][i] = r[i].one;
    v[MOG2][i] = r[i].mog2;
    v[TWO][i] = r[i].two;
    v[RATIO1][i] = r[i].mog2 / r[i].one;
    v[RATIO2][i] = r[i].mog2 / r[i].two;
    v[FLOOR][i] = floor_ms;
    v[FLOOR1][i] = r[i].one / floor_ms;
    v[FLOOR2][i] = r[i].two / floor_ms;
    v[BOTH][i] = floor_bytes / r[i].bw2 * 1e3;
    v[BOTH2][i] = r[i].two / v[BOTH][i];
  }
  for (int k = 0; k < NSERIES; k++)
    spread_text(v[k], n, k >= RATIO1 && k != FLOOR && k != BOTH ? "x" : " ms",
                b[k], sizeof b[k]);
  printf("  %d rounds, each: one frame at a time, MOG2, two in flight; "
         "median (least-most)\n",
         n);
  printf("  hullcast studio pipeline (all stages): %s per frame\n", b[ONE]);
  printf("  OpenCV MOG2 (shadows on):              %s per frame\n", b[MOG2]);
  printf("  two frames in flight (lanes):          %s per frame\n", b[TWO]);
  printf("  throughput ratio hullcast / MOG2, per round: one frame %s, two "
         "in flight %s\n",
         b[RATIO1], b[RATIO2]);
  printf("  memory floor: %.1f MB/frame = %s at each round's copy "
         "bandwidth; hullcast is %s the floor, %s with two in flight\n",
         floor_bytes / 1e6, b[FLOOR], b[FLOOR1], b[FLOOR2]);
  printf("  memory floor at two threads' copy bandwidth (both cores, as two "
         "in flight use them): %s; two in flight is %s that floor\n",
         b[BOTH], b[BOTH2]);
}

/* The studio pipeline against MOG2 in interleaved rounds, its stages, its
 * buffers. */
static hc_status seg_main(seg_bench *b, hc_pipeline *pl) {
  const bench_args *a = b->a;
  /* The least any such pipeline moves: read frame and plate (RGBA), write
   * the mask: 9 bytes per pixel. */
  double floor_bytes = 9.0 * a->width * a->height;
  seg_round r[HC_BENCH_MAX_ROUNDS];
  hc_image pair[2] = {b->mask, {0}};
  HC_TRY(hc_image_new(&pair[1], a->width, a->height, 1));
  hc_status s = hc_pipeline_set_lanes(pl, 2);
  for (int i = 0; i < a->rounds && s == HC_OK; i++)
    s = seg_round_run(b, pl, pair, &r[i]);
  size_t two_bytes = hc_pipeline_buffer_bytes(pl);
  if (s == HC_OK)
    s = hc_pipeline_set_lanes(pl, 1);
  hc_image_release(&pair[1]);
  HC_TRY(s);
  size_t dev_bytes = b->cl ? hc_cl_bytes_allocated(b->cl) : 0;
  /* The same frames again, each stage waited for. */
  double ms_prof = 0;
  hc_pipeline_set_profile(pl, 1);
  HC_TRY(time_pipeline(pl, b->frames, b->n, &b->mask, &ms_prof));
  hc_pipeline_set_profile(pl, 0);
  double v[HC_BENCH_MAX_ROUNDS] = {0}, lo, hi;
  for (int i = 0; i < a->rounds; i++)
    v[i] = r[i].mog2;
  spread(v, a->rounds, &b->ms_mog2, &lo, &hi);
  size_t host_bytes = hc_planes_host_bytes(hc_pipeline_planes(pl));
  printf("seg %dx%d, %d frames, MOG2 on %d threads, device %s\n", a->width,
         a->height, b->n, a->threads, path_of(b->cl, pl));
  print_rounds(r, a->rounds, floor_bytes);
  printf("  pipeline buffers: device %.1f MB + host planes %.1f MB = %.1f MB"
         " (two in flight %.1f MB); peak RSS %.1f MB\n",
         dev_bytes / 1e6, host_bytes / 1e6, (dev_bytes + host_bytes) / 1e6,
         two_bytes / 1e6, hc_peak_rss_bytes() / 1e6);
  print_stage_times(pl);
  if (b->cl && !hc_pipeline_uses_cl(pl))
    printf("  (the C reference path ran: OpenCL failed)\n");
  return HC_OK;
}

/* The optional edge stage (off by default) on top, for its cost. */
static hc_status seg_edge(seg_bench *b) {
  hc_seg_config cfg = b->cfg;
  cfg.edge.alpha = 0.4f;
  hc_pipeline *pl = NULL;
  double ms_edge = 0;
  hc_status s = hc_pipeline_new(&pl, b->cl, b->a->width, b->a->height, &cfg);
  if (s == HC_OK)
    s = hc_pipeline_set_plate(pl, &b->plate);
  if (s == HC_OK)
    s = time_pipeline(pl, b->frames, b->n, &b->mask, &ms_edge);
  if (s == HC_OK)
    printf("  with the edge stage (--edge-alpha 0.4): %8.2f ms/frame "
           "(%.2fx MOG2)%s\n",
           ms_edge, b->ms_mog2 / ms_edge,
           b->cl && !hc_pipeline_uses_cl(pl) ? " (C reference path)" : "");
  hc_pipeline_release(pl);
  return s;
}

static hc_status seg_run(seg_bench *b) {
  HC_TRY(hc_image_new(&b->mask, b->a->width, b->a->height, 1));
  hc_seg_config_defaults(&b->cfg); /* all stages on */
  hc_pipeline *pl;
  HC_TRY(hc_pipeline_new(&pl, b->cl, b->a->width, b->a->height, &b->cfg));
  hc_status s = hc_pipeline_set_plate(pl, &b->plate);
  if (s == HC_OK)
    s = seg_main(b, pl);
  hc_pipeline_release(pl);
  return s == HC_OK ? seg_edge(b) : s;
}

static int bench_seg(const bench_args *a) {
  if (check_memory(a))
    return 2;
  seg_bench b = {.a = a};
  int rc = open_cl(a, &b.cl);
  if (rc)
    return rc;
  b.frames = calloc((size_t)a->frames, sizeof *b.frames);
  b.n = b.frames ? load_frames(a, b.frames, &b.plate) : -1;
  if (b.n <= 0 || !b.plate.data) {
    fprintf(stderr, "hullcast-bench: out of memory: %s\n",
            b.frames ? hc_last_error() : "frame list");
    rc = 1;
  } else {
    hc_cv_set_threads(a->threads);
    hc_status s = seg_run(&b);
    if (s != HC_OK)
      fprintf(stderr, "hullcast-bench: seg: %s\n", hc_last_error());
    rc = s != HC_OK;
  }
  for (int i = 0; b.frames && i < a->frames; i++)
    hc_image_release(&b.frames[i]);
  free(b.frames);
  hc_image_release(&b.plate);
  hc_image_release(&b.mask);
  hc_cl_release(b.cl);
  return rc;
}

/* zstd-3 of the mask packed to bits: the plain peer a coder must beat. */
static size_t packed_bits_zstd(const hc_image *m, void *buf, size_t cap) {
  size_t n = ((size_t)m->width * m->height + 7) / 8, k = 0;
  uint8_t *bits = calloc(n, 1);
  if (!bits)
    return 0;
  for (int y = 0; y < m->height; y++)
    for (int x = 0; x < m->width; x++, k++)
      if (*hc_image_px(m, x, y) == HC_FG)
        bits[k / 8] |= (uint8_t)(1u << (k % 8));
  size_t z = ZSTD_compress(buf, cap, bits, n, 3);
  free(bits);
  return ZSTD_isError(z) ? 0 : z;
}

/* Bytes per silhouette on the 20 real lkB masks: ours, PNG, packed bits. */
static int bench_codec(const bench_args *a) {
  hc_sil_coder *coder;
  if (hc_sil_coder_new(&coder, HC_SIL_DEFAULT_LEVEL) != HC_OK)
    return failed("codec");
  double ours = 0, png = 0, bits = 0, enc_ms = 0, dec_ms = 0;
  int n = 0;
  for (int k = 0; k < 20; k++) {
    char path[4096];
    snprintf(path, sizeof path,
             "%s/tsinghua-lkB/lkB_segmented/lkB_000%d_segmented.png", a->data,
             k);
    hc_image m, back = {0};
    if (hc_imread(path, &m, 1) != HC_OK)
      continue;
    size_t cap = hc_silhouette_bound(m.width, m.height, HC_SIL_BINARY), len = 0;
    unsigned char *buf = malloc(cap), *pbuf = NULL;
    size_t plen = 0;
    uint64_t t0 = hc_now_ns();
    hc_status s =
        hc_silhouette_encode(coder, &m, HC_SIL_BINARY, buf, cap, &len);
    uint64_t t1 = hc_now_ns();
    hc_codec_reject why;
    if (s == HC_OK)
      s = hc_silhouette_decode(coder, buf, len, m.width, m.height,
                               HC_SIL_BINARY, &back, &why);
    uint64_t t2 = hc_now_ns();
    if (s == HC_OK && hc_imencode(".png", &m, 0, &pbuf, &plen) == HC_OK) {
      ours += (double)len;
      png += (double)plen;
      bits += (double)packed_bits_zstd(&m, buf, cap);
      enc_ms += (double)(t1 - t0) / 1e6;
      dec_ms += (double)(t2 - t1) / 1e6;
      n++;
    }
    free(pbuf);
    free(buf);
    hc_image_release(&m);
    hc_image_release(&back);
  }
  hc_sil_coder_free(coder);
  if (!n) {
    fprintf(stderr, "bench: no masks under %s/tsinghua-lkB\n", a->data);
    return 1;
  }
  printf("codec: %d tsinghua-lkB masks 1024x768, mean bytes per silhouette\n",
         n);
  printf("  hullcast row coder + zstd-3: %7.0f B  (encode %.3f ms, decode %.3f "
         "ms)\n",
         ours / n, enc_ms / n, dec_ms / n);
  printf("  zstd-3 on packed bits:       %7.0f B  (%.2fx ours)\n", bits / n,
         bits / ours);
  printf("  PNG (OpenCV):                %7.0f B  (%.2fx ours)\n", png / n,
         png / ours);
  return 0;
}

static void usage(FILE *to) {
  fprintf(
      to,
      "usage: hullcast-bench seg|hull|codec|transport [--data DIR] [--frames "
      "N]\n"
      "         [--size WxH] [--threads T] [--nodes N --fps F --seconds S]\n"
      "         [--platform P] [--device D] [--cpu-fallback] [--rounds R]\n"
      "  whole numbers: frames 1..1000, size 16..8192 a side, threads "
      "1..256,\n"
      "  rounds 1..20 (seg, default 5: each round times hullcast, MOG2 and\n"
      "  two frames in flight back to back; medians and spreads of the\n"
      "  per-round ratios are printed)\n"
      "  nodes 1..256, fps 1..1000, seconds 1..3600\n"
      "  --platform P --device D  OpenCL choice for seg (index or name, device "
      "also\n"
      "             cpu|gpu; env HC_CL_PLATFORM, HC_CL_DEVICE)\n"
      "  --cpu-fallback  seg times the C reference path if no OpenCL "
      "platform exists\n"
      "  codec      bytes per silhouette on DIR/tsinghua-lkB masks vs PNG and\n"
      "             zstd on packed bits, encode/decode time\n"
      "  transport  N nodes x F fps on loopback for S seconds (default 20 x 30 "
      "x 30):\n"
      "             send-to-hand-off latency p50/p99, frames lost, RSS slope\n"
      "  hull  Embree hull vs voxel carving, 20 cameras of DIR/tsinghua-lkB,\n"
      "        grids 128/256/384, masks to mesh\n"
      "  seg   studio pipeline per frame vs OpenCV MOG2 (default 1920x1080,\n"
      "        40 frames of DIR/cdnet-highway upscaled, DIR=../shared/data)\n");
}

/* Digits alone (no sign, space or suffix), as a value in lo..hi. */
static int whole(const char *s, const char *stop, long lo, long hi, int *out) {
  if (s == stop)
    return -1;
  long v = 0;
  for (const char *c = s; c < stop; c++) {
    if (!isdigit((unsigned char)*c))
      return -1;
    v = v * 10 + (*c - '0');
    if (v > hi)
      return -1;
  }
  if (v < lo)
    return -1;
  *out = (int)v;
  return 0;
}

/* --name in lo..hi; else a message naming the option, and 2. */
static int parse_int(const char *name, const char *arg, long lo, long hi,
                     int *out) {
  if (whole(arg, arg + strlen(arg), lo, hi, out) == 0)
    return 0;
  fprintf(stderr,
          "hullcast-bench: --%s needs a whole number in %ld..%ld, got "
          "'%s'\n",
          name, lo, hi, arg);
  return 2;
}

/* --size WxH, each side 16..8192. */
static int parse_size(const char *arg, int *w, int *h) {
  const char *x = strchr(arg, 'x');
  if (x && whole(arg, x, 16, 8192, w) == 0 &&
      whole(x + 1, x + 1 + strlen(x + 1), 16, 8192, h) == 0)
    return 0;
  fprintf(stderr, "hullcast-bench: --size needs WxH, each 16..8192, got '%s'\n",
          arg);
  return 2;
}

static int parse_option(bench_args *a, int c, const char *arg) {
  switch (c) {
  case 'd':
    a->data = arg;
    return 0;
  case 'n':
    return parse_int("frames", arg, 1, 1000, &a->frames);
  case 's':
    return parse_size(arg, &a->width, &a->height);
  case 't':
    return parse_int("threads", arg, 1, 256, &a->threads);
  case 'N':
    return parse_int("nodes", arg, 1, 256, &a->nodes);
  case 'F':
    return parse_int("fps", arg, 1, 1000, &a->fps);
  case 'S':
    return parse_int("seconds", arg, 1, 3600, &a->seconds);
  case 'P':
    a->platform = arg;
    return 0;
  case 'D':
    a->device = arg;
    return 0;
  case 'C':
    a->cpu_fallback = 1;
    return 0;
  case 'R':
    return parse_int("rounds", arg, 1, HC_BENCH_MAX_ROUNDS, &a->rounds);
  default:
    usage(stderr);
    return 2;
  }
}

static int tool_main(int argc, char **argv) {
  hc_log_set_program("hullcast-bench");
  hc_heap_retain(); /* per-frame buffers keep their pages */
  bench_args a = {.data = "../shared/data",
                  .frames = 40,
                  .width = 1920,
                  .height = 1080,
                  .threads = 2,
                  .rounds = 5,
                  .nodes = 20,
                  .fps = 30,
                  .seconds = 30};
  static const struct option opts[] = {{"data", 1, 0, 'd'},
                                       {"frames", 1, 0, 'n'},
                                       {"size", 1, 0, 's'},
                                       {"threads", 1, 0, 't'},
                                       {"nodes", 1, 0, 'N'},
                                       {"fps", 1, 0, 'F'},
                                       {"seconds", 1, 0, 'S'},
                                       {"platform", 1, 0, 'P'},
                                       {"device", 1, 0, 'D'},
                                       {"cpu-fallback", 0, 0, 'C'},
                                       {"rounds", 1, 0, 'R'},
                                       {"help", 0, 0, 'h'},
                                       {0, 0, 0, 0}};
  for (int c; (c = getopt_long(argc, argv, "h", opts, NULL)) != -1;) {
    if (c == 'h') {
      usage(stdout);
      return 0;
    }
    if (parse_option(&a, c, optarg))
      return 2;
  }
  if (optind < argc && strcmp(argv[optind], "seg") == 0)
    return bench_seg(&a);
  if (optind < argc && strcmp(argv[optind], "hull") == 0)
    return hc_bench_hull(a.data, stdout) != 0 ? failed("hull") : 0;
  if (optind < argc && strcmp(argv[optind], "codec") == 0)
    return bench_codec(&a);
  if (optind < argc && strcmp(argv[optind], "transport") == 0)
    return hc_bench_transport(a.nodes, a.fps, a.seconds, stdout) != 0
               ? failed("transport")
               : 0;
  usage(stderr);
  return 2;
}

/* What the tool printed must have reached stdout (a full disk, a closed
 * pipe): lost output is exit status 1. */
int main(int argc, char **argv) {
  return hc_stdout_status(tool_main(argc, argv));
}
