/* Take files: write and read back, reopen and append, a torn tail cut on
 * open (data and index), a damaged index entry rebuilt from the data,
 * damaged records skipped (also read while appending), session markers and
 * version 1 takes, files that are not takes refused, and an appending
 * take's memory not growing with its records. */
#include "testutil.h"

#include <fcntl.h>
#include <malloc.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "../src/net/take.h"

static char dir[] = "/tmp/hc_take_XXXXXX";
static char path[256], ipath[300];

static int setup(void **state) {
  (void)state;
  assert_non_null(mkdtemp(dir));
  snprintf(path, sizeof path, "%s/t.take", dir);
  snprintf(ipath, sizeof ipath, "%s/t.take.idx", dir);
  return 0;
}
static int teardown(void **state) {
  (void)state;
  unlink(path);
  unlink(ipath);
  rmdir(dir);
  return 0;
}
static void clean(void) {
  unlink(path);
  unlink(ipath);
}

/* Record i: header of 48 bytes of value i, payload of 10 + i bytes of
 * value 255 - i, arrival 1000 + i. */
static void write_n(int from, int to) {
  hc_take *t;
  assert_int_equal(hc_take_open(&t, path, HC_TAKE_APPEND, NULL), HC_OK);
  for (int i = from; i < to; i++) {
    uint8_t h[48], p[64];
    memset(h, i, sizeof h);
    memset(p, 255 - i, sizeof p);
    assert_int_equal(
        hc_take_append(t, 1000u + (unsigned)i, h, 48, p, 10u + (unsigned)i),
        HC_OK);
  }
  hc_take_close(t);
}

static void check_n(int n, hc_take_mode mode, hc_take_info *info) {
  hc_take *t;
  assert_int_equal(hc_take_open(&t, path, mode, info), HC_OK);
  assert_int_equal(hc_take_count(t), n);
  for (int i = 0; i < n; i++) {
    hc_take_record r;
    assert_int_equal(hc_take_read(t, (uint64_t)i, &r), HC_OK);
    assert_int_equal(r.recv_ns, 1000 + i);
    assert_int_equal(r.hdr_len, 48);
    assert_int_equal(r.payload_len, 10 + i);
    assert_int_equal(r.hdr[47], i);
    assert_int_equal(r.payload[r.payload_len - 1], 255 - i);
  }
  hc_take_record r;
  assert_int_equal(hc_take_read(t, (uint64_t)n, &r), HC_E_INVAL);
  hc_take_close(t);
}

static off_t size_of(const char *p) {
  struct stat st;
  assert_int_equal(stat(p, &st), 0);
  return st.st_size;
}

/* Sizes by hand: 16-byte file header + records of 24 + 48 + (10 + i);
 * 3 records: 16 + 82 + 83 + 84 = 265 bytes; index 16 + 3 * 24 = 88. */
static void test_roundtrip_and_append(void **state) {
  (void)state;
  clean();
  write_n(0, 3);
  assert_int_equal(size_of(path), 265);
  assert_int_equal(size_of(ipath), 88);
  hc_take_info info;
  check_n(3, HC_TAKE_READ, &info);
  assert_int_equal(info.records, 3);
  assert_int_equal(info.cut_bytes + info.index_bad + info.reindexed, 0);
  write_n(3, 5);
  check_n(5, HC_TAKE_READ, NULL);
}

/* A record torn after 30 of its 85 bytes: reading ignores it, appending
 * cuts it (the data file is back at 16 + 82 + 83 + 84 = 265 bytes) and
 * the next record follows the last good one. */
static void test_torn_tail(void **state) {
  (void)state;
  clean();
  write_n(0, 4);
  assert_int_equal(truncate(path, 265 + 30), 0);
  hc_take_info info;
  check_n(3, HC_TAKE_READ, &info);
  assert_int_equal(info.cut_bytes, 30);
  check_n(3, HC_TAKE_APPEND, &info);
  assert_int_equal(size_of(path), 265);
  assert_int_equal(size_of(ipath), 88);
  write_n(3, 6);
  check_n(6, HC_TAKE_READ, &info);
  assert_int_equal(info.cut_bytes, 0);
}

