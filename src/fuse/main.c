/* hullcast-fuse: the fusion host. Receiving side (--bind / --replay) in
 * src/net/fuse.c; offline reconstruction (--masks) in offline.c. */
#include <getopt.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../core/log.h"
#include "../net/fuse.h"
#include "../net/transport.h"
#include "offline.h"
#include "recon.h"

static volatile sig_atomic_t stop_flag;
static void on_signal(int sig) {
  (void)sig;
  stop_flag = 1;
}

static void usage(FILE *to) {
  fprintf(to,
          "usage: hullcast-fuse --bind tcp://HOST:PORT --cameras N [--min-cameras M]\n"
          "         [--sync-timeout MS] [--dump-masks DIR] [--record FILE]\n"
          "         [--report FILE.json] [--curve-keys F --curve-allowed F]\n"
          "       hullcast-fuse --replay FILE [--as-fast-as-possible] --cameras N ...\n"
          "       hullcast-fuse --rig R --masks PATTERN --out DIR   (offline hull)\n"
          "  with --rig R.yml --out DIR (network or replay): a visual hull per\n"
          "  handed-off frame, DIR/frame_%%06d.ply and a JSON line per frame;\n"
          "  --grid N (cells on the longest side, default 128) | --voxel SIZE,\n"
          "  --bbox x0,y0,z0,x1,y1,z1, --obj, --carve (voxel carving instead)\n\n"
          "  --min-cameras M        hand off frames with at least M cameras (default N)\n"
          "  --sync-timeout MS      wait per frame (default 1.5 estimated periods)\n"
          "  --dump-masks DIR       DIR/camCC/SEQUENCE.png per handed-off frame\n"
          "  --record FILE          append every valid packet to a take file\n"
          "  --replay FILE          feed a take back (recorded pace)\n"
          "  --as-fast-as-possible  replay without pacing\n"
          "  --report FILE.json     counts at the end ('-': stdout)\n"
          "  --duration S           stop after S seconds\n"
          "  --curve-keys F         CURVE: this host's key pair file\n"
          "  --curve-allowed F      CURVE: allowed node public keys, one a line\n"
          "  --log-level L          error | warn | info | debug\n"
          "On SIGINT/SIGTERM and at the end of a replay the report is written\n"
          "and the exit status is 0.\n");
}

static int number(const char *s, double lo, double hi, double *out) {
  char *end;
  double v = strtod(s, &end);
  if (end == s || *end || v < lo || v > hi)
    return -1;
  *out = v;
  return 0;
}

static int bad(const char *opt, const char *v) {
  fprintf(stderr, "hullcast-fuse: bad value '%s' for --%s (see --help)\n", v,
          opt);
  return 2;
}

typedef struct {
  const char *rig, *out;
  int obj, carve;
  hc_hull_opts hull;
} recon_args;

static int parse_bbox(const char *s, hc_hull_opts *o) {
  double b[6];
  char tail;
  if (sscanf(s, "%lf,%lf,%lf,%lf,%lf,%lf%c", &b[0], &b[1], &b[2], &b[3],
             &b[4], &b[5], &tail) != 6)
    return -1;
  for (int i = 0; i < 3; i++) {
    if (!(b[i] < b[i + 3]))
      return -1;
    o->lo[i] = b[i];
    o->hi[i] = b[i + 3];
  }
  o->have_box = 1;
  return 0;
}

