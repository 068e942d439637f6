/* End to end with real processes on 127.0.0.1: hullcast-fuse and three
 * hullcast-node processes replaying generated masks (--passthrough); colour
 * frames on request over the control channel, hullcast-fuse --config.
 * Binaries come from $HC_BIN_DIR (default build/bin); the tests skip with
 * a message when they are missing. Every child is killed at the end, also
 * when a check fails, and every wait has a timeout. */
#define _GNU_SOURCE
#include "testutil.h"

#include <fcntl.h>
#include <signal.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "../src/codec/packet.h"
#include "../src/codec/silhouette.h"
#include "../src/net/take.h"
#include "../src/net/transport.h"
#include "../src/shim/opencv_shim.h"

#define NCAM 3
#define NFRAMES 20

static char bin[1024], dir[] = "/tmp/hc_e2e_XXXXXX";
#define MAX_KIDS 64 /* every child of the whole run, for kill_all */
static pid_t kids[MAX_KIDS];
static int nkids;

static void kill_all(void) {
  for (int i = 0; i < nkids; i++)
    if (kids[i] > 0) {
      kill(kids[i], SIGKILL);
      waitpid(kids[i], NULL, 0);
      kids[i] = 0;
    }
  nkids = 0;
}

static pid_t spawn(char *const argv[]) {
  pid_t p = fork();
  if (p == 0) {
    execv(argv[0], argv);
    _exit(127);
  }
  assert_true(p > 0);
  if (nkids == MAX_KIDS) {
    kill(p, SIGKILL);
    fail_msg("more than %d children", MAX_KIDS);
  }
  kids[nkids++] = p;
  return p;
}

/* Exit status of p within timeout_ms, or -1 (then it is killed). */
static int wait_exit(pid_t p, int timeout_ms) {
  for (int t = 0; t < timeout_ms; t += 10) {
    int st;
    if (waitpid(p, &st, WNOHANG) == p) {
      for (int i = 0; i < nkids; i++)
        if (kids[i] == p)
          kids[i] = 0;
      return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
    }
    usleep(10000);
  }
  return -1;
}

static void sleep_ms(int ms) { usleep((useconds_t)ms * 1000); }

/* A free port below the ephemeral range (nodes that keep reconnecting to
 * an ephemeral port can connect to themselves and take it). */
static int free_port_but(int taken) {
  for (int k = 0; k < 50; k++) {
    int port =
        20000 + (int)((unsigned)getpid() * 13u + (unsigned)k * 211u) % 12000;
    if (port == taken)
      continue;
    char ep[64];
    snprintf(ep, sizeof ep, "tcp://127.0.0.1:%d", port);
    hc_receiver *r;
    hc_receiver_options o = {ep, 0, NULL, NULL};
    if (hc_receiver_new(&r, &o) == HC_OK) {
      hc_receiver_free(r);
      return port;
    }
  }
  fail_msg("no free port");
  return -1;
}
static int free_port(void) { return free_port_but(-1); }

/* Camera c's frames: a bar at x = 4 + 3c + f % 10 (distinct per camera). */
static void write_masks(void) {
  char p[512];
  for (int c = 0; c < NCAM; c++) {
    snprintf(p, sizeof p, "%s/in%d", dir, c);
    mkdir(p, 0777);
    for (int f = 0; f < NFRAMES; f++) {
      hc_image m;
      assert_int_equal(hc_image_new(&m, 37, 23, 1), HC_OK);
      memset(m.data, 0, m.stride * 23);
      int x = 4 + 3 * c + f % 10;
      tu_rect(&m, x, 3, x + 4, 20, 255, 0, 0);
      snprintf(p, sizeof p, "%s/in%d/%06d.png", dir, c, f);
      assert_int_equal(hc_imwrite(p, &m), HC_OK);
      hc_image_release(&m);
    }
  }
}

static int setup(void **state) {
  (void)state;
  tu_bin_dir(bin, sizeof bin);
  if (!mkdtemp(dir))
    return -1;
  write_masks();
  return 0;
}

