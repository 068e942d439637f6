/* hullcast-fuse: the fusion host. Receiving side (--bind / --replay) in
 * src/net/fuse.c, its options in src/net/fuse_opts.c; offline
 * reconstruction (--masks) in offline.c. */
#include <getopt.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../core/log.h"
#include "../net/control.h"
#include "../net/fuse.h"
#include "../net/fuse_opts.h"
#include "../net/transport.h"
#include "offline.h"
#include "recon.h"
#include "../core/heap.h"

static volatile sig_atomic_t stop_flag;
static void on_signal(int sig) {
  (void)sig;
  stop_flag = 1;
}

static int fail(const char *what, int rc) {
  fprintf(stderr, "hullcast-fuse: error: %s%s%s\n", what, *what ? ": " : "",
          hc_last_error());
  return rc;
}

enum { O_CONFIG = 1000, O_HELP, O_BASE };

/* --config, --help, then every option of fuse_opts by name. */
static struct option *long_options(void) {
  const char *const *names = hc_fuse_option_names();
  int n = 0;
  while (names[n])
    n++;
  struct option *o = calloc((size_t)n + 3, sizeof *o);
  if (!o)
    return NULL;
  o[0] = (struct option){"config", 1, 0, O_CONFIG};
  o[1] = (struct option){"help", 0, 0, O_HELP};
  for (int i = 0; i < n; i++)
    o[i + 2] = (struct option){names[i], hc_fuse_option_has_arg(names[i]), 0,
                               O_BASE + i};
  return o;
}

/* Pass 1 reads --config (so the command line, pass 2, overrides it). */
static int parse(int argc, char **argv, const struct option *o,
                 hc_fuse_options *fo, int pass) {
  optind = 1;
  for (int ch; (ch = getopt_long(argc, argv, "h", o, NULL)) != -1;) {
    if (ch == 'h' || ch == O_HELP) {
      hc_fuse_usage(stdout);
      exit(0);
    }
    if (ch == '?')
      return 2;
    if (pass == 1 && ch == O_CONFIG && hc_fuse_read_config(fo, optarg) != HC_OK)
      return fail("", 2);
    if (pass == 2 && ch >= O_BASE &&
        hc_fuse_option(fo, o[ch - O_BASE + 2].name, optarg) != HC_OK)
      return fail("", 2);
  }
  if (optind < argc) {
    fprintf(stderr, "hullcast-fuse: unexpected argument '%s'\n", argv[optind]);
    return 2;
  }
  return 0;
}

static int run(hc_fuse_options *o) {
  hc_fuse_config *c = &o->fuse;
  hc_fuse_recon recon = {0};
  if (o->rig) {
    if (o->carve)
      o->hull.core = HC_CORE_CARVE;
    if (hc_fuse_recon_open(&recon, o->rig, c->cameras, o->out, &o->hull,
                           o->obj) != HC_OK)
      return fail("", 1);
    recon.preview = o->preview;
    recon.replay = c->replay != NULL;
    c->handoff = hc_fuse_recon_handoff;
    c->handoff_user = &recon;
    c->handoff_counts = &recon.counts;
    c->sizes = recon.sizes;
  }
  hc_control_pub_options po = {o->control, c->server_keys, c->allowed_keys};
  hc_status s = o->control ? hc_control_pub_new(&c->control, &po) : HC_OK;
  if (s == HC_OK && c->control)
    hc_info("control channel on %s", hc_control_pub_endpoint(c->control));
  if (s == HC_OK)
    s = hc_fuse_run(c, &stop_flag);
  int rc = s == HC_OK ? 0 : fail("", 1);
  hc_control_pub_free(c->control);
  if (o->rig && hc_fuse_recon_finish(&recon) != HC_OK)
    rc = fail("", 1);
  hc_fuse_recon_close(&recon);
  hc_zmq_shutdown();
  return rc;
}

/* Whatever went to stdout (JSON lines, --report -) and was lost is lost
 * output: exit status 1 unless the run already failed. */
int main(int argc, char **argv) {
  hc_log_set_program("hullcast-fuse");
  signal(SIGXFSZ, SIG_IGN); /* a write past ulimit -f fails, named */
  hc_heap_retain();         /* per-frame buffers keep their pages */
  for (int i = 1; i < argc; i++)
    if (!strcmp(argv[i], "--masks") || !strncmp(argv[i], "--masks=", 8))
      return hc_stdout_status(hc_fuse_offline_main(argc, argv));
  hc_fuse_options fo;
  hc_fuse_options_defaults(&fo);
  struct option *o = long_options();
  if (!o)
    return 1;
  int rc = parse(argc, argv, o, &fo, 1);
  if (!rc)
    rc = parse(argc, argv, o, &fo, 2);
  free(o);
  if (!rc && (hc_fuse_options_check(&fo) != HC_OK ||
              hc_fuse_check_paths(&fo) != HC_OK))
    rc = fail("", 2);
  if (!rc) {
    struct sigaction sa = {0};
    sa.sa_handler = on_signal; /* no SA_RESTART: the receive wait returns */
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    rc = run(&fo);
  }
  hc_fuse_options_release(&fo);
  return hc_stdout_status(rc);
}
