/* hullcast-fuse's network-mode reconstruction, the parts around the hull:
 * capture times from a node clock that is off are left out of the latency
 * and counted, and the end of a session reports meshes not written and an
 * unwritten preview as errors (exit status 1), frames without a hull only
 * as counts, with recon.json. */
#include "testutil.h"

#include <string.h>
#include <unistd.h>

#include "../src/fuse/recon.h"

static char dir[] = "/tmp/hc_recon_XXXXXX";

#define S 1000000000ull

/* Three cameras, arrival at 1000 s: camera 0 captured 20 ms before,
 * camera 1 a million seconds ahead, camera 2 two minutes behind. Only
 * camera 0 counts; each bad clock is counted every frame. */
static void test_clock_sanity(void **state) {
  (void)state;
  hc_fuse_recon r;
  memset(&r, 0, sizeof r);
  uint8_t have[3] = {1, 1, 1};
  uint64_t at = 1000 * S,
           ts[3] = {at - 20000000ull, at + 1000000 * S, at - 120 * S};
  uint64_t arrive[3] = {at, at, at};
  hc_sync_frame f = {.seq = 1,
                     .ncameras = 3,
                     .present = 3,
                     .complete = 1,
                     .have = have,
                     .ts_ns = ts,
                     .arrive_ns = arrive,
                     .decided_ns = at};
  assert_int_equal(hc_fuse_recon_capture_ns(&r, &f), ts[0]);
  assert_int_equal(r.counts.latency_skipped_clock, 2);
  assert_int_equal(hc_fuse_recon_capture_ns(&r, &f), ts[0]);
  assert_int_equal(r.counts.latency_skipped_clock, 4);
  /* Within the tolerance: 40 ms ahead (a capture cannot follow its
   * arrival; 50 ms of clock error pass), 30 s behind; 60 ms ahead does
   * not pass. */
  ts[1] = at + 40000000ull;
  ts[2] = at - 30 * S;
  assert_int_equal(hc_fuse_recon_capture_ns(&r, &f), ts[1]);
  assert_int_equal(r.counts.latency_skipped_clock, 4);
  ts[1] = at + 60000000ull;
  assert_int_equal(hc_fuse_recon_capture_ns(&r, &f), ts[0]);
  assert_int_equal(r.counts.latency_skipped_clock, 5);
  ts[1] = at + 40000000ull;
  /* No trusted clock at all: 0, the frame has no latency. */
  have[1] = have[2] = 0;
  ts[0] = at + 10 * S;
  assert_int_equal(hc_fuse_recon_capture_ns(&r, &f), 0);
  assert_int_equal(r.counts.latency_skipped_clock, 6);
}

static char *slurp(const char *path) {
  FILE *f = fopen(path, "r");
  assert_non_null(f);
  static char buf[4096];
  size_t n = fread(buf, 1, sizeof buf - 1, f);
  fclose(f);
  buf[n] = '\0';
  return buf;
}

/* Frames without a hull (a partial frame whose one view is unbounded) are
 * counted, not an error; meshes made but not written end the session in
 * an error naming them; recon.json counts both, and its mean latency is
 * null when none was measured; a preview that cannot be made is an
 * error. */
static void test_finish(void **state) {
  (void)state;
  char json[300];
  snprintf(json, sizeof json, "%s/recon.json", dir);
  hc_fuse_recon r;
  memset(&r, 0, sizeof r);
  r.out = dir;
  r.counts.meshes = 3;
  r.counts.failed = 2;
  r.counts.latency_skipped_clock = 6;
  assert_int_equal(hc_fuse_recon_finish(&r), HC_OK);
  const char *j = slurp(json);
  assert_non_null(strstr(j, "\"meshes\":3,\"failed\":2,\"write_failed\":0,"));
  assert_non_null(strstr(j, "\"mean_latency_ms\":null,"));
  assert_non_null(strstr(j, "\"latency_skipped_clock\":6}"));
  r.counts.write_failed = 1;
  assert_int_equal(hc_fuse_recon_finish(&r), HC_E_IO);
  assert_non_null(strstr(hc_last_error(), "1 meshes made but not written"));
  r.counts.write_failed = 0;
  r.log_lost = 2; /* stdout full: the per-frame lines are lost output */
  assert_int_equal(hc_fuse_recon_finish(&r), HC_E_IO);
  assert_non_null(strstr(hc_last_error(), "2 per-frame JSON lines not"));
  r.log_lost = 0;
  r.latency_n = 2;
  r.latency_ms_sum = 30.0;
  assert_int_equal(hc_fuse_recon_finish(&r), HC_OK);
  assert_non_null(strstr(slurp(json), "\"mean_latency_ms\":15.000,"));
  r.preview = "/nonexistent/p.png";
  snprintf(r.last, sizeof r.last, "%s/missing.ply", dir);
  assert_int_equal(hc_fuse_recon_finish(&r), HC_E_IO);
  assert_non_null(strstr(hc_last_error(), "--preview /nonexistent/p.png"));
  unlink(json);
}

static int setup(void **state) {
  (void)state;
  return mkdtemp(dir) ? 0 : -1;
}

static int teardown(void **state) {
  (void)state;
  rmdir(dir);
  return 0;
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_clock_sanity),
      cmocka_unit_test(test_finish),
  };
  return cmocka_run_group_tests(tests, setup, teardown);
}
