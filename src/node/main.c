/* hullcast-node: one per camera. Option parsing and wiring only; the work
 * is in src/net/node*.c. */
#include <getopt.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../core/log.h"
#include "../net/node.h"
#include "../net/transport.h"
#include "../seg/options.h"
#include "../core/heap.h"

static volatile sig_atomic_t stop_flag;
static void on_signal(int sig) {
  (void)sig;
  stop_flag = 1;
}

static int fail(const char *what, int rc) {
  fprintf(stderr, "hullcast-node: error: %s%s%s\n", what, *what ? ": " : "",
          hc_last_error());
  return rc;
}

enum { O_CONFIG = 1000, O_GENKEY, O_HELP, O_BASE };

/* Long options: --config, --gen-key, --help, then the node's names and
 * the segmentation options, all handed to hc_node_option by name. */
static struct option *long_options(void) {
  const char *const *nn = hc_node_option_names();
  const hc_seg_option *so;
  int nnode = 0, nseg = hc_seg_options(&so);
  while (nn[nnode])
    nnode++;
  struct option *o = calloc((size_t)(nnode + nseg + 4), sizeof *o);
  if (!o)
    return NULL;
  int k = 0;
  o[k++] = (struct option){"config", 1, 0, O_CONFIG};
  o[k++] = (struct option){"gen-key", 1, 0, O_GENKEY};
  o[k++] = (struct option){"help", 0, 0, O_HELP};
  for (int i = 0; i < nnode; i++, k++)
    o[k] = (struct option){nn[i], hc_node_option_has_arg(nn[i]), 0, O_BASE + k};
  for (int i = 0; i < nseg; i++, k++)
    o[k] = (struct option){so[i].name, so[i].has_arg, 0, O_BASE + k};
  return o;
}

/* Pass 1 reads --config (the file first, so flags override it) and the
 * one-shot actions; pass 2 applies everything else. */
static int parse(int argc, char **argv, struct option *o, hc_node_config *c,
                 int pass) {
  optind = 1;
  for (int ch; (ch = getopt_long(argc, argv, "h", o, NULL)) != -1;) {
    if (ch == 'h' || ch == O_HELP) {
      hc_node_usage(stdout);
      exit(0);
    }
    if (ch == '?')
      return 2;
    /* A bad setting is a usage error (2), as hc_node_check's are. */
    if (pass == 1 && ch == O_CONFIG && hc_node_read_config(c, optarg) != HC_OK)
      return fail("config", 2);
    if (pass == 1 && ch == O_GENKEY) {
      char pub[HC_Z85_KEY_LEN + 1];
      if (hc_curve_write_keypair(optarg, pub) != HC_OK)
        exit(fail("gen-key", 1));
      printf("%s\n", pub); /* the one copy of the public key */
      exit(hc_stdout_status(0));
    }
    if (pass == 2 && ch >= O_BASE &&
        hc_node_option(c, o[ch - O_BASE].name, optarg) != HC_OK)
      return fail("", 2);
  }
  if (optind < argc) {
    fprintf(stderr, "hullcast-node: unexpected argument '%s'\n", argv[optind]);
    return 2;
  }
  return 0;
}

int main(int argc, char **argv) {
  hc_log_set_program("hullcast-node");
  hc_heap_retain(); /* per-frame buffers keep their pages */
  hc_node_config c;
  hc_node_config_defaults(&c);
  struct option *o = long_options();
  if (!o)
    return 1;
  int rc = parse(argc, argv, o, &c, 1);
  if (!rc)
    rc = parse(argc, argv, o, &c, 2);
  free(o);
  if (rc)
    return rc;
  if (hc_node_check(&c) != HC_OK)
    return fail("", 2);
  struct sigaction sa = {0};
  sa.sa_handler = on_signal; /* no SA_RESTART: waits return on a signal */
  sigaction(SIGINT, &sa, NULL);
  sigaction(SIGTERM, &sa, NULL);
  signal(SIGPIPE, SIG_IGN);
  hc_node_result r;
  hc_status s = hc_node_run(&c, &stop_flag, &r);
  hc_info("camera %d: %ld frames, %llu frames skipped, %llu messages sent, "
          "%llu dropped, %ld colour frames, %llu colour requests, %llu bad "
          "control messages%s",
          c.camera, r.frames, r.skipped, r.sent, r.dropped, r.jpegs, r.requests,
          r.control_bad,
          stop_flag ? " (stopped by signal)"
          : r.eof   ? " (end of replay)"
                    : "");
  hc_zmq_shutdown();
  /* A selector that matches nothing is a bad value, found before the
   * node started. */
  return s == HC_OK ? 0 : fail("", s == HC_E_NOMATCH ? 2 : 1);
}
