/* hullcast-fuse settings: the firmware example config parses through the
 * option setter, the command line (applied after the file) wins, unknown
 * keys and bad values are errors naming the file and line, and bad
 * combinations are refused. */
#include "testutil.h"

#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "../src/net/fuse_opts.h"

static char dir[] = "/tmp/hc_fuseopts_XXXXXX";

static const char *write_conf(const char *name, const char *text) {
  static char path[300];
  snprintf(path, sizeof path, "%s/%s", dir, name);
  tu_write_text(path, text);
  return path;
}

/* firmware/fuse.conf.example (run from the repository root, as make test
 * does): bind 0.0.0.0:5555, 13 cameras, at least 11, record and report
 * under /var/lib/hullcast; the commented settings stay unset. */
static void test_example_parses(void **state) {
  (void)state;
  hc_fuse_options o;
  hc_fuse_options_defaults(&o);
  assert_int_equal(hc_fuse_read_config(&o, "firmware/fuse.conf.example"),
                   HC_OK);
  assert_string_equal(o.fuse.bind, "tcp://0.0.0.0:5555");
  assert_int_equal(o.fuse.cameras, 13);
  assert_int_equal(o.fuse.min_cameras, 11);
  assert_string_equal(o.fuse.record, "/var/lib/hullcast/take.hct");
  assert_string_equal(o.fuse.report, "/var/lib/hullcast/report.json");
  assert_null(o.fuse.dump_masks);
  assert_null(o.fuse.server_keys);
  assert_true(o.fuse.sync_timeout_ms == 0);
  assert_int_equal(hc_fuse_options_check(&o), HC_OK);
  /* The command line comes after the file and overrides it. */
  assert_int_equal(hc_fuse_option(&o, "cameras", "12"), HC_OK);
  assert_int_equal(hc_fuse_option(&o, "report", "/tmp/r.json"), HC_OK);
  assert_int_equal(o.fuse.cameras, 12);
  assert_string_equal(o.fuse.report, "/tmp/r.json");
  hc_fuse_options_release(&o);
}

/* Every kind of setting from a file: numbers, strings, flags bare and as
 * yes/no, comments after values. */
static void test_values(void **state) {
  (void)state;
  hc_fuse_options o;
  hc_fuse_options_defaults(&o);
  const char *p =
      write_conf("all.conf", "bind = tcp://127.0.0.1:7000  # data\n"
                             "cameras = 4\nmin-cameras=3\nsync-timeout = 12.5\n"
                             "control = tcp://127.0.0.1:7001\n"
                             "request-jpeg-every = 10\n"
                             "as-fast-as-possible\nobj = yes\ncarve = no\n"
                             "grid = 64\nbbox = -1,-1,0,1,1,2\n\n");
  assert_int_equal(hc_fuse_read_config(&o, p), HC_OK);
  assert_int_equal(o.fuse.cameras, 4);
  assert_int_equal(o.fuse.min_cameras, 3);
  assert_true(o.fuse.sync_timeout_ms == 12.5);
  assert_string_equal(o.fuse.bind, "tcp://127.0.0.1:7000");
  assert_string_equal(o.control, "tcp://127.0.0.1:7001");
  assert_int_equal(o.fuse.request_jpeg_every, 10);
  assert_int_equal(o.fuse.as_fast_as_possible, 1);
  assert_int_equal(o.obj, 1);
  assert_int_equal(o.carve, 0);
  assert_int_equal(o.hull.cells, 64);
  assert_true(o.hull.have_box && o.hull.lo[0] == -1 && o.hull.hi[2] == 2);
  assert_int_equal(hc_fuse_options_check(&o), HC_OK);
  hc_fuse_options_release(&o);
}