static int teardown(void **state) {
  (void)state;
  kill_all();
  if (tu_rm_rf(dir) != 0)
    fprintf(stderr, "could not remove %s\n", dir);
  /* No hc_zmq_shutdown(): after a failed check a socket may still be
   * open and zmq_ctx_term would wait for it forever. */
  return 0;
}

static int have_binaries(void) {
  char a[1100], b[1100];
  snprintf(a, sizeof a, "%s/hullcast-node", bin);
  snprintf(b, sizeof b, "%s/hullcast-fuse", bin);
  if (access(a, X_OK) == 0 && access(b, X_OK) == 0)
    return 1;
  fprintf(stderr,
          "SKIP: %s/hullcast-node or hullcast-fuse missing "
          "(set HC_BIN_DIR to the build's bin directory)\n",
          bin);
  return 0;
}

typedef struct {
  char exe[1100], cam[8], src[600], ep[64];
  char *argv[32];
  pid_t pid;
} node_cmd;

/* extra: more arguments (NULL-terminated, kept by the caller), or NULL;
 * a first "--segment" drops --passthrough (colour frames, segmented). */
static pid_t start_node_args(node_cmd *n, int cam, int port, int loop,
                             char *const *extra) {
  snprintf(n->exe, sizeof n->exe, "%s/hullcast-node", bin);
  snprintf(n->cam, sizeof n->cam, "%d", cam);
  snprintf(n->src, sizeof n->src, "files:%s/in%d", dir, cam);
  snprintf(n->ep, sizeof n->ep, "tcp://127.0.0.1:%d", port);
  int k = 0;
  char **a = n->argv;
  a[k++] = n->exe;
  a[k++] = "--camera", a[k++] = n->cam, a[k++] = "--source", a[k++] = n->src;
  int segment = extra && extra[0] && !strcmp(extra[0], "--segment");
  a[k++] = "--connect", a[k++] = n->ep;
  if (!segment)
    a[k++] = "--passthrough";
  a[k++] = "--fps", a[k++] = "20", a[k++] = "--log-level", a[k++] = "warn";
  a[k++] = "--queue", a[k++] = "64";
  if (loop)
    a[k++] = "--loop";
  else
    a[k++] = "--trigger", a[k++] = "counter";
  for (int i = segment; extra && extra[i] && k < 31; i++)
    a[k++] = extra[i];
  a[k] = NULL;
  return n->pid = spawn(n->argv);
}

static pid_t start_node(node_cmd *n, int cam, int port, int loop) {
  return start_node_args(n, cam, port, loop, NULL);
}

typedef struct {
  char exe[1100], ep[64], report[600], dump[600], record[600];
  char *argv[24];
} fuse_cmd;

static pid_t start_fuse(fuse_cmd *f, int port, const char *tag, int min,
                        const char *timeout_ms) {
  snprintf(f->exe, sizeof f->exe, "%s/hullcast-fuse", bin);
  snprintf(f->ep, sizeof f->ep, "tcp://127.0.0.1:%d", port);
  snprintf(f->report, sizeof f->report, "%s/%s.json", dir, tag);
  snprintf(f->dump, sizeof f->dump, "%s/%s-masks", dir, tag);
  snprintf(f->record, sizeof f->record, "%s/%s.take", dir, tag);
  int k = 0;
  char **a = f->argv;
  static char mins[8];
  snprintf(mins, sizeof mins, "%d", min);
  a[k++] = f->exe, a[k++] = "--bind", a[k++] = f->ep;
  a[k++] = "--cameras", a[k++] = "3", a[k++] = "--min-cameras", a[k++] = mins;
  a[k++] = "--sync-timeout", a[k++] = (char *)timeout_ms;
  a[k++] = "--report", a[k++] = f->report, a[k++] = "--dump-masks";
  a[k++] = f->dump, a[k++] = "--record", a[k++] = f->record;
  a[k++] = "--log-level", a[k++] = "warn";
  a[k] = NULL;
  return spawn(f->argv);
}

static char *slurp(const char *path) {
  FILE *f = fopen(path, "r");
  assert_non_null(f);
  static char buf[65536];
  size_t n = fread(buf, 1, sizeof buf - 1, f);
  fclose(f);
  buf[n] = '\0';
  return strdup(buf);
}

