/* libgpiod trigger input and the trigger generator against a fake GPIO
 * chip, and the clock trigger against a fake system clock: libgpiod,
 * clock_nanosleep, clock_gettime and nanosleep are wrapped at link time
 * (-Wl,--wrap=gpiod_chip_open_lookup,--wrap=gpiod_chip_close,
 * --wrap=gpiod_chip_num_lines,--wrap=gpiod_chip_get_line,
 * --wrap=gpiod_line_request_rising_edge_events,
 * --wrap=gpiod_line_request_output,--wrap=gpiod_line_set_value,
 * --wrap=gpiod_line_event_wait,--wrap=gpiod_line_event_read,
 * --wrap=gpiod_line_release,--wrap=clock_nanosleep,--wrap=clock_gettime,
 * --wrap=nanosleep). */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <errno.h>
#include <gpiod.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "../src/capture/hwutil.h"
#include "../src/capture/trigger.h"
#include "../src/capture/trigger_out.h"
#include "../src/core/log.h"
#include "testutil.h"

#define MS 1000000ull

/* Scripted results of gpiod_line_event_wait / _read. */
enum { EV_EDGE = 1, EV_FALLING, EV_WAIT_EINTR, EV_WAIT_EIO, EV_READ_EAGAIN };

static struct fake {
  int no_chip, busy, output_fails;
  unsigned nlines;
  char chip_name[64];
  unsigned offset;
  char consumer[64];
  int chip_open, requested, released, output;
  int value, values[64], nvalues;
  int ev[64], nev, pos;
  uint64_t ev_ns[64];
  int pending_read; /* 1 after a wait that reported an event */
  int wait_null;
  struct timespec wait_timeout;
  uint64_t sleeps[64];
  int nsleeps, intr_at; /* clock_nanosleep call (1-based) that gets EINTR */
  volatile sig_atomic_t *stop;
  /* The fake system clock (when fake_real): CLOCK_REALTIME reads real_ns;
   * sleeps move it on and add to slept_ns (the time that really passes);
   * the clock sleep numbered step_at (1-based) sees it step by step_ns. */
  int fake_real, clock_sleeps, step_at;
  uint64_t real_ns, slept_ns;
  int64_t step_ns;
} F;
static int chip_token, line_token;

static void fake_reset(void) {
  memset(&F, 0, sizeof F);
  F.nlines = 54;
}

struct gpiod_chip *__wrap_gpiod_chip_open_lookup(const char *descr) {
  snprintf(F.chip_name, sizeof F.chip_name, "%s", descr);
  if (F.no_chip) {
    errno = ENOENT;
    return NULL;
  }
  F.chip_open++;
  return (struct gpiod_chip *)&chip_token;
}

void __wrap_gpiod_chip_close(struct gpiod_chip *chip) {
  assert_ptr_equal(chip, &chip_token);
  F.chip_open--;
}

unsigned int __wrap_gpiod_chip_num_lines(struct gpiod_chip *chip) {
  assert_ptr_equal(chip, &chip_token);
  return F.nlines;
}

struct gpiod_line *__wrap_gpiod_chip_get_line(struct gpiod_chip *chip,
                                              unsigned int offset) {
  assert_ptr_equal(chip, &chip_token);
  F.offset = offset;
  if (offset >= F.nlines) {
    errno = EINVAL;
    return NULL;
  }
  return (struct gpiod_line *)&line_token;
}

int __wrap_gpiod_line_request_rising_edge_events(struct gpiod_line *line,
                                                 const char *consumer) {
  assert_ptr_equal(line, &line_token);
  snprintf(F.consumer, sizeof F.consumer, "%s", consumer);
  if (F.busy) {
    errno = EBUSY;
    return -1;
  }
  F.requested = 1;
  return 0;
}

int __wrap_gpiod_line_request_output(struct gpiod_line *line,
                                     const char *consumer, int default_val) {
  assert_ptr_equal(line, &line_token);
  snprintf(F.consumer, sizeof F.consumer, "%s", consumer);
  if (F.output_fails) {
    errno = EPERM;
    return -1;
  }
  F.output = F.requested = 1;
  F.value = default_val;
  return 0;
}

