/* The PLY reader (hc_mesh_load_ply) on generated files: the writer's own
 * layout, double and ASCII coordinates, elements and properties it must
 * skip by their sizes, and what it must refuse by name. */
#include "testutil.h"

#include <math.h>
#include <string.h>
#include <unistd.h>

#include "../src/hull/mesh.h"

static char path[64];

/* A body being built: little-endian values after the header. */
typedef struct body {
  uint8_t b[4096];
  size_t n;
} body;

static void put(body *d, const void *p, size_t n) {
  assert_true(d->n + n <= sizeof d->b);
  memcpy(d->b + d->n, p, n); /* the test hosts are little-endian */
  d->n += n;
}
static void put_u8(body *d, uint8_t v) { put(d, &v, 1); }
static void put_i32(body *d, int32_t v) { put(d, &v, 4); }
static void put_f32(body *d, float v) { put(d, &v, 4); }
static void put_f64(body *d, double v) { put(d, &v, 8); }

/* Writes header (without "ply\n", with end_header) and body to path. */
static void write_ply(const char *header, const body *d) {
  FILE *f = fopen(path, "wb");
  assert_non_null(f);
  fprintf(f, "ply\n%s", header);
  if (d)
    assert_int_equal(fwrite(d->b, 1, d->n, f), d->n);
  assert_int_equal(fclose(f), 0);
}

/* Loads path, expecting failure s with text in the message. */
static void assert_refused(hc_status s, const char *text) {
  hc_mesh m;
  assert_int_equal(hc_mesh_load_ply(&m, path), s);
  if (!strstr(hc_last_error(), text))
    fail_msg("message '%s' lacks '%s'", hc_last_error(), text);
  assert_int_equal(m.nv, 0);
  assert_null(m.v);
}

static int setup(void **state) {
  (void)state;
  snprintf(path, sizeof path, "/tmp/hc_test_ply_%d.ply", (int)getpid());
  return 0;
}

static int teardown(void **state) {
  (void)state;
  unlink(path);
  return 0;
}

/* A unit square's corners in z = 0 and one above. */
static const float corner[5][3] = {
    {0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0.5f, 0.5f, 1}};

static void assert_corners(const hc_mesh *m, int nv) {
  assert_int_equal(m->nv, nv);
  for (int i = 0; i < nv; i++)
    for (int k = 0; k < 3; k++)
      assert_true(m->v[3 * i + k] == corner[i][k]);
}

/* What hc_mesh_save_ply writes (colours too) reads back. */
static void test_round_trip(void **state) {
  (void)state;
  hc_mesh a = {0}, b;
  int id;
  for (int i = 0; i < 5; i++)
    assert_int_equal(
        hc_mesh_add_vertex(&a, corner[i][0], corner[i][1], corner[i][2], &id),
        HC_OK);
  assert_int_equal(hc_mesh_add_face(&a, 0, 1, 4), HC_OK);
  assert_int_equal(hc_mesh_add_face(&a, 1, 2, 4), HC_OK);
  a.rgb = calloc(15, 1);
  assert_int_equal(hc_mesh_save_ply(&a, path), HC_OK);
  assert_int_equal(hc_mesh_load_ply(&b, path), HC_OK);
  assert_corners(&b, 5);
  assert_int_equal(b.nf, 2);
  assert_memory_equal(a.f, b.f, 6 * sizeof(int));
  assert_null(b.rgb);
  hc_mesh_release(&a);
  hc_mesh_release(&b);
}

/* Double coordinates with colours between them, a quad fanned into two
 * triangles. */
static void test_double_coordinates(void **state) {
  (void)state;
  body d = {0};
  for (int i = 0; i < 4; i++) {
    put_f64(&d, corner[i][0]);
    put_u8(&d, 7);
    put_f64(&d, corner[i][1]);
    put_f64(&d, corner[i][2]);
  }
  put_u8(&d, 4);
  for (int i = 0; i < 4; i++)
    put_i32(&d, i);
  write_ply("format binary_little_endian 1.0\nelement vertex 4\n"
            "property double x\nproperty uchar red\nproperty double y\n"
            "property float64 z\nelement face 1\n"
            "property list uchar int vertex_indices\nend_header\n",
            &d);
  hc_mesh m;
  assert_int_equal(hc_mesh_load_ply(&m, path), HC_OK);
  assert_corners(&m, 4);
  assert_int_equal(m.nf, 2);
  const int want[6] = {0, 1, 2, 0, 2, 3};
  assert_memory_equal(m.f, want, sizeof want);
  hc_mesh_release(&m);
}

/* ASCII, CRLF line ends, an unknown element between, extra vertex and
 * face properties, a list in the vertex. */