/* Crash between the record and its index entry: the index lacks the last
 * two entries (and has half of one); the records are indexed again. */
static void test_index_behind(void **state) {
  (void)state;
  clean();
  write_n(0, 5);
  assert_int_equal(truncate(ipath, 16 + 3 * 24 + 10), 0);
  hc_take_info info;
  /* A reader takes entries 0..2 from the index, 3..4 from its scan. */
  check_n(5, HC_TAKE_READ, &info);
  assert_int_equal(info.reindexed, 2);
  assert_int_equal(size_of(ipath), 16 + 3 * 24 + 10);
  check_n(5, HC_TAKE_APPEND, &info);
  assert_int_equal(info.reindexed, 2);
  assert_int_equal(size_of(ipath), 16 + 5 * 24);
  check_n(5, HC_TAKE_READ, &info);
  assert_int_equal(info.reindexed, 0);
}

/* A flipped byte in index entry 1: entries 1.. are refused by their CRC
 * and rebuilt from the data, nothing is lost. */
static void test_bad_index(void **state) {
  (void)state;
  clean();
  write_n(0, 4);
  int fd = open(ipath, O_RDWR);
  uint8_t b;
  assert_int_equal(pread(fd, &b, 1, 16 + 24 + 3), 1);
  b ^= 0x40;
  assert_int_equal(pwrite(fd, &b, 1, 16 + 24 + 3), 1);
  close(fd);
  hc_take_info info;
  check_n(4, HC_TAKE_READ, &info);
  assert_int_equal(info.index_bad, 3);
  assert_int_equal(info.reindexed, 3);
}

/* Reads records 0 .. n - 1 but bad (damaged: HC_E_FORMAT), as written. */
static void check_but(hc_take *t, int n, int bad) {
  assert_int_equal(hc_take_count(t), n);
  for (int i = 0; i < n; i++) {
    hc_take_record r;
    assert_int_equal(hc_take_read(t, (uint64_t)i, &r),
                     i == bad ? HC_E_FORMAT : HC_OK);
    if (i != bad)
      assert_int_equal(r.payload[r.payload_len - 1], 255 - i);
  }
}

/* A damaged byte inside record 2's payload, with no index: the scan finds
 * record 3 after it (it used to cut 2 and 3 as a torn tail); record 2 is
 * indexed as damaged, fails its read, and appending keeps record 3. */
static void test_damaged_record(void **state) {
  (void)state;
  clean();
  write_n(0, 4);
  int fd = open(path, O_RDWR);
  uint8_t b = 0;
  assert_int_equal(pwrite(fd, &b, 1, 16 + 82 + 83 + 24 + 48 + 2), 1);
  close(fd);
  unlink(ipath); /* no index at all: everything from a scan */
  hc_take_info info;
  hc_take *t;
  assert_int_equal(hc_take_open(&t, path, HC_TAKE_READ, &info), HC_OK);
  check_but(t, 4, 2);
  assert_int_equal(info.damaged, 1);
  assert_int_equal(info.cut_bytes, 0);
  hc_take_close(t);
  assert_int_equal(hc_take_open(&t, path, HC_TAKE_APPEND, &info), HC_OK);
  hc_take_close(t);
  write_n(4, 5);
  assert_int_equal(hc_take_open(&t, path, HC_TAKE_READ, &info), HC_OK);
  check_but(t, 5, 2);
  assert_int_equal(info.damaged + info.index_bad + info.reindexed, 0);
  hc_take_close(t);
}

/* Appending keeps no index in memory, so a read while appending takes its
 * entry from FILE.idx: the entries the scan wrote on open, the damaged
 * region's (it fails its read) and those after it, then a session marker
 * (a record, counted) and a packet appended after it. */