static int parse(int argc, char **argv, hc_fuse_config *c, recon_args *ra) {
  static const struct option o[] = {
      {"bind", 1, 0, 'b'},        {"cameras", 1, 0, 'n'},
      {"min-cameras", 1, 0, 'm'}, {"sync-timeout", 1, 0, 't'},
      {"dump-masks", 1, 0, 'd'},  {"record", 1, 0, 'r'},
      {"replay", 1, 0, 'p'},      {"as-fast-as-possible", 0, 0, 'f'},
      {"report", 1, 0, 'j'},      {"duration", 1, 0, 'D'},
      {"curve-keys", 1, 0, 'k'},  {"curve-allowed", 1, 0, 'a'},
      {"log-level", 1, 0, 'l'},   {"help", 0, 0, 'h'},
      {"rig", 1, 0, 'R'},         {"out", 1, 0, 'o'},
      {"grid", 1, 0, 'g'},        {"voxel", 1, 0, 'v'},
      {"bbox", 1, 0, 'x'},        {"obj", 0, 0, 'O'},
      {"carve", 0, 0, 'C'},       {0, 0, 0, 0}};
  double v;
  for (int ch; (ch = getopt_long(argc, argv, "h", o, NULL)) != -1;) {
    switch (ch) {
    case 'b': c->bind = optarg; break;
    case 'n':
      if (number(optarg, 1, 256, &v)) return bad("cameras", optarg);
      c->cameras = (int)v;
      break;
    case 'm':
      if (number(optarg, 1, 256, &v)) return bad("min-cameras", optarg);
      c->min_cameras = (int)v;
      break;
    case 't':
      if (number(optarg, 0.001, 60000, &v)) return bad("sync-timeout", optarg);
      c->sync_timeout_ms = v;
      break;
    case 'd': c->dump_masks = optarg; break;
    case 'r': c->record = optarg; break;
    case 'p': c->replay = optarg; break;
    case 'f': c->as_fast_as_possible = 1; break;
    case 'j': c->report = optarg; break;
    case 'D':
      if (number(optarg, 0.001, 1e7, &v)) return bad("duration", optarg);
      c->duration_s = v;
      break;
    case 'k': c->server_keys = optarg; break;
    case 'a': c->allowed_keys = optarg; break;
    case 'l':
      if (hc_log_parse_level(optarg) < 0) return bad("log-level", optarg);
      hc_log_set_level((hc_log_level)hc_log_parse_level(optarg));
      break;
    case 'R': ra->rig = optarg; break;
    case 'o': ra->out = optarg; break;
    case 'g':
      if (number(optarg, 8, 2048, &v)) return bad("grid", optarg);
      ra->hull.cells = (int)v;
      break;
    case 'v':
      if (number(optarg, 1e-9, 1e9, &v)) return bad("voxel", optarg);
      ra->hull.voxel = v;
      break;
    case 'x':
      if (parse_bbox(optarg, &ra->hull)) return bad("bbox", optarg);
      break;
    case 'O': ra->obj = 1; break;
    case 'C': ra->carve = 1; break;
    case 'h': usage(stdout); exit(0);
    default: return 2;
    }
  }
  if (optind < argc)
    return bad("(argument)", argv[optind]);
  if (!c->cameras) {
    fprintf(stderr, "hullcast-fuse: --cameras N is required (see --help)\n");
    return 2;
  }
  if (c->min_cameras > c->cameras)
    return bad("min-cameras", "more than --cameras");
  if (!ra->rig != !ra->out) {
    fprintf(stderr, "hullcast-fuse: --rig and --out go together (see --help)\n");
    return 2;
  }
  return 0;
}

int main(int argc, char **argv) {
  for (int i = 1; i < argc; i++)
    if (!strcmp(argv[i], "--masks") || !strncmp(argv[i], "--masks=", 8))
      return hc_fuse_offline_main(argc, argv);
  hc_fuse_config c = {0};
  recon_args ra = {0};
  hc_hull_opts_default(&ra.hull);
  int rc = parse(argc, argv, &c, &ra);
  if (rc)
    return rc;
  hc_fuse_recon recon = {0};
  if (ra.rig) {
    if (ra.carve)
      ra.hull.core = HC_CORE_CARVE;
    if (hc_fuse_recon_open(&recon, ra.rig, c.cameras, ra.out, &ra.hull,
                           ra.obj) != HC_OK) {
      fprintf(stderr, "hullcast-fuse: error: %s\n", hc_last_error());
      return 1;
    }
    c.handoff = hc_fuse_recon_handoff;
    c.handoff_user = &recon;
  }
  struct sigaction sa = {0};
  sa.sa_handler = on_signal; /* no SA_RESTART: the receive wait returns */
  sigaction(SIGINT, &sa, NULL);
  sigaction(SIGTERM, &sa, NULL);
  hc_status s = hc_fuse_run(&c, &stop_flag);
  hc_fuse_recon_close(&recon);
  hc_zmq_shutdown();
  if (s != HC_OK) {
    fprintf(stderr, "hullcast-fuse: error: %s\n", hc_last_error());
    return 1;
  }
  return 0;
}