/* The number after "key": in text (from `from` on). */
static long long num(const char *text, const char *key) {
  char k[128];
  snprintf(k, sizeof k, "\"%s\": ", key);
  const char *p = strstr(text, k);
  assert_non_null(p);
  return atoll(p + strlen(k));
}
static const char *cam_entry(const char *text, int c) {
  char k[64];
  snprintf(k, sizeof k, "{\"camera\": %d,", c);
  const char *p = strstr(text, k);
  assert_non_null(p);
  return p;
}

static void check_sums(const char *r) {
  long long seen = num(r, "seen"), done = num(r, "complete") +
                                          num(r, "partial") +
                                          num(r, "dropped") + num(r, "pending");
  assert_int_equal(seen, done);
}

/* 3 nodes x 20 frames (counter trigger, 20 fps): all 20 frames complete,
 * each camera received 20; the dumped mask equals the input; the take
 * replayed as fast as possible gives the same counts. */
static void test_every_frame(void **state) {
  (void)state;
  if (!have_binaries())
    skip();
  int port = free_port();
  fuse_cmd f;
  pid_t fp = start_fuse(&f, port, "all", 3, "400");
  sleep_ms(200);
  node_cmd n[NCAM];
  pid_t np[NCAM];
  for (int c = 0; c < NCAM; c++)
    np[c] = start_node(&n[c], c, port, 0);
  for (int c = 0; c < NCAM; c++)
    assert_int_equal(wait_exit(np[c], 10000), 0);
  sleep_ms(600);
  kill(fp, SIGTERM);
  assert_int_equal(wait_exit(fp, 5000), 0);
  char *r = slurp(f.report);
  assert_int_equal(num(r, "seen"), NFRAMES);
  assert_int_equal(num(r, "complete"), NFRAMES);
  check_sums(r);
  for (int c = 0; c < NCAM; c++) {
    const char *e = cam_entry(r, c);
    assert_int_equal(num(e, "received"), NFRAMES);
    assert_int_equal(num(e, "accepted"), NFRAMES);
    assert_int_equal(num(e, "rejected"), 0);
    assert_int_equal(num(e, "late"), 0);
  }
  char a[800], b[800];
  snprintf(a, sizeof a, "%s/cam01/000007.png", f.dump);
  snprintf(b, sizeof b, "%s/in1/000007.png", dir);
  hc_image ma, mb;
  assert_int_equal(hc_imread(a, &ma, 1), HC_OK);
  assert_int_equal(hc_imread(b, &mb, 1), HC_OK);
  assert_int_equal(tu_mask_diff(&ma, &mb), 0);
  hc_image_release(&ma);
  hc_image_release(&mb);
  /* Replay of the recorded take. */
  char rep[700];
  snprintf(rep, sizeof rep, "%s/replay.json", dir);
  char *argv[] = {
      f.exe,       "--replay", f.record,         "--as-fast-as-possible",
      "--cameras", "3",        "--sync-timeout", "400",
      "--report",  rep,        "--log-level",    "warn",
      NULL};
  assert_int_equal(wait_exit(spawn(argv), 10000), 0);
  char *r2 = slurp(rep);
  assert_int_equal(num(r2, "seen"), NFRAMES);
  assert_int_equal(num(r2, "complete"), NFRAMES);
  assert_int_equal(num(cam_entry(r2, 2), "received"), NFRAMES);
  free(r);
  free(r2);
}

/* Camera and sequence of every JPEG packet in a take: jpeg[c][seq] = count. */
static int take_jpegs(const char *path, int jpeg[NCAM][NFRAMES]) {
  hc_take *t;
  hc_take_info info;
  assert_int_equal(hc_take_open(&t, path, HC_TAKE_READ, &info), HC_OK);
  int total = 0;
  for (uint64_t i = 0; i < hc_take_count(t); i++) {
    hc_take_record r;
    hc_packet_header h;
    assert_int_equal(hc_take_read(t, i, &r), HC_OK);
    if (r.session)
      continue;
    assert_int_equal(
        hc_packet_parse(r.hdr, r.hdr_len, r.payload, r.payload_len, &h, NULL),
        HC_OK);
    if (h.type != HC_MSG_JPEG)
      continue;
    assert_true(h.camera < NCAM && h.sequence < NFRAMES);
    assert_int_equal(h.width, 37);
    assert_int_equal(h.height, 23);
    jpeg[h.camera][h.sequence]++;
    total++;
  }
  hc_take_close(t);
  return total;
}