int __wrap_gpiod_line_set_value(struct gpiod_line *line, int value) {
  assert_ptr_equal(line, &line_token);
  assert_true(F.output);
  F.value = value;
  if (F.nvalues < 64)
    F.values[F.nvalues++] = value;
  return 0;
}

void __wrap_gpiod_line_release(struct gpiod_line *line) {
  assert_ptr_equal(line, &line_token);
  F.released++;
  F.requested = F.output = 0;
}

int __wrap_gpiod_line_event_wait(struct gpiod_line *line,
                                 const struct timespec *timeout) {
  assert_ptr_equal(line, &line_token);
  assert_true(F.requested);
  F.wait_null = timeout == NULL;
  if (timeout)
    F.wait_timeout = *timeout;
  if (F.pos >= F.nev)
    return 0; /* nothing comes: timeout */
  int ev = F.ev[F.pos];
  if (ev == EV_WAIT_EINTR || ev == EV_WAIT_EIO) {
    F.pos++;
    errno = ev == EV_WAIT_EINTR ? EINTR : EIO;
    return -1;
  }
  F.pending_read = 1;
  return 1;
}

int __wrap_gpiod_line_event_read(struct gpiod_line *line,
                                 struct gpiod_line_event *event) {
  assert_ptr_equal(line, &line_token);
  assert_true(F.pending_read); /* read only after a wait said ready */
  F.pending_read = 0;
  int i = F.pos++;
  if (F.ev[i] == EV_READ_EAGAIN) {
    errno = EAGAIN;
    return -1;
  }
  event->event_type = F.ev[i] == EV_FALLING ? GPIOD_LINE_EVENT_FALLING_EDGE
                                            : GPIOD_LINE_EVENT_RISING_EDGE;
  event->ts.tv_sec = (time_t)(F.ev_ns[i] / 1000000000u);
  event->ts.tv_nsec = (long)(F.ev_ns[i] % 1000000000u);
  return 0;
}

int __real_clock_gettime(clockid_t clock, struct timespec *ts);
int __wrap_clock_gettime(clockid_t clock, struct timespec *ts) {
  if (!F.fake_real || clock != CLOCK_REALTIME)
    return __real_clock_gettime(clock, ts);
  ts->tv_sec = (time_t)(F.real_ns / 1000000000u);
  ts->tv_nsec = (long)(F.real_ns % 1000000000u);
  return 0;
}

static uint64_t ts_ns(const struct timespec *t) {
  return (uint64_t)t->tv_sec * 1000000000u + (uint64_t)t->tv_nsec;
}

int __real_nanosleep(const struct timespec *req, struct timespec *rem);
int __wrap_nanosleep(const struct timespec *req, struct timespec *rem) {
  if (!F.fake_real)
    return __real_nanosleep(req, rem);
  F.real_ns += ts_ns(req);
  F.slept_ns += ts_ns(req);
  return 0;
}

/* A clock sleep with the fake clock: a duration on the monotonic clock
 * passes as it is (a step meanwhile moves the system clock only); a sleep
 * to a CLOCK_REALTIME time lasts until the clock, stepped, gets there. */
static int fake_clock_sleep(clockid_t clock, int flags,
                            const struct timespec *req) {
  int step = ++F.clock_sleeps == F.step_at;
  if (clock == CLOCK_MONOTONIC && flags == 0) {
    F.real_ns += ts_ns(req);
    F.slept_ns += ts_ns(req);
    if (step)
      F.real_ns += (uint64_t)F.step_ns;
    return 0;
  }
  assert_int_equal(clock, CLOCK_REALTIME);
  assert_int_equal(flags, TIMER_ABSTIME);
  if (step)
    F.real_ns += (uint64_t)F.step_ns;
  if (ts_ns(req) > F.real_ns) {
    F.slept_ns += ts_ns(req) - F.real_ns;
    F.real_ns = ts_ns(req);
  }
  return 0;
}

