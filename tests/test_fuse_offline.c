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

#include "../src/codec/packet.h"
#include "../src/codec/silhouette.h"
#include "../src/hull/mesh.h"
#include "../src/net/take.h"
#include "../src/shim/opencv_shim.h"

static char dir[] = "/tmp/hc_fuseoff_XXXXXX";
static int have_take;

static int setup(void **state) {
  (void)state;
  if (!mkdtemp(dir))
    return -1;
  char exe[PATH_MAX];
  if (tu_tool_path(exe, sizeof exe, "hullcast-synth") != 0)
    return 0;
  have_take = tu_shell("'%s' studio --frames 1 --cameras 6 --size 160x120 "
                       "--seed 3 --out '%s/T' > /dev/null 2>&1",
                       exe, dir) == 0;
  return 0;
}

/* Exit status of `cd dir && PRE hullcast-fuse ARGS`, stderr in
 * dir/stderr.txt (stdout as ARGS redirect it, else dir/stdout.txt); -1
 * (and the test skips) without the binaries. */
static int fuse(const char *pre, const char *args) {
  char exe[PATH_MAX];
  if (!have_take) {
    fprintf(stderr, "SKIP: no take (hullcast-synth missing or failed)\n");
    return -1;
  }
  if (tu_tool_path(exe, sizeof exe, "hullcast-fuse") != 0)
    return -1;
  return tu_shell("cd '%s' && (%s '%s' %s) > stdout.txt 2> stderr.txt", dir,
                  pre, exe, args);
}

/* Offline: the take's frame 0 masks, more arguments after. */
static int offline(const char *pre, const char *more) {
  char args[3000];
  snprintf(args, sizeof args,
           "--rig T/rig.yml --masks 'T/cam%%02d/gt000000.png' %s", more);
  return fuse(pre, args);
}

static int exists(const char *name) {
  char path[1200];
  snprintf(path, sizeof path, "%s/%s", dir, name);
  return access(path, F_OK) == 0;
}

/* 0 for a missing file too. */
static int has(const char *name, const char *text) {
  return exists(name) && tu_file_has(dir, name, text);
}

/* dir/NAME: a take of `frames` frames of the six cameras' frame 0 masks,
 * as a live host would have recorded them. */
static void write_take(const char *name, int frames) {
  char path[1200];
  snprintf(path, sizeof path, "%s/%s", dir, name);
  hc_take *t;
  assert_int_equal(hc_take_open(&t, path, HC_TAKE_APPEND, NULL), HC_OK);
  uint64_t t0 = 1000000000000ull;
  assert_int_equal(hc_take_mark_session(t, t0), HC_OK);
  static uint8_t pay[1 << 16];
  for (int f = 0; f < frames; f++)
    for (int c = 0; c < 6; c++) {
      char png[1200];
      snprintf(png, sizeof png, "%s/T/cam%02d/gt000000.png", dir, c);
      hc_image m;
      assert_int_equal(hc_imread_mask(png, &m), HC_OK);
      size_t len;
      assert_int_equal(
          hc_silhouette_encode(NULL, &m, HC_SIL_BINARY, pay, sizeof pay, &len),
          HC_OK);
      uint64_t at = t0 + (uint64_t)(f * 33 + 1 + c) * 1000000;
      hc_packet_header h;
      uint8_t hdr[HC_PACKET_HEADER_SIZE];
      hc_packet_header_init(&h, HC_MSG_SILHOUETTE, (uint16_t)c, (uint64_t)f,
                            at - 5000000, (uint16_t)m.width,
                            (uint16_t)m.height);
      assert_int_equal(hc_packet_encode(&h, pay, len, hdr, NULL), HC_OK);
      assert_int_equal(hc_take_append(t, at, hdr, sizeof hdr, pay, len), HC_OK);
      hc_image_release(&m);
    }
  hc_take_close(t);
}