static void test_ascii(void **state) {
  (void)state;
  write_ply("format ascii 1.0\r\ncomment made by hand\r\n"
            "element vertex 5\r\nproperty float x\r\nproperty float y\r\n"
            "property float z\r\nproperty list uchar int tags\r\n"
            "element material 2\r\nproperty float shine\r\n"
            "element face 2\r\nproperty uchar flags\r\n"
            "property list uchar uint vertex_indices\r\n"
            "property float quality\r\nend_header\r\n"
            "0 0 0 0\n1 0 0 2 5 6\n1 1 0 0\n0 1 0 1 9\n0.5 0.5 1 0\n"
            "0.25\n1e3\n"
            "1 3 0 1 4 0.5\n2 3 1 2 4 -1\n",
            NULL);
  hc_mesh m;
  assert_int_equal(hc_mesh_load_ply(&m, path), HC_OK);
  assert_corners(&m, 5);
  assert_int_equal(m.nf, 2);
  const int want[6] = {0, 1, 4, 1, 2, 4};
  assert_memory_equal(m.f, want, sizeof want);
  hc_mesh_release(&m);
  write_ply("format ascii 1.0\nelement vertex 1\nproperty float x\n"
            "property float y\nproperty float z\nend_header\n0 nan 0\n",
            NULL);
  assert_refused(HC_E_FORMAT, "vertex 0: y = nan is not a finite float");
  write_ply("format ascii 1.0\nelement vertex 1\nproperty float x\n"
            "property float y\nproperty float z\nelement face 1\n"
            "property list uchar int vertex_indices\nend_header\n"
            "0 0 0\n3 0 0 0.5\n",
            NULL);
  assert_refused(HC_E_FORMAT, "face 0: not a number of its type");
  /* A 150-character number was read as two values, shifting the rest. */
  char text[512];
  int k = snprintf(text, sizeof text,
                   "format ascii 1.0\nelement vertex 2\nproperty float x\n"
                   "property float y\nproperty float z\nend_header\n0.5");
  memset(text + k, '0', 150);
  snprintf(text + k + 150, sizeof text - (size_t)(k + 150), "1 2 3\n4 5 6\n");
  write_ply(text, NULL);
  assert_refused(HC_E_FORMAT, "vertex 0: value longer than 126 characters");
}

/* An element other than vertex and face no longer replaces the face
 * count; faces may come first, with their own extra properties. */
static void test_other_elements_and_order(void **state) {
  (void)state;
  body d = {0};
  put_u8(&d, 1); /* face 0: flags, list int int, quality */
  put_i32(&d, 3);
  put_i32(&d, 0);
  put_i32(&d, 1);
  put_i32(&d, 2);
  put_f32(&d, 0.5f);
  for (int i = 0; i < 3; i++)
    for (int k = 0; k < 3; k++)
      put_f32(&d, corner[i][k]);
  for (int i = 0; i < 5; i++)
    put_f32(&d, (float)i); /* material: 5 floats */
  write_ply("format binary_little_endian 1.0\nelement face 1\n"
            "property uchar flags\nproperty list int int vertex_indices\n"
            "property float quality\nelement vertex 3\nproperty float x\n"
            "property float y\nproperty float z\nelement material 5\n"
            "property float shine\nend_header\n",
            &d);
  hc_mesh m;
  assert_int_equal(hc_mesh_load_ply(&m, path), HC_OK);
  assert_corners(&m, 3);
  assert_int_equal(m.nf, 1);
  hc_mesh_release(&m);
}

/* Header lines are whole lines: a long comment is one line (fgets with
 * 512 bytes made its tail a line of its own), a line past the limit is
 * refused. */
static void test_long_header_lines(void **state) {
  (void)state;
  char head[4096];
  body d = {0};
  for (int i = 0; i < 3; i++)
    for (int k = 0; k < 3; k++)
      put_f32(&d, corner[i][k]);
  int n = snprintf(head, sizeof head,
                   "format binary_little_endian 1.0\nelement vertex 3\n"
                   "property float x\nproperty float y\nproperty float z\n"
                   "comment ");
  memset(head + n, 'a', 503); /* the line's 512th byte starts "element" */
  snprintf(head + n + 503, sizeof head - (size_t)(n + 503),
           "element face 9\nend_header\n");
  write_ply(head, &d);
  hc_mesh m;
  assert_int_equal(hc_mesh_load_ply(&m, path), HC_OK);
  assert_int_equal(m.nv, 3);
  assert_int_equal(m.nf, 0);
  hc_mesh_release(&m);
  memset(head + n, 'a', 1100);
  snprintf(head + n + 1100, sizeof head - (size_t)(n + 1100), "\nend_header\n");
  write_ply(head, &d);
  assert_refused(HC_E_FORMAT, "header line 7 longer than 1022 bytes");
  /* 1022 bytes is the limit with either end of line: "comment " and 1014
   * more, then CRLF, loads; one byte more does not. */
  for (int extra = 0; extra < 2; extra++) {
    memset(head + n, 'a', (size_t)(1014 + extra));
    snprintf(head + n + 1014 + extra, sizeof head - (size_t)(n + 1014 + extra),
             "\r\nend_header\n");
    write_ply(head, &d);
    if (extra) {
      assert_refused(HC_E_FORMAT, "header line 7 longer than 1022 bytes");
      continue;
    }
    assert_int_equal(hc_mesh_load_ply(&m, path), HC_OK);
    hc_mesh_release(&m);
  }
  /* A NUL byte used to end the line early and hand its tail back as a
   * line of its own ("unknown keyword 'lement'"). */
  FILE *f = fopen(path, "wb");
  assert_non_null(f);
  fputs("ply\nformat binary_little_endian 1.0\ncomment x", f);
  fputc(0, f);
  fputs("element vertex 1\nend_header\n", f);
  fclose(f);
  assert_refused(HC_E_FORMAT, "not text");
}