int __wrap_clock_nanosleep(clockid_t clock, int flags,
                           const struct timespec *req, struct timespec *rem) {
  (void)rem;
  if (F.fake_real)
    return fake_clock_sleep(clock, flags, req);
  assert_int_equal(clock, CLOCK_MONOTONIC);
  assert_int_equal(flags, TIMER_ABSTIME);
  uint64_t t = (uint64_t)req->tv_sec * 1000000000u + (uint64_t)req->tv_nsec;
  if (F.nsleeps < 64)
    F.sleeps[F.nsleeps] = t;
  if (++F.nsleeps == F.intr_at) {
    *F.stop = 1; /* as the SIGINT handler would */
    return EINTR;
  }
  return 0;
}

static void add_event(int kind, uint64_t ns) {
  F.ev[F.nev] = kind;
  F.ev_ns[F.nev++] = ns;
}

static int setup(void **state) {
  (void)state;
  fake_reset();
  return 0;
}

static hc_trigger *open_ok(void) {
  hc_trigger *t = NULL;
  if (hc_trigger_open_gpiod(&t, "gpiochip0", 17) != HC_OK)
    fail_msg("open: %s", hc_last_error());
  assert_string_equal(F.chip_name, "gpiochip0");
  assert_int_equal(F.offset, 17);
  assert_string_equal(F.consumer, "hullcast-node");
  assert_true(F.requested);
  return t;
}

static void close_and_check(hc_trigger *t) {
  hc_trigger_close(t);
  assert_int_equal(F.chip_open, 0);
  assert_int_equal(F.released, 1);
}

/* ---- trigger input ---- */

static void test_open_errors(void **state) {
  (void)state;
  hc_trigger *t = (hc_trigger *)1;
  F.no_chip = 1;
  assert_int_equal(hc_trigger_open_gpiod(&t, "gpiochip9", 17), HC_E_IO);
  assert_null(t);
  assert_non_null(strstr(hc_last_error(), "gpiochip9"));
  assert_non_null(strstr(hc_last_error(), strerror(ENOENT)));

  fake_reset();
  assert_int_equal(hc_trigger_open_gpiod(&t, "gpiochip0", 99), HC_E_INVAL);
  assert_non_null(strstr(hc_last_error(), "no line 99 (54 lines)"));
  assert_int_equal(F.chip_open, 0);

  fake_reset();
  F.busy = 1;
  assert_int_equal(hc_trigger_open_gpiod(&t, "gpiochip0", 17), HC_E_IO);
  assert_non_null(strstr(hc_last_error(), "gpiochip0:17"));
  assert_non_null(strstr(hc_last_error(), "another program"));
  assert_int_equal(F.chip_open, 0);

  assert_int_equal(hc_trigger_open_gpiod(&t, "", 17), HC_E_INVAL);
  assert_int_equal(hc_trigger_open_gpiod(&t, NULL, 17), HC_E_INVAL);
}

/* Five edges 10 ms apart, stamped on the monotonic clock (Linux >= 5.7):
 * sequences 0..4, and CLOCK_REALTIME stamps 10 ms apart, the first one
 * 1 s before the realtime now. */
static void test_sequence_and_monotonic_stamps(void **state) {
  (void)state;
  uint64_t t0 = hc_clock_ns(CLOCK_MONOTONIC) - 1000 * MS;
  for (int k = 0; k < 5; k++)
    add_event(EV_EDGE, t0 + (uint64_t)k * 10 * MS);
  hc_trigger *t = open_ok();
  uint64_t real = hc_clock_ns(CLOCK_REALTIME), prev = 0;
  for (uint64_t k = 0; k < 5; k++) {
    uint64_t seq = 99, ts = 0;
    int to = 1;
    assert_int_equal(hc_trigger_wait(t, 1000, &seq, &ts, &to), HC_OK);
    assert_false(to);
    assert_int_equal(seq, k);
    if (k == 0) {
      int64_t off = (int64_t)(real - 1000 * MS) - (int64_t)ts;
      assert_true(off > -(int64_t)(50 * MS) && off < (int64_t)(50 * MS));
    } else {
      int64_t d = (int64_t)(ts - prev) - (int64_t)(10 * MS);
      assert_true(d > -100000 && d < 100000); /* 0.1 ms: clock reads */
    }
    prev = ts;
  }
  close_and_check(t);
}