/* Colour frames on request, host settings from --config: the file sets
 * the endpoints, --control and --request-jpeg-every 5 and a report path
 * that the command line overrides. 20 frames from 3 nodes with --jpeg
 * request: the 5th, 10th, 15th and 20th handed-off frames are sequences
 * 4, 9, 14, 19 (the counter trigger counts from 0), so the take holds
 * exactly 4 JPEG packets per camera, 12 in all, with those sequences; the
 * last request arrives after the replay ended, while the node lingers. */
static void test_jpeg_request(void **state) {
  (void)state;
  if (!have_binaries())
    skip();
  int port = free_port(), cport = free_port_but(port);
  char conf[700], text[2600], wrong[700], cep[64];
  snprintf(conf, sizeof conf, "%s/fuse.conf", dir);
  snprintf(wrong, sizeof wrong, "%s/wrong.json", dir);
  snprintf(cep, sizeof cep, "tcp://127.0.0.1:%d", cport);
  snprintf(text, sizeof text,
           "# hullcast-fuse test settings\n"
           "bind = tcp://127.0.0.1:%d\ncameras = 3\nsync-timeout = 400\n"
           "control = %s   # the nodes' --control\n"
           "request-jpeg-every = 5\nrecord = %s/req.take\n"
           "dump-masks = %s/req-masks\nreport = %s\nlog-level = warn\n",
           port, cep, dir, dir, wrong);
  tu_write_text(conf, text);
  char exe[1100], report[700], take[700];
  snprintf(exe, sizeof exe, "%s/hullcast-fuse", bin);
  snprintf(report, sizeof report, "%s/req.json", dir);
  snprintf(take, sizeof take, "%s/req.take", dir);
  char *fargv[] = {exe, "--config", conf, "--report", report, NULL};
  pid_t fp = spawn(fargv);
  sleep_ms(200);
  node_cmd n[NCAM];
  pid_t np[NCAM];
  for (int c = 0; c < NCAM; c++) {
    start_node_args(&n[c], c, port, 0,
                    (char *[]){"--jpeg", "request", "--control", cep,
                               "--drain-ms", "800", NULL});
    np[c] = n[c].pid;
  }
  for (int c = 0; c < NCAM; c++)
    assert_int_equal(wait_exit(np[c], 10000), 0);
  sleep_ms(300);
  kill(fp, SIGTERM);
  assert_int_equal(wait_exit(fp, 5000), 0);
  assert_int_equal(access(wrong, F_OK), -1); /* the command line won */
  char *r = slurp(report);
  assert_int_equal(num(r, "complete"), NFRAMES);
  assert_int_equal(num(r, "jpeg_requests"), 4);
  int jpeg[NCAM][NFRAMES] = {{0}};
  assert_int_equal(take_jpegs(take, jpeg), 12);
  for (int c = 0; c < NCAM; c++) {
    const char *e = cam_entry(r, c);
    assert_int_equal(num(e, "jpeg"), 4);
    assert_int_equal(num(e, "received"), NFRAMES);
    assert_non_null(strstr(e, "requests=4 control_bad=0"));
    for (int q = 0; q < NFRAMES; q++)
      assert_int_equal(jpeg[c][q], q % 5 == 4);
  }
  free(r);
}

static uint64_t clock_seq_now(void) { /* clock:20 numbering */
  struct timespec ts;
  clock_gettime(CLOCK_REALTIME, &ts);
  return ((uint64_t)ts.tv_sec * 1000000000ull + (uint64_t)ts.tv_nsec) /
         50000000ull;
}

/* Any dumped mask of camera c with a sequence above seq? */
static int dumped_after(const char *dump, int c, uint64_t seq) {
  char p[800];
  for (uint64_t s = seq + 1; s < seq + 40; s++) {
    snprintf(p, sizeof p, "%s/cam%02d/%06llu.png", dump, c,
             (unsigned long long)s);
    if (access(p, F_OK) == 0)
      return 1;
  }
  return 0;
}

