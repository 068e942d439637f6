/* hullcast-synth: renders studio and outdoor takes with exact ground
 * truth. Option parsing and wiring only; see src/synth/. */
#include <signal.h>
#include <stdio.h>

#include "../src/core/timing.h"
#include "../src/core/log.h"
#include "../src/synth/take.h"
#include "../src/core/heap.h"

/* 1 while a progress line without its newline is on stderr. */
static int progress_open;

static void progress(void *ctx, int done, int total, const char *note) {
  const hc_synth_opts *o = ctx;
  if (o->quiet)
    return;
  fprintf(stderr, "\rhullcast-synth: %d/%d images (%s)%s", done, total, note,
          done == total ? "\n" : "");
  progress_open = done != total;
}

int main(int argc, char **argv) {
  hc_log_set_program("hullcast-synth");
  /* past a file-size limit a write fails (and its file is removed)
   * instead of the process being killed mid-file */
  signal(SIGXFSZ, SIG_IGN);
  hc_heap_retain(); /* per-frame buffers keep their pages */
  hc_synth_opts o;
  int help = 0;
  if (hc_synth_parse(argc, argv, &o, &help) != HC_OK) {
    fprintf(stderr, "hullcast-synth: error: %s\n", hc_last_error());
    return 2;
  }
  if (help) {
    fputs(hc_synth_usage(), stdout);
    return 0;
  }
  uint64_t t0 = hc_now_ns();
  hc_take *t;
  hc_status s = hc_take_new(&t, &o);
  if (s == HC_OK) {
    s = hc_take_write(t, progress, &o);
    hc_take_free(t);
  }
  if (s != HC_OK) {
    fprintf(stderr, "%shullcast-synth: error: %s: %s\n",
            progress_open ? "\n" : "", hc_status_name(s), hc_last_error());
    return s == HC_E_INVAL ? 2 : 1; /* 2: a value or a folder refused */
  }
  double sec = (double)(hc_now_ns() - t0) * 1e-9;
  if (!o.quiet)
    fprintf(stderr,
            "hullcast-synth: %d cameras x %d frames in %.2f s "
            "(%.2f frames/s)\n",
            o.cameras, o.frames, sec, o.frames / sec);
  return 0;
}