/* Older kernels stamp with CLOCK_REALTIME: the stamp passes unchanged. */
static void test_realtime_stamps(void **state) {
  (void)state;
  uint64_t r = hc_clock_ns(CLOCK_REALTIME) - 1000 * MS;
  add_event(EV_EDGE, r);
  hc_trigger *t = open_ok();
  uint64_t seq, ts;
  int to;
  assert_int_equal(hc_trigger_wait(t, 1000, &seq, &ts, &to), HC_OK);
  assert_int_equal(ts, r);
  assert_int_equal(seq, 0);
  close_and_check(t);
}

/* A wait of 250 ms passes 250 ms (less what has gone by) to libgpiod and
 * reports the timeout; -1 waits forever (NULL timeout). */
static void test_timeouts(void **state) {
  (void)state;
  hc_trigger *t = open_ok();
  uint64_t seq = 7, ts = 7;
  int to = 0;
  assert_int_equal(hc_trigger_wait(t, 250, &seq, &ts, &to), HC_OK);
  assert_true(to);
  assert_int_equal(seq, 7); /* untouched */
  assert_false(F.wait_null);
  assert_int_equal(F.wait_timeout.tv_sec, 0);
  assert_true(F.wait_timeout.tv_nsec > 200 * (long)MS &&
              F.wait_timeout.tv_nsec <= 250 * (long)MS);
  assert_int_equal(hc_trigger_wait(t, 0, &seq, &ts, &to), HC_OK);
  assert_true(to);
  add_event(EV_EDGE, hc_clock_ns(CLOCK_MONOTONIC));
  assert_int_equal(hc_trigger_wait(t, -1, &seq, &ts, &to), HC_OK);
  assert_true(F.wait_null);
  assert_false(to);
  assert_int_equal(seq, 0); /* timeouts do not count */
  close_and_check(t);
}

/* EINTR from the wait and EAGAIN from the read are retried; a falling edge
 * is no frame; EIO fails naming the line. */
static void test_retries_and_errors(void **state) {
  (void)state;
  uint64_t now = hc_clock_ns(CLOCK_MONOTONIC);
  add_event(EV_WAIT_EINTR, 0);
  add_event(EV_READ_EAGAIN, 0);
  add_event(EV_FALLING, now);
  add_event(EV_EDGE, now + MS);
  add_event(EV_WAIT_EIO, 0);
  hc_trigger *t = open_ok();
  uint64_t seq, ts;
  int to;
  assert_int_equal(hc_trigger_wait(t, 1000, &seq, &ts, &to), HC_OK);
  assert_int_equal(seq, 0);
  assert_int_equal(F.pos, 4);
  assert_int_equal(hc_trigger_wait(t, 1000, &seq, &ts, &to), HC_E_IO);
  assert_non_null(strstr(hc_last_error(), "gpiochip0:17"));
  assert_non_null(strstr(hc_last_error(), strerror(EIO)));
  close_and_check(t);
}

/* Edges lost in the kernel's queue: after 10 edges 10 ms apart (period
 * learnt: 10 ms), a 30 ms gap means 2 edges went by, so the sequence goes
 * 9 -> 12; a 31.4 ms gap rounds to 3 periods as well (13 -> 16). A 2 s
 * gap (200 periods) is a stopped trigger: the sequence goes on by one. */
