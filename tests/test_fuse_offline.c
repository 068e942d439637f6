/* hullcast-fuse offline (--masks) as a user runs it, on a small generated
 * studio take, and the mesh writers under a file size limit: a write that
 * fails leaves no truncated mesh, lost output is exit status 1, bad
 * options exit 2 before anything is read. The binaries come from
 * $HC_BIN_DIR (default build/bin); the command-line tests skip when they
 * are missing. */
#define _GNU_SOURCE
#include "testutil.h"

#include <signal.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "../src/hull/mesh.h"

static char bin[1024], dir[] = "/tmp/hc_fuseoff_XXXXXX";
static int have_take;

static int setup(void **state) {
  (void)state;
  tu_bin_dir(bin, sizeof bin);
  if (!mkdtemp(dir))
    return -1;
  char exe[1100], cmd[4096];
  snprintf(exe, sizeof exe, "%s/hullcast-synth", bin);
  if (access(exe, X_OK) != 0)
    return 0;
  snprintf(cmd, sizeof cmd,
           "'%s' studio --frames 1 --cameras 6 --size 160x120 --seed 3 "
           "--out '%s/T' > /dev/null 2>&1",
           exe, dir);
  have_take = system(cmd) == 0;
  return 0;
}

static int teardown(void **state) {
  (void)state;
  return tu_rm_rf(dir);
}

static long file_size(const char *path) {
  struct stat st;
  return stat(path, &st) == 0 ? (long)st.st_size : -1;
}

/* Entries of dir/sub (0 for a missing folder). */
static int count_files(const char *sub) {
  char cmd[1300];
  snprintf(cmd, sizeof cmd, "exit $(ls -A '%s/%s' 2>/dev/null | wc -l)", dir,
           sub);
  int st = system(cmd);
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

/* A mesh of n triangles (about 50 bytes each in PLY). */
static void big_mesh(hc_mesh *m, int n) {
  memset(m, 0, sizeof *m);
  for (int i = 0; i < n; i++) {
    int a = 0, b = 0, c = 0;
    assert_int_equal(hc_mesh_add_vertex(m, i, 0, 0, &a), HC_OK);
    assert_int_equal(hc_mesh_add_vertex(m, i, 1, 0, &b), HC_OK);
    assert_int_equal(hc_mesh_add_vertex(m, i, 0, 1, &c), HC_OK);
    assert_int_equal(hc_mesh_add_face(m, a, b, c), HC_OK);
  }
}

/* Under a 64 KiB file size limit a 2.5 MB mesh fails with "write failed",
 * and neither a truncated mesh nor a temporary file is left; a mesh
 * already under that name stays whole. PLY and OBJ alike. */
static void test_failed_write_leaves_no_file(void **state) {
  (void)state;
  hc_mesh big, small;
  big_mesh(&big, 50000);
  big_mesh(&small, 10);
  char sub[1100], ply[1200], obj[1200];
  snprintf(sub, sizeof sub, "%s/w", dir);
  assert_int_equal(mkdir(sub, 0700), 0);
  snprintf(ply, sizeof ply, "%s/a.ply", sub);
  snprintf(obj, sizeof obj, "%s/a.obj", sub);
  assert_int_equal(hc_mesh_save_ply(&small, ply), HC_OK);
  long kept = file_size(ply);
  assert_true(kept > 0);

  struct rlimit old, lim;
  assert_int_equal(getrlimit(RLIMIT_FSIZE, &old), 0);
  lim = old;
  lim.rlim_cur = 64 * 1024;
  void (*was)(int) = signal(SIGXFSZ, SIG_IGN);
  assert_int_equal(setrlimit(RLIMIT_FSIZE, &lim), 0);
  hc_status p = hc_mesh_save_ply(&big, ply);
  hc_status o = hc_mesh_save_obj(&big, obj);
  assert_int_equal(setrlimit(RLIMIT_FSIZE, &old), 0);
  signal(SIGXFSZ, was);

  assert_int_equal(p, HC_E_IO);
  assert_int_equal(o, HC_E_IO);
  assert_non_null(strstr(hc_last_error(), "write failed"));
  assert_int_equal(file_size(ply), kept); /* the old mesh, whole */
  assert_int_equal(file_size(obj), -1);
  assert_int_equal(count_files("w"), 1); /* no temporary left */
  /* And a write that succeeds replaces it. */
  assert_int_equal(hc_mesh_save_ply(&big, ply), HC_OK);
  assert_true(file_size(ply) > 2000000);
  assert_int_equal(count_files("w"), 1);
  hc_mesh_release(&big);
  hc_mesh_release(&small);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_failed_write_leaves_no_file),
  };
  return cmocka_run_group_tests(tests, setup, teardown);
}