/* Looping nodes on the clock trigger. Killing node 2 makes the host
 * reconstruct with cameras 0 and 1 (partial frames, camera 2 missing);
 * restarting it lets it rejoin; a restarted host gets all three nodes
 * back without anything done to them. */
static void test_kill_restart(void **state) {
  (void)state;
  if (!have_binaries())
    skip();
  int port = free_port();
  fuse_cmd f, g;
  pid_t fp = start_fuse(&f, port, "live", 2, "200");
  node_cmd n[NCAM], n2;
  pid_t np[NCAM];
  for (int c = 0; c < NCAM; c++)
    np[c] = start_node(&n[c], c, port, 1);
  sleep_ms(1200);
  kill(np[2], SIGKILL);
  assert_true(wait_exit(np[2], 2000) >= 0);
  sleep_ms(1200);
  np[2] = start_node(&n2, 2, port, 1);
  sleep_ms(800);
  uint64_t rejoin = clock_seq_now();
  sleep_ms(800);
  assert_true(dumped_after(f.dump, 2, rejoin));
  kill(fp, SIGTERM);
  assert_int_equal(wait_exit(fp, 5000), 0);
  char *r = slurp(f.report);
  check_sums(r);
  long long miss2 = num(cam_entry(r, 2), "missing");
  long long miss0 = num(cam_entry(r, 0), "missing");
  assert_true(num(r, "partial") >= 15); /* about 24 frames without it */
  assert_true(miss2 >= 15 && miss2 > miss0 + 10);
  assert_true(num(r, "complete") >= 30);
  /* The host restarts; the nodes reconnect on their own. */
  fp = start_fuse(&g, port, "again", 2, "200");
  sleep_ms(1500);
  kill(fp, SIGTERM);
  assert_int_equal(wait_exit(fp, 5000), 0);
  char *r2 = slurp(g.report);
  check_sums(r2);
  assert_true(num(r2, "complete") >= 10);
  for (int c = 0; c < NCAM; c++)
    assert_true(num(cam_entry(r2, c), "accepted") >= 10);
  for (int c = 0; c < NCAM; c++) {
    kill(np[c], SIGTERM);
    assert_int_equal(wait_exit(np[c], 5000), 0);
  }
  free(r);
  free(r2);
}

/* Camera c's colour frames for segmenting nodes, 64x48: a green studio
 * plate (plate.png) and a red block [x, x + 12) x [8, 38) with x = 4 + 3c
 * + f % 10 (360 pixels: above the default --min-area). */
static void write_colour_frames(void) {
  char p[512];
  hc_image plate;
  assert_int_equal(hc_image_new(&plate, 64, 48, 3), HC_OK);
  tu_rect(&plate, 0, 0, 64, 48, 55, 150, 65);
  snprintf(p, sizeof p, "%s/plate.png", dir);
  assert_int_equal(hc_imwrite(p, &plate), HC_OK);
  for (int c = 0; c < NCAM; c++) {
    snprintf(p, sizeof p, "%s/col%d", dir, c);
    mkdir(p, 0777);
    for (int f = 0; f < NFRAMES; f++) {
      hc_image im;
      assert_int_equal(hc_image_copy(&im, &plate), HC_OK);
      int x = 4 + 3 * c + f % 10;
      tu_rect(&im, x, 8, x + 12, 38, 200, 60, 60);
      snprintf(p, sizeof p, "%s/col%d/%06d.png", dir, c, f);
      assert_int_equal(hc_imwrite(p, &im), HC_OK);
      hc_image_release(&im);
    }
  }
  hc_image_release(&plate);
}

/* Segmenting nodes with 1, 2 and 3 frames in flight (20 frames: with 3,
 * the last 2 are still held when the replay ends), camera 1's frame 5 a
 * truncated file (skipped, and its slot must not take a held frame's):
 * every other frame complete, none twice, and every dumped mask the same
 * as hullcast-seg's for that frame, so no frame was lost, reordered or
 * given another's sequence. The sync timeout is long because three nodes
 * may build their OpenCL programs at once (no kernel cache); a frame with
 * all its cameras goes on at once anyway. */