static void test_lost_edges(void **state) {
  (void)state;
  uint64_t t = hc_clock_ns(CLOCK_MONOTONIC) - 5000 * MS;
  const uint64_t steps[] = {0,  10, 10, 10, 10, 10, 10,   10,
                            10, 10, 30, 10, 31, 10, 2000, 10};
  const uint64_t want[] = {0, 1, 2,  3,  4,  5,  6,  7,
                           8, 9, 12, 13, 16, 17, 18, 19};
  for (int k = 0; k < 16; k++) {
    t += steps[k] * MS + (k == 12 ? 400000u : 0u);
    add_event(EV_EDGE, t);
  }
  hc_trigger *tr = open_ok();
  for (int k = 0; k < 16; k++) {
    uint64_t seq, ts;
    int to;
    assert_int_equal(hc_trigger_wait(tr, 1000, &seq, &ts, &to), HC_OK);
    if (seq != want[k])
      fail_msg("edge %d: sequence %llu, want %llu", k, (unsigned long long)seq,
               (unsigned long long)want[k]);
  }
  close_and_check(tr);
}

/* ---- trigger generator ---- */

/* 30 Hz, duty 0.25, from 1 s: pulse 0 rises at 1 s and falls 1/120 s
 * later (8333333.3 ns -> 8333333); pulse 3 rises 3/30 = 0.1 s after the
 * start; pulse 30 exactly 1 s after. */
static void test_pulse_deadlines(void **state) {
  (void)state;
  hc_pulse_config c = {30, 0.25, 0};
  const uint64_t s = 1000000000u;
  assert_int_equal(hc_pulse_edge_ns(&c, s, 0, 0), s);
  assert_int_equal(hc_pulse_edge_ns(&c, s, 0, 1), s + 8333333u);
  assert_int_equal(hc_pulse_edge_ns(&c, s, 3, 0), s + 100000000u);
  assert_int_equal(hc_pulse_edge_ns(&c, s, 30, 0), s + 1000000000u);
  /* A day at 30 Hz: still exact to the nanosecond (2592000 periods). */
  assert_int_equal(hc_pulse_edge_ns(&c, 0, 2592000, 0), 86400000000000ull);
}

static void test_pulse_check(void **state) {
  (void)state;
  /* Below 0.01 Hz (1e-10 overflowed the deadlines) is refused too. */
  const hc_pulse_config bad[] = {
      {0, 0.5, 0},      {-1, 0.5, 0},    {20000, 0.5, 0},
      {30, 0, 0},       {30, 1, 0},      {10000, 0.05, 0},
      {0.0099, 0.5, 0}, {1e-12, 0.5, 0}, {(double)NAN, 0.5, 0}};
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++)
    assert_int_equal(hc_pulse_check(&bad[i]), HC_E_INVAL);
  const hc_pulse_config ok[] = {{30, 0.5, 0}, {0.01, 0.5, 0}, {10000, 0.5, 0}};
  for (size_t i = 0; i < sizeof ok / sizeof ok[0]; i++)
    assert_int_equal(hc_pulse_check(&ok[i]), HC_OK);
  assert_false(hc_pulse_chip_ok(""));
  assert_false(hc_pulse_chip_ok(NULL));
  char long_name[80];
  memset(long_name, 'a', 65);
  long_name[65] = '\0';
  assert_false(hc_pulse_chip_ok(long_name));
  long_name[64] = '\0';
  assert_true(hc_pulse_chip_ok(long_name));
}

static hc_pulse_out *pulse_open_ok(void) {
  hc_pulse_out *o = NULL;
  if (hc_pulse_open(&o, "gpiochip0", 17) != HC_OK)
    fail_msg("open: %s", hc_last_error());
  assert_true(F.output);
  assert_int_equal(F.value, 0); /* requested low */
  assert_string_equal(F.consumer, "hullcast-trigger");
  return o;
}

/* Three pulses at 10 Hz, duty 0.5: six sleeps to absolute deadlines 50 ms
 * apart and the line high, low, high, low, high, low, then low at the
 * end; none late, since every deadline is 10 s ahead. */