/* Errors name FILE:LINE and the key or value. */
static void test_errors(void **state) {
  (void)state;
  static const struct {
    const char *text, *msg;
    hc_status st;
  } cases[] = {
      {"cameras = 3\n# fine\nbogus = 1\n", ":3: unknown option 'bogus'",
       HC_E_UNSUPPORTED},
      {"cameras = three\n", ":1: --cameras: 'three'", HC_E_INVAL},
      {"cameras = 257\n", ":1: --cameras", HC_E_INVAL},
      {"cameras = 2.5\n", "not an integer", HC_E_INVAL},
      {"\nbind\n", ":2: --bind needs a value", HC_E_INVAL},
      {"obj = maybe\n", ":1: --obj: 'maybe'", HC_E_INVAL},
      {"= 5\n", ":1: setting without a name", HC_E_FORMAT},
      {"config = other.conf\n", "unknown option 'config'", HC_E_UNSUPPORTED},
      {"masks = a/%d.png\n", "unknown option 'masks'", HC_E_UNSUPPORTED},
      {"log-level = loud\n", "unknown level 'loud'", HC_E_INVAL},
      {"bbox = 1,0,0,0,1,1\n", "--bbox", HC_E_INVAL},
      {"bbox = -inf,0,0,inf,1,1\n", "not finite", HC_E_INVAL},
      {"bbox = 0,0,0,nan,1,1\n", "--bbox", HC_E_INVAL},
      {"voxel = nan\n", "--voxel", HC_E_INVAL},
      {"grid = 4294967298\n", "--grid", HC_E_INVAL},
  };
  for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
    hc_fuse_options o;
    hc_fuse_options_defaults(&o);
    const char *p = write_conf("bad.conf", cases[i].text);
    assert_int_equal(hc_fuse_read_config(&o, p), cases[i].st);
    assert_non_null(strstr(hc_last_error(), "bad.conf"));
    if (!strstr(hc_last_error(), cases[i].msg))
      fail_msg("case %zu: '%s' lacks '%s'", i, hc_last_error(), cases[i].msg);
    hc_fuse_options_release(&o);
  }
  hc_fuse_options o;
  hc_fuse_options_defaults(&o);
  assert_int_equal(hc_fuse_read_config(&o, "/nonexistent/fuse.conf"), HC_E_IO);
  assert_int_equal(hc_fuse_option_has_arg("bind"), 1);
  assert_int_equal(hc_fuse_option_has_arg("obj"), 0);
  assert_int_equal(hc_fuse_option_has_arg("nope"), -1);
}

/* Combinations refused after the file and the command line. */
static void test_check(void **state) {
  (void)state;
  static const char *const bad[] = {
      "bind = tcp://x:1\n", /* no cameras */
      "bind = tcp://x:1\ncameras = 2\nmin-cameras = 3\n",
      "cameras = 2\n", /* no endpoint */
      "cameras = 2\nbind = tcp://x:1\nreplay = t.take\n",
      "cameras = 2\nbind = tcp://x:1\nrequest-jpeg-every = 3\n",
      "cameras = 2\nreplay = t.take\ncontrol = tcp://x:2\n",
      "cameras = 2\nbind = tcp://x:1\nrig = r.yml\n",
      "cameras = 2\nbind = tcp://x:1\ncurve-keys = k\n",
      "cameras = 2\nbind = tcp://x:1\nrig = r.yml\nout = o\nobj\n"
      "preview = p.png\n",
      /* 1303^3 nodes: above hc_grid_setup's 2e9, found before the run */
      "cameras = 2\nbind = tcp://x:1\nrig = r.yml\nout = o\ngrid = 1300\n"
      "bbox = -1,-1,0,1,1,2\n",
  };
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
    hc_fuse_options o;
    hc_fuse_options_defaults(&o);
    assert_int_equal(hc_fuse_read_config(&o, write_conf("c.conf", bad[i])),
                     HC_OK);
    if (hc_fuse_options_check(&o) != HC_E_INVAL)
      fail_msg("case %zu accepted", i);
    hc_fuse_options_release(&o);
  }
}

/* The grid over a --bbox is checked against hc_grid_setup's limits at
 * start-up, and the refusal says which --grid and --voxel fit: 1256 is
 * the most for a cube, a flat box takes more. */