static void test_frames_in_flight(void **state) {
  (void)state;
  if (!have_binaries())
    skip();
  write_colour_frames();
  char seg[1100], plate[600], ref[NCAM][600], col[NCAM][600], bad[620];
  snprintf(bad, sizeof bad, "%s/col1/000005.png", dir);
  FILE *t = fopen(bad, "r+b");
  assert_non_null(t);
  assert_int_equal(ftruncate(fileno(t), 40), 0); /* the header, no pixels */
  fclose(t);
  snprintf(seg, sizeof seg, "%s/hullcast-seg", bin);
  snprintf(plate, sizeof plate, "%s/plate.png", dir);
  for (int c = 0; c < NCAM; c++) {
    snprintf(ref[c], sizeof ref[c], "%s/ref%d", dir, c);
    snprintf(col[c], sizeof col[c], "%s/col%d", dir, c);
    char *argv[] = {seg,     "--plate", plate,  "--quiet",
                    "--out", ref[c],    col[c], NULL};
    assert_int_equal(wait_exit(spawn(argv), 20000), c == 1); /* frame 5 */
  }
  int port = free_port();
  fuse_cmd f;
  pid_t fp = start_fuse(&f, port, "inflight", 3, "8000");
  sleep_ms(200);
  node_cmd n[NCAM];
  pid_t np[NCAM];
  for (int c = 0; c < NCAM; c++) {
    static char src[NCAM][620], k[NCAM][12];
    snprintf(src[c], sizeof src[c], "files:%.600s", col[c]);
    snprintf(k[c], sizeof k[c], "%d", c + 1);
    char *extra[] = {"--segment", "--plate",  plate,  "--inflight",
                     k[c],        "--source", src[c], NULL};
    np[c] = start_node_args(&n[c], c, port, 0, extra);
  }
  for (int c = 0; c < NCAM; c++)
    assert_int_equal(wait_exit(np[c], 20000), 0);
  sleep_ms(600);
  kill(fp, SIGTERM);
  assert_int_equal(wait_exit(fp, 5000), 0);
  char *r = slurp(f.report);
  assert_int_equal(num(r, "complete"), NFRAMES - 1);
  for (int c = 0; c < NCAM; c++) {
    const char *e = cam_entry(r, c);
    assert_int_equal(num(e, "accepted"), NFRAMES - (c == 1));
    assert_int_equal(num(e, "late"), 0);
    for (int fr = 0; fr < NFRAMES; fr++) {
      if (fr == 5) /* without camera 1 the host hands it on to nobody */
        continue;
      char a[800], b[800];
      snprintf(a, sizeof a, "%s/cam%02d/%06d.png", f.dump, c, fr);
      snprintf(b, sizeof b, "%.600s/%06d.png", ref[c], fr);
      hc_image ma, mb;
      assert_int_equal(hc_imread(a, &ma, 1), HC_OK);
      assert_int_equal(hc_imread(b, &mb, 1), HC_OK);
      long fg = 0; /* the block is there (not removed as noise) */
      for (int y = 0; y < mb.height; y++)
        for (int x = 0; x < mb.width; x++)
          fg += *hc_image_px(&mb, x, y) == 255;
      assert_true(fg >= 300 && fg <= 360);
      if (tu_mask_diff(&ma, &mb))
        fail_msg("camera %d frame %d: %ld pixels differ from hullcast-seg", c,
                 fr, tu_mask_diff(&ma, &mb));
      hc_image_release(&ma);
      hc_image_release(&mb);
    }
  }
  free(r);
}

/* Appends camera c's silhouette packet for seq (a 16x12 mask) arriving at
 * t_ns to an open take. */