static void test_pulse_run(void **state) {
  (void)state;
  hc_pulse_out *o = pulse_open_ok();
  hc_pulse_config c = {10, 0.5, 3};
  uint64_t s = hc_clock_ns(CLOCK_MONOTONIC) + 10000 * MS, sent, late;
  volatile sig_atomic_t stop = 0;
  assert_int_equal(hc_pulse_run(o, &c, s, &stop, &sent, &late), HC_OK);
  assert_int_equal(sent, 3);
  assert_int_equal(late, 0);
  assert_int_equal(F.nsleeps, 6);
  for (int i = 0; i < 6; i++)
    assert_int_equal(F.sleeps[i], s + (uint64_t)i * 50 * MS);
  const int want[7] = {1, 0, 1, 0, 1, 0, 0};
  assert_int_equal(F.nvalues, 7);
  for (int i = 0; i < 7; i++)
    assert_int_equal(F.values[i], want[i]);
  hc_pulse_close(o);
  assert_int_equal(F.released, 1);
  assert_int_equal(F.chip_open, 0);
}

/* SIGINT while waiting to rise (sleep 3: pulse 1's rising edge) ends the
 * run with one pulse sent; SIGINT while high (sleep 2) drives the line
 * low at once, without sleeping to the falling edge (at 0.02 Hz that was
 * 25 s). Either way the line ends low. */
static void test_pulse_stop(void **state) {
  (void)state;
  volatile sig_atomic_t stop = 0;
  F.stop = &stop;
  F.intr_at = 3;
  hc_pulse_out *o = pulse_open_ok();
  hc_pulse_config c = {10, 0.5, 0};
  uint64_t s = hc_clock_ns(CLOCK_MONOTONIC) + 10000 * MS, sent, late;
  assert_int_equal(hc_pulse_run(o, &c, s, &stop, &sent, &late), HC_OK);
  assert_int_equal(sent, 1);
  assert_int_equal(F.nsleeps, 3);
  assert_int_equal(F.value, 0);
  hc_pulse_close(o);

  fake_reset();
  stop = 0;
  F.stop = &stop;
  F.intr_at = 2;
  o = pulse_open_ok();
  assert_int_equal(hc_pulse_run(o, &c, s, &stop, &sent, &late), HC_OK);
  assert_int_equal(sent, 1);      /* its rising edge went out */
  assert_int_equal(F.nsleeps, 2); /* the fall's sleep is not resumed */
  const int want[2] = {1, 0};
  assert_int_equal(F.nvalues, 2);
  for (int i = 0; i < 2; i++)
    assert_int_equal(F.values[i], want[i]);
  hc_pulse_close(o);

  /* The slowest rate allowed, stopped while high: the same. */
  fake_reset();
  stop = 0;
  F.stop = &stop;
  F.intr_at = 2;
  o = pulse_open_ok();
  hc_pulse_config slow = {0.01, 0.5, 0};
  assert_int_equal(hc_pulse_run(o, &slow, s, &stop, &sent, &late), HC_OK);
  assert_int_equal(F.nsleeps, 2);
  assert_int_equal(F.value, 0);
  hc_pulse_close(o);
}

/* Deadlines 10 s in the past: every edge is more than half a period late;
 * late counts pulses, as sent does (it counted edges: 2 sent, 4 late). */
static void test_pulse_late(void **state) {
  (void)state;
  hc_pulse_out *o = pulse_open_ok();
  hc_pulse_config c = {10, 0.5, 2};
  uint64_t s = hc_clock_ns(CLOCK_MONOTONIC) - 10000 * MS, sent, late;
  assert_int_equal(hc_pulse_run(o, &c, s, NULL, &sent, &late), HC_OK);
  assert_int_equal(sent, 2);
  assert_int_equal(late, 2);
  hc_pulse_close(o);
}

