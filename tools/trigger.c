/* hullcast-trigger: drives a GPIO output line with a square wave at a given
 * rate, the frame trigger for rigs without an external sync generator.
 * Option parsing and wiring only; the timing is in src/capture/trigger_out. */
#include <getopt.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "../src/capture/hwutil.h"
#include "../src/capture/trigger_out.h"
#include "../src/core/log.h"

static volatile sig_atomic_t stop_requested;

static void on_signal(int sig) {
  (void)sig;
  stop_requested = 1;
}

static void usage(FILE *f) {
  fprintf(
      f, "usage: hullcast-trigger --chip CHIP --line N [--rate HZ] "
         "[--duty D] [--count N] [--log LEVEL]\n"
         "  --chip CHIP   gpio chip (required): name, path, label or number,\n"
         "                e.g. gpiochip0\n"
         "  --line N      line offset on the chip (e.g. 17)\n"
         "  --rate HZ     pulses per second, 0.01..10000 (default 30)\n"
         "  --duty D      high fraction of a period, above 0, below 1\n"
         "                (default 0.5)\n"
         "  --count N     pulses to send, 0: until SIGINT/SIGTERM (default 0)\n"
         "  --log LEVEL   error|warn|info|debug (default info)\n"
         "Start the nodes first: they number frames from the first edge.\n");
}

static int parse_num(const char *name, const char *s, double *v) {
  char *end;
  *v = strtod(s, &end);
  if (end == s || *end) {
    fprintf(stderr, "hullcast-trigger: --%s: not a number: %s\n", name, s);
    return 0;
  }
  return 1;
}

typedef struct {
  const char *chip;
  double line;
  hc_pulse_config cfg;
} trig_args;

/* 0: run, 1: exit 0 (help), 2: usage error. */
static int parse_args(int argc, char **argv, trig_args *a) {
  static const struct option longs[] = {
      {"chip", required_argument, 0, 'c'},  {"line", required_argument, 0, 'l'},
      {"rate", required_argument, 0, 'r'},  {"duty", required_argument, 0, 'd'},
      {"count", required_argument, 0, 'n'}, {"log", required_argument, 0, 'L'},
      {"help", no_argument, 0, 'h'},        {0, 0, 0, 0}};
  double count = 0;
  a->line = -1;
  a->cfg.rate_hz = 30;
  a->cfg.duty = 0.5;
  for (int c; (c = getopt_long(argc, argv, "h", longs, NULL)) != -1;) {
    int ok = 1;
    switch (c) {
    case 'c':
      a->chip = optarg;
      if (!hc_pulse_chip_ok(optarg)) {
        fprintf(stderr,
                "hullcast-trigger: --chip: empty or over %d characters\n",
                HC_PULSE_CHIP_MAX);
        ok = 0;
      }
      break;
    case 'l':
      ok = parse_num("line", optarg, &a->line);
      break;
    case 'r':
      ok = parse_num("rate", optarg, &a->cfg.rate_hz);
      break;
    case 'd':
      ok = parse_num("duty", optarg, &a->cfg.duty);
      break;
    case 'n':
      ok = parse_num("count", optarg, &count);
      break;
    case 'L': {
      int lv = hc_log_parse_level(optarg);
      if (lv < 0) {
        fprintf(stderr, "hullcast-trigger: --log: unknown level '%s'\n",
                optarg);
        ok = 0;
      } else
        hc_log_set_level((hc_log_level)lv);
      break;
    }
    case 'h':
      usage(stdout);
      return 1;
    default:
      ok = 0;
    }
    if (!ok)
      return 2;
  }
  if (optind < argc || !a->chip || a->line < 0 || a->line > 65535 ||
      a->line != floor(a->line) || !(count >= 0 && count <= 1e15) ||
      count != floor(count)) {
    fprintf(stderr, "hullcast-trigger: need --chip and a --line number; "
                    "--count is a whole number\n");
    return 2;
  }
  a->cfg.count = (uint64_t)count;
  return 0;
}

int main(int argc, char **argv) {
  hc_log_set_program("hullcast-trigger");
  trig_args a = {0};
  int r = parse_args(argc, argv, &a);
  if (r) {
    if (r == 2)
      usage(stderr);
    return r == 1 ? 0 : 2;
  }
  if (hc_pulse_check(&a.cfg) != HC_OK) {
    hc_error("%s", hc_last_error());
    return 2;
  }
  /* No SA_RESTART: the signal ends the sleep and the loop sees the flag. */
  struct sigaction sa;
  memset(&sa, 0, sizeof sa);
  sa.sa_handler = on_signal;
  sigaction(SIGINT, &sa, NULL);
  sigaction(SIGTERM, &sa, NULL);
  hc_pulse_out *out;
  if (hc_pulse_open(&out, a.chip, (unsigned)a.line) != HC_OK) {
    hc_error("%s", hc_last_error());
    return 1;
  }
  hc_info("%s:%u: %.3f Hz, duty %.2f, %s", a.chip, (unsigned)a.line,
          a.cfg.rate_hz, a.cfg.duty, a.cfg.count ? "counted" : "until stopped");
  uint64_t sent = 0, late = 0;
  /* Start a few ms ahead so that the first period is whole. */
  uint64_t start = hc_clock_ns(CLOCK_MONOTONIC) + 5000000u;
  hc_status st =
      hc_pulse_run(out, &a.cfg, start, &stop_requested, &sent, &late);
  hc_pulse_close(out);
  if (st != HC_OK)
    hc_error("%s", hc_last_error());
  hc_info("%llu pulses sent, %llu of them late", (unsigned long long)sent,
          (unsigned long long)late);
  return st == HC_OK ? 0 : 1;
}