static void append_mask(hc_take *t, int c, uint64_t seq, uint64_t t_ns) {
  hc_image m;
  assert_int_equal(hc_image_new(&m, 16, 12, 1), HC_OK);
  tu_rect(&m, 2 + c, 2, 9, 9, 255, 255, 255);
  uint8_t pay[4096], hdr[HC_PACKET_HEADER_SIZE];
  size_t len;
  assert_int_equal(
      hc_silhouette_encode(NULL, &m, HC_SIL_BINARY, pay, sizeof pay, &len),
      HC_OK);
  hc_packet_header h;
  hc_packet_header_init(&h, HC_MSG_SILHOUETTE, (uint16_t)c, seq, t_ns - 5000000,
                        16, 12);
  assert_int_equal(hc_packet_encode(&h, pay, len, hdr, NULL), HC_OK);
  assert_int_equal(hc_take_append(t, t_ns, hdr, sizeof hdr, pay, len), HC_OK);
  hc_image_release(&m);
}

/* A take of two sessions (two host runs, each numbering frames 0..9 from
 * 3 cameras) with camera 1's packet for frame 5 of the first damaged.
 * The replay skips and counts the damaged record and goes on (it used to
 * stop there and log every record as replayed), and starts a fresh
 * synchroniser at the second session (whose packets were all late):
 * 20 frames, 19 complete, none late. The second session's masks do not
 * overwrite the first's: --dump-masks names them 000000_r1.png and on.
 * Without a marker before the first session (a take recorded as version
 * 1, then appended to), the same. */
static void replay_two_sessions(int mark_first) {
  if (!have_binaries())
    skip();
  char take[700], rep[700], exe[1100], masks[700], m[800];
  snprintf(take, sizeof take, "%s/two%d.take", dir, mark_first);
  snprintf(rep, sizeof rep, "%s/two%d.json", dir, mark_first);
  snprintf(masks, sizeof masks, "%s/two%d-masks", dir, mark_first);
  assert_int_equal(mkdir(masks, 0777), 0);
  snprintf(exe, sizeof exe, "%s/hullcast-fuse", bin);
  off_t bad = 0;
  for (int run = 0; run < 2; run++) {
    hc_take *t;
    assert_int_equal(hc_take_open(&t, take, HC_TAKE_APPEND, NULL), HC_OK);
    uint64_t t0 = 1000000000000ull + (uint64_t)run * 60000000000ull;
    if (run || mark_first)
      assert_int_equal(hc_take_mark_session(t, t0), HC_OK);
    for (uint64_t f = 0; f < 10; f++)
      for (int c = 0; c < NCAM; c++) {
        if (!run && f == 5 && c == 1) {
          struct stat st;
          assert_int_equal(stat(take, &st), 0);
          bad = st.st_size;
        }
        append_mask(t, c, f, t0 + (f * 33 + 1 + (uint64_t)c) * 1000000);
      }
    hc_take_close(t);
  }
  int fd = open(take, O_RDWR);
  assert_true(fd >= 0);
  assert_int_equal(pwrite(fd, "\xde\xad\xbe\xef", 4, bad + 60), 4);
  close(fd);
  char *argv[] = {exe,
                  "--replay",
                  take,
                  "--cameras",
                  "3",
                  "--min-cameras",
                  "1",
                  "--sync-timeout",
                  "100",
                  "--report",
                  rep,
                  "--log-level",
                  "error",
                  "--as-fast-as-possible",
                  "--dump-masks",
                  masks,
                  NULL};
  assert_int_equal(wait_exit(spawn(argv), 10000), 0);
  const char *kept[] = {"000000", "000009", "000000_r1", "000009_r1"};
  for (int k = 0; k < 4; k++) {
    snprintf(m, sizeof m, "%s/cam00/%s.png", masks, kept[k]);
    assert_int_equal(access(m, F_OK), 0);
  }
  snprintf(m, sizeof m, "%s/cam00/000000_r2.png", masks);
  assert_int_not_equal(access(m, F_OK), 0);
  char *r = slurp(rep);
  assert_int_equal(num(r, "seen"), 20);
  assert_int_equal(num(r, "complete"), 19);
  assert_int_equal(num(r, "partial"), 1);
  assert_int_equal(num(r, "late"), 0);
  assert_int_equal(num(r, "records"), 59);
  assert_int_equal(num(r, "damaged"), 1);
  assert_int_equal(num(r, "sessions"), 2);
  free(r);
}