static void test_pulse_open_errors(void **state) {
  (void)state;
  hc_pulse_out *o = (hc_pulse_out *)1;
  F.no_chip = 1;
  assert_int_equal(hc_pulse_open(&o, "gpiochip3", 4), HC_E_IO);
  assert_null(o);
  assert_non_null(strstr(hc_last_error(), "gpiochip3"));
  fake_reset();
  assert_int_equal(hc_pulse_open(&o, "gpiochip0", 60), HC_E_INVAL);
  assert_int_equal(F.chip_open, 0);
  fake_reset();
  F.output_fails = 1;
  assert_int_equal(hc_pulse_open(&o, "gpiochip0", 4), HC_E_IO);
  assert_non_null(strstr(hc_last_error(), "gpiochip0:4"));
  assert_int_equal(F.chip_open, 0);
}

/* ---- clock trigger ---- */

/* stderr of the calls between capture_start and capture_end, as text. */
static tu_capture cap;
static void capture_start(void) {
  tu_capture_start(&cap);
  hc_log_set_level(HC_LOG_WARN);
}
static char *capture_end(void) {
  hc_log_set_level(HC_LOG_ERROR);
  return tu_capture_end(&cap);
}

/* clock:10 (period 100 ms) on the fake clock, which reads 1000.03 s. */
static hc_trigger *clock_open(void) {
  F.fake_real = 1;
  F.real_ns = 1000030 * MS;
  hc_trigger *t = NULL;
  assert_int_equal(hc_trigger_open(&t, "clock:10"), HC_OK);
  return t;
}

/* One wait of up to 1 s that must tick: its sequence; *ts its stamp,
 * *slept the time it took. */
static uint64_t tick(hc_trigger *t, uint64_t *ts, uint64_t *slept) {
  uint64_t seq = 0, before = F.slept_ns;
  int to = 1;
  assert_int_equal(hc_trigger_wait(t, 1000, &seq, ts, &to), HC_OK);
  if (to)
    fail_msg("no tick in 1 s (clock at %.3f s)", (double)F.real_ns / 1e9);
  *slept = F.slept_ns - before;
  return seq;
}

/* Ticks at the multiples of the period, numbered time / period: from
 * 1000.03 s the first is 1000.1 s (70 ms later), sequence 10001, then
 * 10002 at 1000.2 s. A step back of 50 ms (less than a period) makes the
 * next tick wait for the clock: 10003 at 1000.3 s, 150 ms later, no
 * sequence twice and nothing warned; so does one of 0.8 s (8 periods). */
static void test_clock_ticks(void **state) {
  (void)state;
  hc_trigger *t = clock_open();
  uint64_t ts, slept;
  capture_start();
  assert_int_equal(tick(t, &ts, &slept), 10001);
  assert_int_equal(ts, 1000100 * MS);
  assert_int_equal(slept, 70 * MS);
  assert_int_equal(tick(t, &ts, &slept), 10002);
  assert_int_equal(ts, 1000200 * MS);
  assert_int_equal(slept, 100 * MS);
  F.real_ns -= 50 * MS;
  assert_int_equal(tick(t, &ts, &slept), 10003);
  assert_int_equal(ts, 1000300 * MS);
  assert_int_equal(slept, 150 * MS);
  /* 0.8 s back (8 periods, within the 16 of the host's pending window):
   * still a wait, so that no sequence the host holds comes again */
  F.real_ns -= 800 * MS;
  assert_int_equal(tick(t, &ts, &slept), 10004);
  assert_int_equal(ts, 1000400 * MS);
  assert_int_equal(slept, 900 * MS);
  char *log = capture_end();
  assert_int_equal(tu_count_of(log, "stepped back"), 0);
  free(log);
  hc_trigger_close(t);
}

/* The system clock steps back 10 s after tick 10002 (1000.2 s -> 990.2
 * s). The trigger waited for the clock to reach 1000.3 s: 10 s of
 * timeouts, no frame. Now it warns once and ticks by the clock: 9903 at
 * 990.3 s after 100 ms, then 9904 and 9905 a period apart (no burst).
 * A step forward of 10 s (to 1000.5 s) skips to 10006, 100 ms on, then
 * 10007: no burst either way, and no warning for it. */