static void test_grid_limit(void **state) {
  (void)state;
  hc_hull_opts o;
  hc_hull_opts_default(&o);
  assert_int_equal(hc_fuse_check_grid(&o), HC_OK); /* no box: the masks' */
  o.have_box = 1;
  o.lo[0] = o.lo[1] = o.lo[2] = 0;
  o.hi[0] = o.hi[1] = o.hi[2] = 2;
  o.cells = 1256;
  assert_int_equal(hc_fuse_check_grid(&o), HC_OK);
  o.cells = 1257;
  assert_int_equal(hc_fuse_check_grid(&o), HC_E_INVAL);
  assert_non_null(strstr(hc_last_error(), "--grid 1256 or --voxel 0.00159"));
  o.voxel = 2.0 / 9000; /* too many cells on one axis */
  assert_int_equal(hc_fuse_check_grid(&o), HC_E_INVAL);
  assert_non_null(strstr(hc_last_error(), "9000 cells on one axis"));
  o.voxel = 0;
  o.hi[2] = 0.02; /* flat: 4096 x 4096 x 41 */
  o.cells = 4096;
  assert_int_equal(hc_fuse_check_grid(&o), HC_OK);
}

/* Output paths are checked at start-up: a plain file as --out or
 * --dump-masks, a folder as --report, and a missing folder are refused
 * naming the option; paths that can be created pass, --out is made (as
 * the session makes it first thing) so that a preview or report inside a
 * fresh --out passes too, and nothing else is created. */
static void test_paths(void **state) {
  (void)state;
  char file[300], sub[300], missing[300], ok[300];
  snprintf(file, sizeof file, "%s/plain", dir);
  snprintf(sub, sizeof sub, "%s/sub", dir);
  snprintf(missing, sizeof missing, "%s/none/x.json", dir);
  snprintf(ok, sizeof ok, "%s/new", dir);
  tu_write_text(file, "not a folder\n");
  assert_int_equal(mkdir(sub, 0777), 0);
  static const char *const opt[] = {"out",    "dump-masks", "report",
                                    "report", "preview",    "dump-masks"};
  const char *const bad[] = {file, file, sub, missing, missing, missing};
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
    hc_fuse_options o;
    hc_fuse_options_defaults(&o);
    assert_int_equal(hc_fuse_option(&o, opt[i], bad[i]), HC_OK);
    if (hc_fuse_check_paths(&o) == HC_OK)
      fail_msg("--%s %s accepted", opt[i], bad[i]);
    char want[64];
    snprintf(want, sizeof want, "--%s ", opt[i]);
    assert_non_null(strstr(hc_last_error(), want));
  }
  hc_fuse_options o;
  hc_fuse_options_defaults(&o);
  assert_int_equal(hc_fuse_option(&o, "out", ok), HC_OK);
  assert_int_equal(hc_fuse_option(&o, "dump-masks", sub), HC_OK);
  assert_int_equal(hc_fuse_option(&o, "report", file), HC_OK);
  char inside[400]; /* a preview inside the fresh --out: checked once made */
  snprintf(inside, sizeof inside, "%s/p.png", ok);
  assert_int_equal(hc_fuse_option(&o, "preview", inside), HC_OK);
  assert_int_equal(hc_fuse_check_paths(&o), HC_OK);
  assert_int_equal(access(ok, F_OK), 0); /* --out made, as the session would */
  assert_int_equal(access(inside, F_OK), -1); /* the preview not */
  assert_int_equal(hc_fuse_option(&o, "report", "-"), HC_OK);
  assert_int_equal(hc_fuse_check_paths(&o), HC_OK);
  unlink(file);
  rmdir(sub);
  rmdir(ok);
}

static int setup(void **state) {
  (void)state;
  return mkdtemp(dir) ? 0 : -1;
}

static int teardown(void **state) {
  (void)state;
  const char *names[] = {"all.conf", "bad.conf", "c.conf"};
  char p[300];
  for (int i = 0; i < 3; i++) {
    snprintf(p, sizeof p, "%s/%s", dir, names[i]);
    unlink(p);
  }
  rmdir(dir);
  return 0;
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_example_parses), cmocka_unit_test(test_values),
      cmocka_unit_test(test_errors),         cmocka_unit_test(test_check),
      cmocka_unit_test(test_grid_limit),     cmocka_unit_test(test_paths),
  };
  return cmocka_run_group_tests(tests, setup, teardown);
}