/* Types the reader cannot take are refused by name, not misread. */
static void test_refused_by_name(void **state) {
  (void)state;
  const char *xyz = "format binary_little_endian 1.0\nelement vertex 0\n"
                    "property float x\nproperty float y\nproperty float z\n";
  char head[512];
  write_ply("format binary_little_endian 1.0\nelement vertex 1\n"
            "property int x\nproperty int y\nproperty int z\nend_header\n",
            NULL);
  assert_refused(HC_E_FORMAT, "vertex property x: int not supported");
  snprintf(head, sizeof head,
           "%selement face 0\nproperty list uchar ushort vertex_indices\n"
           "end_header\n",
           xyz);
  write_ply(head, NULL);
  assert_refused(HC_E_FORMAT, "list uchar ushort not supported");
  snprintf(head, sizeof head,
           "%selement face 0\nproperty int vertex_indices\n"
           "end_header\n",
           xyz);
  write_ply(head, NULL);
  assert_refused(HC_E_FORMAT, "vertex_indices: int, not a list");
  write_ply("format binary_big_endian 1.0\nend_header\n", NULL);
  assert_refused(HC_E_FORMAT, "format binary_big_endian not supported");
  snprintf(head, sizeof head, "%sproperty half w\nend_header\n", xyz);
  write_ply(head, NULL);
  assert_refused(HC_E_FORMAT, "property w: unknown type half");
  write_ply("format ascii 1.0\nelement vertex 0\nproperty float x\n"
            "property float z\nend_header\n",
            NULL);
  assert_refused(HC_E_FORMAT, "vertex property y missing");
  snprintf(head, sizeof head, "%selement face 0\nelement face 0\nend_header\n",
           xyz);
  write_ply(head, NULL);
  assert_refused(HC_E_FORMAT, "element face twice");
  write_ply("format ascii 1.0\nelement vertex 0\nbogus line\n", NULL);
  assert_refused(HC_E_FORMAT, "unknown keyword 'bogus'");
}

/* Infinite and NaN vertices are refused at load, named. */
static void test_non_finite_vertex(void **state) {
  (void)state;
  const char *head = "format binary_little_endian 1.0\nelement vertex 2\n"
                     "property float x\nproperty float y\nproperty float z\n"
                     "end_header\n";
  body d = {0};
  put_f32(&d, 0), put_f32(&d, 0), put_f32(&d, 0);
  put_f32(&d, 1), put_f32(&d, INFINITY), put_f32(&d, 0);
  write_ply(head, &d);
  assert_refused(HC_E_FORMAT, "vertex 1: y = inf");
  d.n = 12;
  put_f32(&d, NAN), put_f32(&d, 0), put_f32(&d, 0);
  write_ply(head, &d);
  assert_refused(HC_E_FORMAT, "vertex 1: x = nan");
  d = (body){0}; /* a finite double that no float holds */
  put_f64(&d, 1e300), put_f64(&d, 0), put_f64(&d, 0);
  write_ply("format binary_little_endian 1.0\nelement vertex 1\n"
            "property double x\nproperty double y\nproperty double z\n"
            "end_header\n",
            &d);
  assert_refused(HC_E_FORMAT, "vertex 0: x = 1e+300");
}

/* Faces: indices checked against the vertex count, short faces and
 * truncated data named. */
static void test_bad_faces(void **state) {
  (void)state;
  const char *head = "format binary_little_endian 1.0\nelement vertex 3\n"
                     "property float x\nproperty float y\nproperty float z\n"
                     "element face 1\nproperty list uchar int vertex_indices\n"
                     "end_header\n";
  body d = {0};
  for (int i = 0; i < 9; i++)
    put_f32(&d, 0);
  size_t at = d.n;
  put_u8(&d, 3), put_i32(&d, 0), put_i32(&d, 1), put_i32(&d, 3);
  write_ply(head, &d);
  assert_refused(HC_E_FORMAT, "face 0: index 3 of 3 vertices");
  d.n = at;
  put_u8(&d, 2), put_i32(&d, 0), put_i32(&d, 1);
  write_ply(head, &d);
  assert_refused(HC_E_FORMAT, "face 0: a face needs 3 or more vertices");
  d.n = at;
  put_u8(&d, 3), put_i32(&d, 0);
  write_ply(head, &d);
  assert_refused(HC_E_FORMAT, "face 0: truncated");
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_round_trip),
      cmocka_unit_test(test_double_coordinates),
      cmocka_unit_test(test_ascii),
      cmocka_unit_test(test_other_elements_and_order),
      cmocka_unit_test(test_long_header_lines),
      cmocka_unit_test(test_refused_by_name),
      cmocka_unit_test(test_non_finite_vertex),
      cmocka_unit_test(test_bad_faces),
  };
  return cmocka_run_group_tests(tests, setup, teardown);
}
