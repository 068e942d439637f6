/* Take files: write and read back, reopen and append, a torn tail cut on
 * open (data and index), a damaged index entry rebuilt from the data, and
 * files that are not takes refused. */
#include "testutil.h"

#include <fcntl.h>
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

/* A damaged byte inside record 2's payload: records 0 and 1 survive,
 * 2 and 3 are the torn tail. */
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
  check_n(2, HC_TAKE_READ, &info);
  assert_int_equal(info.cut_bytes, 84 + 85);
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

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_roundtrip_and_append),
      cmocka_unit_test(test_torn_tail),
      cmocka_unit_test(test_index_behind),
      cmocka_unit_test(test_bad_index),
      cmocka_unit_test(test_damaged_record),
      cmocka_unit_test(test_not_a_take),
  };
  return cmocka_run_group_tests(tests, setup, teardown);
}