/* A replay of `frames` frames into OUT, more arguments after. */
static int replay(const char *pre, const char *out, const char *more) {
  char args[3000];
  snprintf(args, sizeof args,
           "--replay r.take --as-fast-as-possible --cameras 6 --rig T/rig.yml "
           "--log-level error --out %s %s",
           out, more);
  return fuse(pre, args);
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

/* Saving over a mesh keeps its permissions; a file in the way of a
 * temporary name is never written (a hard link to another file must not
 * receive the mesh); a link named as the mesh is written through, as is
 * a FIFO or device; a read-only mesh is refused, as fopen refuses it. */
static void test_save_over_existing(void **state) {
  (void)state;
  hc_mesh m;
  big_mesh(&m, 10);
  char sub[1100], ply[1200], victim[1200], lnk[1200], tmp[1300];
  snprintf(sub, sizeof sub, "%s/x", dir);
  assert_int_equal(mkdir(sub, 0700), 0);
  snprintf(ply, sizeof ply, "%s/a.ply", sub);
  snprintf(victim, sizeof victim, "%s/victim", sub);
  assert_int_equal(hc_mesh_save_ply(&m, ply), HC_OK);
  assert_int_equal(chmod(ply, 0600), 0);
  /* Every name the writer could pick first in this process is taken by a
   * hard link to the victim. */
  FILE *f = fopen(victim, "w");
  assert_non_null(f);
  fputs("victim\n", f);
  fclose(f);
  for (int n = 0; n < 64; n++) {
    snprintf(tmp, sizeof tmp, "%s.%ld.%d.tmp", ply, (long)getpid(), n);
    assert_int_equal(link(victim, tmp), 0);
  }
  assert_int_equal(hc_mesh_save_ply(&m, ply), HC_OK);
  struct stat st;
  assert_int_equal(stat(ply, &st), 0);
  assert_int_equal(st.st_mode & 0777, 0600);
  assert_int_equal(file_size(victim), 7); /* untouched */
  for (int n = 0; n < 64; n++) {
    snprintf(tmp, sizeof tmp, "%s.%ld.%d.tmp", ply, (long)getpid(), n);
    unlink(tmp);
  }
  /* A link: its target gets the mesh, the link stays a link. */
  snprintf(lnk, sizeof lnk, "%s/l.ply", sub);
  assert_int_equal(symlink("victim", lnk), 0);
  assert_int_equal(hc_mesh_save_ply(&m, lnk), HC_OK);
  assert_int_equal(lstat(lnk, &st), 0);
  assert_true(S_ISLNK(st.st_mode));
  assert_true(file_size(victim) > 7);
  /* A device stays a device. */
  assert_int_equal(hc_mesh_save_ply(&m, "/dev/null"), HC_OK);
  assert_int_equal(stat("/dev/null", &st), 0);
  assert_true(S_ISCHR(st.st_mode));
  /* Read-only: refused unless the process may write anything. */
  assert_int_equal(chmod(ply, 0400), 0);
  if (geteuid() != 0)
    assert_int_equal(hc_mesh_save_ply(&m, ply), HC_E_IO);
  hc_mesh_release(&m);
}

/* The fuse binary under ulimit -f: meshes that do not fit are reported,
 * exit status 1, and no truncated mesh is left (offline and replay). */
static void test_fuse_ulimit(void **state) {
  (void)state;
  int rc = offline("ulimit -f 100;", "--out u1");
  if (rc < 0)
    skip();
  assert_int_equal(rc, 1);
  assert_true(has("stderr.txt", "write failed"));
  assert_int_equal(count_files("u1"), 0);
  write_take("r.take", 3);
  assert_int_equal(replay("ulimit -f 20;", "u2", ""), 1);
  assert_true(has("stderr.txt", "3 meshes made but not written"));
  assert_int_equal(count_files("u2"), 1); /* recon.json alone */
  assert_true(exists("u2/recon.json"));
}

/* Per-frame JSON lines that cannot be written (stdout is /dev/full) are
 * lost output: exit status 1 with a message, offline and in a replay. */
static void test_stdout_full(void **state) {
  (void)state;
  int rc = offline("", "--out s1 > /dev/full");
  if (rc < 0)
    skip();
  assert_int_equal(rc, 1);
  assert_true(has("stderr.txt", "stdout"));
  assert_true(exists("s1/frame_000000.ply")); /* the mesh is kept */
  write_take("r.take", 3);
  assert_int_equal(replay("", "s2", "> /dev/full"), 1);
  assert_true(has("stderr.txt", "JSON line"));
  assert_true(exists("s2/frame_000002.ply"));
  assert_int_equal(replay("", "s3", ""), 0);
  assert_true(has("stdout.txt", "\"frame\":2,"));
}

/* A preview that cannot be written or colour images that are missing do
 * not throw the finished mesh away: it is written (uncoloured), the
 * failure is named, exit status 1. */
static void test_extras_fail_mesh_kept(void **state) {
  (void)state;
  int rc = offline("", "--out e1 --preview nodir/p.png");
  if (rc < 0)
    skip();
  assert_int_equal(rc, 1);
  assert_true(has("stderr.txt", "preview"));
  assert_true(exists("e1/frame_000000.ply"));
  assert_true(has("stdout.txt", "\"mesh\":\"e1/frame_000000.ply\""));
  assert_false(has("stdout.txt", "\"preview\""));
  rc = offline("", "--out e2 --colour 'T/cam%02d/none.png' --preview e2/p.png");
  assert_int_equal(rc, 1);
  assert_true(has("stderr.txt", "colour"));
  assert_true(exists("e2/frame_000000.ply"));
  assert_true(exists("e2/p.png"));
  assert_false(has("stdout.txt", "\"coloured\""));
  hc_mesh m;
  char path[1200];
  snprintf(path, sizeof path, "%s/e2/frame_000000.ply", dir);
  assert_int_equal(hc_mesh_load_ply(&m, path), HC_OK);
  assert_true(m.nf > 1000);
  hc_mesh_release(&m);
}

/* Bad values exit 2 before the masks are read (the pattern names none
 * that exist: reading them would be exit status 1), naming the option:
 * values that wrapped through an int cast, NaN and infinities, an
 * inverted box, a tolerance outside (0, 1), a grid over the box that
 * hc_grid_setup would refuse, a preview camera the rig does not have. */
static void test_bad_values_exit_2(void **state) {
  (void)state;
  static const struct {
    const char *args, *named;
  } cases[] = {
      {"--grid 4294967298", "--grid"},
      {"--grid 1", "--grid"},
      {"--threads 4294967298", "--threads"},
      {"--voxel nan", "--voxel"},
      {"--voxel inf", "--voxel"},
      {"--voxel 0", "--voxel"},
      {"--bbox 1,0,0,0,1,1", "--bbox"},
      {"--bbox nan,0,0,1,1,1", "--bbox"},
      {"--bbox 0,0,0,inf,1,1", "--bbox"},
      {"--tol 0", "--tol"},
      {"--tol 5", "--tol"},
      {"--tol nan", "--tol"},
      {"--preview-orbit inf --preview p.png", "--preview-orbit"},
      {"--grid 1300 --bbox -1,-1,0,1,1,2", "--grid 1256 or --voxel"},
      {"--voxel 1e-9 --bbox -1,-1,0,1,1,2", "--grid 1256 or --voxel"},
      {"--preview p.png --preview-camera 99", "--preview-camera 99"},
  };
  for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
    char args[600];
    snprintf(args, sizeof args,
             "--rig T/rig.yml --masks 'T/none/%%d.png' --out b %s",
             cases[i].args);
    int rc = fuse("", args);
    if (rc < 0)
      skip();
    if (rc != 2 || !has("stderr.txt", cases[i].named))
      fail_msg("%s: exit %d, stderr lacks '%s'", cases[i].args, rc,
               cases[i].named);
  }
  assert_false(exists("b"));
}