static void test_clock_step_back_between_ticks(void **state) {
  (void)state;
  hc_trigger *t = clock_open();
  uint64_t ts, slept;
  assert_int_equal(tick(t, &ts, &slept), 10001);
  assert_int_equal(tick(t, &ts, &slept), 10002);
  F.real_ns -= 10000 * MS;
  capture_start();
  uint64_t seq = tick(t, &ts, &slept);
  char *log = capture_end();
  assert_int_equal(seq, 9903);
  assert_int_equal(ts, 990300 * MS);
  assert_int_equal(slept, 100 * MS);
  assert_int_equal(tu_count_of(log, "stepped back"), 1);
  assert_non_null(strstr(log, "stepped back 10.000 s"));
  assert_non_null(strstr(log, "from 9903 (the last was 10002)"));
  free(log);
  capture_start();
  for (uint64_t k = 9904; k <= 9905; k++) {
    assert_int_equal(tick(t, &ts, &slept), k);
    assert_int_equal(ts, k * 100 * MS);
    assert_int_equal(slept, 100 * MS);
  }
  F.real_ns += 10000 * MS; /* 990.5 s -> 1000.5 s */
  assert_int_equal(tick(t, &ts, &slept), 10006);
  assert_int_equal(slept, 100 * MS);
  assert_int_equal(tick(t, &ts, &slept), 10007);
  assert_int_equal(slept, 100 * MS);
  log = capture_end();
  assert_int_equal(tu_count_of(log, "stepped back"), 0);
  free(log);
  hc_trigger_close(t);
}

/* The clock steps back 10 s while the trigger sleeps to tick 10002: a
 * sleep to an absolute CLOCK_REALTIME time lasted 10 s longer. Now 10002
 * comes after the 100 ms it was due in (stamped 1000.2 s, the time it was
 * scheduled for), and the next wait finds the step (clock at 990.2 s):
 * warned, 9903 at 990.3 s. */
static void test_clock_step_back_while_sleeping(void **state) {
  (void)state;
  hc_trigger *t = clock_open();
  uint64_t ts, slept;
  assert_int_equal(tick(t, &ts, &slept), 10001);
  F.step_at = F.clock_sleeps + 1;
  F.step_ns = -10000 * (int64_t)MS;
  assert_int_equal(tick(t, &ts, &slept), 10002);
  assert_int_equal(ts, 1000200 * MS);
  assert_int_equal(slept, 100 * MS);
  capture_start();
  assert_int_equal(tick(t, &ts, &slept), 9903);
  char *log = capture_end();
  assert_int_equal(ts, 990300 * MS);
  assert_int_equal(slept, 100 * MS);
  assert_int_equal(tu_count_of(log, "stepped back"), 1);
  free(log);
  hc_trigger_close(t);
}

int main(void) {
  hc_log_set_level(HC_LOG_ERROR);
  const struct CMUnitTest tests[] = {
      cmocka_unit_test_setup(test_open_errors, setup),
      cmocka_unit_test_setup(test_sequence_and_monotonic_stamps, setup),
      cmocka_unit_test_setup(test_realtime_stamps, setup),
      cmocka_unit_test_setup(test_timeouts, setup),
      cmocka_unit_test_setup(test_retries_and_errors, setup),
      cmocka_unit_test_setup(test_lost_edges, setup),
      cmocka_unit_test_setup(test_pulse_deadlines, setup),
      cmocka_unit_test_setup(test_pulse_check, setup),
      cmocka_unit_test_setup(test_pulse_run, setup),
      cmocka_unit_test_setup(test_pulse_stop, setup),
      cmocka_unit_test_setup(test_pulse_late, setup),
      cmocka_unit_test_setup(test_pulse_open_errors, setup),
      cmocka_unit_test_setup(test_clock_ticks, setup),
      cmocka_unit_test_setup(test_clock_step_back_between_ticks, setup),
      cmocka_unit_test_setup(test_clock_step_back_while_sleeping, setup),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