static void test_append_after_damage(void **state) {
  (void)state;
  clean();
  write_n(0, 4);
  int fd = open(path, O_RDWR);
  uint8_t b = 0;
  assert_int_equal(pwrite(fd, &b, 1, 16 + 82 + 2), 1);
  close(fd);
  unlink(ipath);
  hc_take_info info;
  hc_take *t;
  assert_int_equal(hc_take_open(&t, path, HC_TAKE_APPEND, &info), HC_OK);
  assert_int_equal(info.damaged, 1);
  assert_int_equal(info.records, 4);
  assert_int_equal(info.cut_bytes, 0);
  check_but(t, 4, 1);
  assert_int_equal(hc_take_mark_session(t, 7000), HC_OK);
  uint8_t h[48], p[64];
  memset(h, 5, sizeof h);
  memset(p, 250, sizeof p);
  assert_int_equal(hc_take_append(t, 1005, h, 48, p, 15), HC_OK);
  assert_int_equal(hc_take_count(t), 6);
  hc_take_record r;
  assert_int_equal(hc_take_read(t, 4, &r), HC_OK);
  assert_true(r.session);
  assert_int_equal(r.recv_ns, 7000);
  assert_int_equal(hc_take_read(t, 5, &r), HC_OK);
  assert_false(r.session);
  assert_int_equal(r.payload[r.payload_len - 1], 250);
  assert_int_equal(hc_take_read(t, 1, &r), HC_E_FORMAT);
  assert_int_equal(hc_take_read(t, 3, &r), HC_OK);
  assert_int_equal(r.recv_ns, 1003);
  hc_take_close(t);
  assert_int_equal(hc_take_open(&t, path, HC_TAKE_READ, &info), HC_OK);
  assert_int_equal(info.records, 6);
  assert_int_equal(info.damaged + info.index_bad + info.reindexed, 0);
  assert_int_equal(hc_take_read(t, 1, &r), HC_E_FORMAT);
  assert_int_equal(hc_take_read(t, 4, &r), HC_OK);
  assert_true(r.session);
  hc_take_close(t);
}

/* Damage that breaks the record's length (its header) with a good index:
 * the record fails its read, the ones after it read. */
static void test_damaged_header(void **state) {
  (void)state;
  clean();
  write_n(0, 4);
  int fd = open(path, O_RDWR);
  uint8_t b[4] = {0xde, 0xad, 0xbe, 0xef};
  assert_int_equal(pwrite(fd, b, 4, 16 + 82 + 4), 4);
  close(fd);
  hc_take *t;
  assert_int_equal(hc_take_open(&t, path, HC_TAKE_READ, NULL), HC_OK);
  check_but(t, 4, 1);
  hc_take_close(t);
  unlink(ipath); /* the same from a scan */
  assert_int_equal(hc_take_open(&t, path, HC_TAKE_READ, NULL), HC_OK);
  check_but(t, 4, 1);
  hc_take_close(t);
}

/* Session markers: empty records flagged as such; a version 1 take (no
 * markers) is read, and marking a session in it makes it version 2. */
static void test_sessions(void **state) {
  (void)state;
  clean();
  write_n(0, 2);
  int fd = open(path, O_RDWR);
  uint8_t v[4] = {1, 0, 0, 0};
  assert_int_equal(pwrite(fd, v, 4, 8), 4);
  close(fd);
  check_n(2, HC_TAKE_READ, NULL);
  hc_take *t;
  assert_int_equal(hc_take_open(&t, path, HC_TAKE_APPEND, NULL), HC_OK);
  assert_int_equal(hc_take_mark_session(t, 5000), HC_OK);
  hc_take_close(t);
  fd = open(path, O_RDONLY);
  assert_int_equal(pread(fd, v, 4, 8), 4);
  close(fd);
  assert_int_equal(v[0], 2);
  assert_int_equal(hc_take_open(&t, path, HC_TAKE_READ, NULL), HC_OK);
  assert_int_equal(hc_take_count(t), 3);
  hc_take_record r;
  assert_int_equal(hc_take_read(t, 1, &r), HC_OK);
  assert_false(r.session);
  assert_int_equal(hc_take_read(t, 2, &r), HC_OK);
  assert_true(r.session);
  assert_int_equal(r.recv_ns, 5000);
  hc_take_close(t);
  fd = open(path, O_RDWR);
  v[0] = 3;
  assert_int_equal(pwrite(fd, v, 4, 8), 4);
  close(fd);
  assert_int_equal(hc_take_open(&t, path, HC_TAKE_READ, NULL), HC_E_FORMAT);
}

