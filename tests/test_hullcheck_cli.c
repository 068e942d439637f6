/* hullcast-hullcheck as a user runs it, on a generated rig, masks and
 * meshes in a temporary folder: the option values it must refuse and the
 * meshes it must not score as perfect. The binary comes from $HC_BIN_DIR
 * (default build/bin); the tests skip when it is missing. */
#define _GNU_SOURCE
#include "testutil.h"

#include <string.h>
#include <unistd.h>

#include "../src/geom/rig.h"
#include "../src/hull/mesh.h"
#include "../src/shim/opencv_shim.h"

static char dir[] = "/tmp/hc_hullcheckcli_XXXXXX";

static void in_dir(char *out, size_t len, const char *name) {
  snprintf(out, len, "%s/%s", dir, name);
}

/* Camera 0 looks at the origin from z = -4, camera 1 away from it; both
 * 64x48, f = 100; masks all foreground. */
static void write_rig(void) {
  hc_rig_camera rc[2];
  const double eye[2][3] = {{0, 0, -4}, {0, 0, 4}}, up[3] = {0, 1, 0};
  const double at[2][3] = {{0, 0, 0}, {0, 0, 8}};
  char path[1200];
  for (int c = 0; c < 2; c++) {
    hc_pinhole p = {.width = 64,
                    .height = 48,
                    .fx = 100,
                    .fy = 100,
                    .cx = 31.5,
                    .cy = 23.5};
    assert_int_equal(hc_pose_look_at(p.R, p.t, eye[c], at[c], up), HC_OK);
    hc_rig_from_pinhole(&rc[c], c, &p);
    hc_image m;
    assert_int_equal(hc_image_new(&m, 64, 48, 1), HC_OK);
    memset(m.data, HC_FG, m.stride * 48);
    snprintf(path, sizeof path, "%s/m%d.png", dir, c);
    assert_int_equal(hc_imwrite(path, &m), HC_OK);
    hc_image_release(&m);
  }
  in_dir(path, sizeof path, "rig.yml");
  assert_int_equal(hc_rig_write(path, rc, 2), HC_OK);
}

/* A small triangle at the origin, and a mesh without anything. */
static void write_meshes(void) {
  hc_mesh m = {0};
  char path[1200];
  int id;
  const double p[3][3] = {{-0.2, -0.2, 0}, {0.2, -0.2, 0}, {0, 0.2, 0}};
  in_dir(path, sizeof path, "empty.ply");
  assert_int_equal(hc_mesh_save_ply(&m, path), HC_OK);
  for (int i = 0; i < 3; i++)
    assert_int_equal(hc_mesh_add_vertex(&m, p[i][0], p[i][1], p[i][2], &id),
                     HC_OK);
  assert_int_equal(hc_mesh_add_face(&m, 0, 1, 2), HC_OK);
  in_dir(path, sizeof path, "tri.ply");
  assert_int_equal(hc_mesh_save_ply(&m, path), HC_OK);
  hc_mesh_release(&m);
}

static int setup(void **state) {
  (void)state;
  if (!mkdtemp(dir))
    return -1;
  write_rig();
  write_meshes();
  return 0;
}

static int teardown(void **state) {
  (void)state;
  return tu_rm_rf(dir);
}

/* Exit status of hullcast-hullcheck --rig rig.yml --masks m%d.png ARGS
 * (run in dir, at most 60 s), output to dir/stdout.txt and stderr.txt;
 * -1 when the binary is missing. */
static int check(const char *args) {
  char exe[PATH_MAX];
  if (tu_tool_path(exe, sizeof exe, "hullcast-hullcheck") != 0)
    return -1;
  return tu_shell("cd '%s' && timeout 60 '%s' --rig rig.yml --masks m%%d.png "
                  "%s > stdout.txt 2> stderr.txt",
                  dir, exe, args);
}

static int file_has(const char *name, const char *text) {
  return tu_file_has(dir, name, text);
}

/* nan passed the range check, abc and 12abc read as 0 and 12, 1e5 ran
 * for ever: all are bad usage now. */
static void test_bad_values_refused(void **state) {
  (void)state;
  int rc = check("--mesh tri.ply --radius nan");
  if (rc < 0)
    skip();
  assert_int_equal(rc, 2);
  assert_true(file_has("stderr.txt", "--radius 'nan'"));
  const char *bad[] = {
      "--mesh tri.ply --radius abc", "--mesh tri.ply --radius 1e5",
      "--mesh tri.ply --radius inf", "--mesh tri.ply --radius 2px",
      "--occ x.occ --grid 12abc",    "--occ x.occ --grid 1e3",
      "--mesh tri.ply stray"};
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++)
    assert_int_equal(check(bad[i]), 2);
  assert_int_equal(check("--mesh tri.ply --radius 2.5"), 0);
  assert_true(file_has("stdout.txt", "vertices within 2.5 px"));
}

/* A mesh without vertices is an error, not 100 %; a camera that sees no
 * vertex reports no share and stays out of the minimum. */
static void test_nothing_to_score(void **state) {
  (void)state;
  int rc = check("--mesh empty.ply --json");
  if (rc < 0)
    skip();
  assert_int_equal(rc, 1);
  assert_true(file_has("stderr.txt", "empty.ply: empty (0 vertices"));
  assert_false(file_has("stdout.txt", "min_vertices_in"));
  assert_int_equal(check("--mesh tri.ply --json"), 0);
  assert_true(file_has("stdout.txt", "{\"camera\":0,\"iou\":"));
  assert_true(file_has("stdout.txt", "\"vertices_in\":1.00000}"));
  assert_true(file_has("stdout.txt", "\"vertices_in\":null}"));
  assert_true(file_has("stdout.txt", "\"min_vertices_in\":1.00000}"));
}

/* --help is an answer (exit 0, on stdout) that names every option; an
 * unknown option is bad usage. */
static void test_help(void **state) {
  (void)state;
  int rc = check("--help");
  if (rc < 0)
    skip();
  assert_int_equal(rc, 0);
  const char *names[] = {"--rig",  "--masks", "--mesh", "--radius",
                         "--json", "--occ",   "--grid", "--carve"};
  for (size_t i = 0; i < sizeof names / sizeof names[0]; i++)
    assert_true(file_has("stdout.txt", names[i]));
  assert_int_equal(check("--bogus"), 2);
  assert_true(file_has("stderr.txt", "usage:"));
}

/* Figures that cannot be written (stdout is /dev/full) are lost output:
 * exit status 1, where it used to be 0. */
static void test_stdout_lost(void **state) {
  (void)state;
  /* check() redirects after ARGS: these redirections act first. */
  int rc = check("--mesh tri.ply --json > /dev/full 2> lost.txt; "
                 "echo rc=$? > rc.txt; true");
  if (rc < 0)
    skip();
  assert_true(file_has("rc.txt", "rc=1\n")); /* not 11, 124 or 139 */
  assert_true(file_has("lost.txt", "stdout: write failed"));
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_stdout_lost),
      cmocka_unit_test(test_help),
      cmocka_unit_test(test_bad_values_refused),
      cmocka_unit_test(test_nothing_to_score),
  };
  return cmocka_run_group_tests(tests, setup, teardown);
}