/* Six empty masks: nothing to see, an empty mesh, and the box time that
 * was never measured is null, not 0. */
static void test_empty_frame_box_null(void **state) {
  (void)state;
  char path[1200];
  snprintf(path, sizeof path, "%s/E", dir);
  assert_int_equal(mkdir(path, 0700), 0);
  for (int c = 0; c < 6; c++) {
    hc_image m;
    assert_int_equal(hc_image_new(&m, 160, 120, 1), HC_OK);
    memset(m.data, 0, (size_t)m.stride * (size_t)m.height);
    snprintf(path, sizeof path, "%s/E/%02d.png", dir, c);
    assert_int_equal(hc_imwrite(path, &m), HC_OK);
    hc_image_release(&m);
  }
  int rc = fuse("", "--rig T/rig.yml --masks 'E/%02d.png' --out e3");
  if (rc < 0)
    skip();
  assert_int_equal(rc, 0);
  assert_true(has("stdout.txt", "\"box_ms\":null,"));
  assert_true(has("stdout.txt", "\"triangles\":0,"));
  assert_int_equal(offline("", "--out e4"), 0);
  assert_false(has("stdout.txt", "\"box_ms\":null"));
}

/* Paths went into the JSON line as they were: a quote or a backslash in
 * --out made it invalid JSON. They are escaped now. */
static void test_json_paths_escaped(void **state) {
  (void)state;
  int rc = offline("", "--out 'q\"u\\o'");
  if (rc < 0)
    skip();
  assert_int_equal(rc, 0);
  assert_true(has("stdout.txt", "\"mesh\":\"q\\\"u\\\\o/frame_000000.ply\""));
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_json_paths_escaped),
      cmocka_unit_test(test_failed_write_leaves_no_file),
      cmocka_unit_test(test_save_over_existing),
      cmocka_unit_test(test_fuse_ulimit),
      cmocka_unit_test(test_stdout_full),
      cmocka_unit_test(test_extras_fail_mesh_kept),
      cmocka_unit_test(test_bad_values_exit_2),
      cmocka_unit_test(test_empty_frame_box_null),
  };
  return cmocka_run_group_tests(tests, setup, teardown);
}