static void test_not_a_take(void **state) {
  (void)state;
  clean();
  FILE *f = fopen(path, "w");
  fputs("this is not a take file at all\n", f);
  fclose(f);
  hc_take *t;
  assert_int_equal(hc_take_open(&t, path, HC_TAKE_READ, NULL), HC_E_FORMAT);
  assert_int_equal(hc_take_open(&t, path, HC_TAKE_APPEND, NULL), HC_E_FORMAT);
  clean();
  assert_int_equal(hc_take_open(&t, path, HC_TAKE_READ, NULL), HC_E_IO);
  assert_null(t);
  write_n(0, 1);
  assert_int_equal(hc_take_open(&t, path, HC_TAKE_READ, NULL), HC_OK);
  uint8_t h[4] = {0};
  assert_int_equal(hc_take_append(t, 0, h, 4, h, 4), HC_E_INVAL);
  hc_take_close(t);
}

static size_t heap_in_use(void) {
  struct mallinfo2 m = mallinfo2();
  return m.uordblks + m.hblkhd;
}

/* A recording host appends for days: 50000 records (a 24-byte index entry
 * each in memory would be 1.2 MB) leave the heap where it was, and the
 * take reads back whole; a reader opening it (a replay of the day) holds
 * no index in memory either. (Under a sanitizer mallinfo2 sees nothing.) */
static void test_append_memory_flat(void **state) {
  (void)state;
  clean();
  hc_take *t;
  assert_int_equal(hc_take_open(&t, path, HC_TAKE_APPEND, NULL), HC_OK);
  uint8_t h[48] = {0}, p[16] = {0};
  assert_int_equal(hc_take_append(t, 1, h, 48, p, 16), HC_OK);
  size_t before = heap_in_use();
  for (unsigned i = 0; i < 50000; i++)
    assert_int_equal(hc_take_append(t, 2 + i, h, 48, p, 16), HC_OK);
  size_t after = heap_in_use();
  assert_int_equal(hc_take_count(t), 50001);
  hc_take_record r;
  assert_int_equal(hc_take_read(t, 40000, &r), HC_OK);
  assert_int_equal(r.recv_ns, 40001);
  hc_take_close(t);
  if (after > before + 64 * 1024)
    fail_msg("heap grew by %zu bytes over 50000 appends", after - before);
  hc_take_info info;
  before = heap_in_use();
  assert_int_equal(hc_take_open(&t, path, HC_TAKE_READ, &info), HC_OK);
  after = heap_in_use();
  assert_int_equal(info.records, 50001);
  assert_int_equal(info.index_bad + info.reindexed + info.cut_bytes, 0);
  assert_int_equal(hc_take_read(t, 50000, &r), HC_OK);
  assert_int_equal(r.recv_ns, 50001);
  hc_take_close(t);
  if (after > before + 64 * 1024)
    fail_msg("opening to read took %zu bytes of heap", after - before);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_roundtrip_and_append),
      cmocka_unit_test(test_torn_tail),
      cmocka_unit_test(test_index_behind),
      cmocka_unit_test(test_bad_index),
      cmocka_unit_test(test_damaged_record),
      cmocka_unit_test(test_damaged_header),
      cmocka_unit_test(test_append_after_damage),
      cmocka_unit_test(test_sessions),
      cmocka_unit_test(test_not_a_take),
      cmocka_unit_test(test_append_memory_flat),
  };
  return cmocka_run_group_tests(tests, setup, teardown);
}