static void test_replay_sessions_damage(void **state) {
  (void)state;
  replay_two_sessions(1);
  replay_two_sessions(0);
}

/* Output paths are checked before the session: a report in a missing
 * folder and a plain file as --dump-masks exit 2 at once (not after
 * --duration). A mask dump that fails while running (camera 0's folder
 * is a plain file) is counted in the report and makes the exit status 1. */
static void test_fuse_outputs(void **state) {
  (void)state;
  if (!have_binaries())
    skip();
  int port = free_port();
  char exe[1100], ep[64], plain[700];
  snprintf(exe, sizeof exe, "%s/hullcast-fuse", bin);
  snprintf(ep, sizeof ep, "tcp://127.0.0.1:%d", port);
  snprintf(plain, sizeof plain, "%s/plain", dir);
  tu_write_text(plain, "x\n");
  char *a1[] = {
      exe,          "--bind", ep,         "--cameras",           "3",
      "--duration", "20",     "--report", "/nonexistent/r.json", NULL};
  assert_int_equal(wait_exit(spawn(a1), 3000), 2);
  char *a2[] = {exe,  "--bind",       ep,    "--cameras", "3", "--duration",
                "20", "--dump-masks", plain, NULL};
  assert_int_equal(wait_exit(spawn(a2), 3000), 2);
  char cam0[700];
  snprintf(cam0, sizeof cam0, "%s/dumpfail-masks", dir);
  mkdir(cam0, 0777);
  snprintf(cam0, sizeof cam0, "%s/dumpfail-masks/cam00", dir);
  tu_write_text(cam0, "not a folder\n");
  fuse_cmd f;
  pid_t fp = start_fuse(&f, port, "dumpfail", 3, "400");
  sleep_ms(200);
  node_cmd n[NCAM];
  for (int c = 0; c < NCAM; c++)
    start_node(&n[c], c, port, 0);
  for (int c = 0; c < NCAM; c++)
    assert_int_equal(wait_exit(n[c].pid, 10000), 0);
  sleep_ms(600);
  kill(fp, SIGTERM);
  assert_int_equal(wait_exit(fp, 5000), 1);
  char *r = slurp(f.report);
  assert_int_equal(num(r, "complete"), NFRAMES);
  assert_int_equal(num(r, "mask_dump_errors"), NFRAMES);
  assert_int_equal(num(r, "record_errors"), 0);
  free(r);
}

/* A bad hullcast-node setting is a usage error, exit status 2, on the
 * command line and in --config alike (a NaN --fps once left the node
 * asleep for good); a slow paced replay stops at once on SIGTERM. */
static void test_node_bad_values(void **state) {
  (void)state;
  if (!have_binaries())
    skip();
  int port = free_port();
  char conf[700];
  snprintf(conf, sizeof conf, "%s/nan.conf", dir);
  tu_write_text(conf, "fps = nan\n");
  static const char *const bad[][2] = {
      {"--camera", "x"},  {"--camera", "-1"}, {"--fps", "nan"},
      {"--fps", "0.005"}, {"--config", NULL},
  };
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
    node_cmd n;
    char *extra[] = {(char *)bad[i][0], bad[i][1] ? (char *)bad[i][1] : conf,
                     NULL};
    start_node_args(&n, 0, port, 0, extra);
    int rc = wait_exit(n.pid, 5000);
    if (rc != 2)
      fail_msg("%s %s: exit status %d", bad[i][0], extra[1], rc);
  }
  node_cmd n;
  char *slow[] = {"--fps", "0.02", NULL};
  start_node_args(&n, 0, port, 0, slow);
  sleep_ms(800);
  kill(n.pid, SIGTERM);
  assert_int_equal(wait_exit(n.pid, 2000), 0);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_every_frame),
      cmocka_unit_test(test_frames_in_flight),
      cmocka_unit_test(test_kill_restart),
      cmocka_unit_test(test_jpeg_request),
      cmocka_unit_test(test_replay_sessions_damage),
      cmocka_unit_test(test_node_bad_values),
      cmocka_unit_test(test_fuse_outputs),
  };
  return cmocka_run_group_tests(tests, setup, teardown);
}
