#define _GNU_SOURCE
#include "take.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "../codec/crc32c.h"
#include "../core/le.h"

#define FILE_HDR 16
#define REC_HDR 24
#define IDX_ENTRY 24
#define VERSION 2u /* 2: session markers; 1 is read too */
static const uint8_t data_magic[8] = {'H', 'C', 'T', 'A', 'K', 'E', 0, 1};
static const uint8_t idx_magic[8] = {'H', 'C', 'T', 'I', 'D', 'X', 0, 1};
#define REC_MAGIC 0x43524348u /* "HCRC" little-endian */

typedef struct {
  uint64_t off, recv_ns;
  uint32_t len;
} entry;

/* Entries that FILE.idx holds and that passed their checks at open are
 * read from it again when needed, so neither a replay of a day's take nor
 * an appending host holds its index in memory. Only a reader keeps the
 * entries the open's scan found past them (records a crash left without
 * an entry, damaged regions): it cannot write them. */
struct hc_take {
  int fd, ifd;
  hc_take_mode mode;
  entry *e;             /* [n - idx_n], read mode only: the scan's */
  uint64_t idx_n;       /* entries 0 .. idx_n - 1 come from FILE.idx */
  uint64_t n, cap, end; /* end: offset after the last record */
  uint64_t last_off;    /* offset of the last record (while opening) */
  uint32_t version;     /* of the data file */
  uint8_t *buf;
  size_t buf_cap;
  char path[4096];
};

static hc_status write_all(int fd, const void *buf, size_t len, off_t off,
                           const char *what) {
  const uint8_t *p = buf;
  while (len) {
    ssize_t w = pwrite(fd, p, len, off);
    if (w < 0 && errno == EINTR)
      continue;
    if (w <= 0)
      return hc_fail(HC_E_IO, "%s: write failed: %s", what, strerror(errno));
    p += w;
    len -= (size_t)w;
    off += w;
  }
  return HC_OK;
}

/* 1: all len bytes read; 0: end of file first; -1: error. */
static int read_all(int fd, void *buf, size_t len, off_t off) {
  uint8_t *p = buf;
  while (len) {
    ssize_t r = pread(fd, p, len, off);
    if (r < 0 && errno == EINTR)
      continue;
    if (r < 0)
      return -1;
    if (r == 0)
      return 0;
    p += r;
    len -= (size_t)r;
    off += r;
  }
  return 1;
}

static hc_status grow_buf(hc_take *t, size_t need) {
  if (need <= t->buf_cap)
    return HC_OK;
  uint8_t *b = realloc(t->buf, need);
  if (!b)
    return hc_fail(HC_E_NOMEM, "take buffer");
  t->buf = b;
  t->buf_cap = need;
  return HC_OK;
}

/* A record's entry: counted, and kept only by a reader past FILE.idx's. */
static hc_status push(hc_take *t, uint64_t off, uint64_t recv_ns,
                      uint32_t len) {
  t->last_off = off;
  if (t->mode == HC_TAKE_APPEND || t->n < t->idx_n) {
    t->n++;
    t->end = off + len;
    return HC_OK;
  }
  if (t->n - t->idx_n == t->cap) {
    uint64_t cap = t->cap ? t->cap * 2 : 1024;
    entry *e = realloc(t->e, cap * sizeof *e);
    if (!e)
      return hc_fail(HC_E_NOMEM, "take index");
    t->e = e;
    t->cap = cap;
  }
  t->e[t->n++ - t->idx_n] = (entry){off, recv_ns, len};
  t->end = off + len;
  return HC_OK;
}

/* Reads and checks the record at off; 1 when whole and intact. */
static int check_record(hc_take *t, uint64_t off, uint64_t size,
                        uint64_t *recv_ns, uint32_t *len) {
  uint8_t h[REC_HDR];
  if (off + REC_HDR > size || read_all(t->fd, h, REC_HDR, (off_t)off) != 1)
    return 0;
  uint32_t hl = hc_get32(h + 4), pl = hc_get32(h + 8);
  if (hc_get32(h) != REC_MAGIC || hl > HC_TAKE_MAX_HEADER ||
      pl > HC_TAKE_MAX_PAYLOAD)
    return 0;
  uint64_t total = REC_HDR + (uint64_t)hl + pl;
  if (off + total > size || grow_buf(t, hl + pl + 1) != HC_OK ||
      read_all(t->fd, t->buf, hl + pl, (off_t)(off + REC_HDR)) != 1)
    return 0;
  uint32_t crc = hc_crc32c(hc_crc32c(0, h, 20), t->buf, hl + pl);
  if (crc != hc_get32(h + 20))
    return 0;
  *recv_ns = hc_get64(h + 12);
  *len = (uint32_t)total;
  return 1;
}

/* Accepts index entries while they pass their CRC and chain contiguously
 * through the data file; returns how many failed (the rest of the file). */
static hc_status load_index(hc_take *t, uint64_t size, hc_take_info *info) {
  struct stat st;
  if (fstat(t->ifd, &st) != 0)
    return hc_fail(HC_E_IO, "%s.idx: %s", t->path, strerror(errno));
  uint8_t h[FILE_HDR];
  if (st.st_size < FILE_HDR || read_all(t->ifd, h, FILE_HDR, 0) != 1 ||
      memcmp(h, idx_magic, 8) != 0) {
    info->index_bad = st.st_size > FILE_HDR ? 1 : 0;
    return HC_OK;
  }
  uint64_t count = ((uint64_t)st.st_size - FILE_HDR) / IDX_ENTRY;
  uint64_t expect = FILE_HDR;
  t->idx_n = UINT64_MAX; /* counted only: they stay in FILE.idx */
  for (uint64_t i = 0; i < count; i++) {
    uint8_t b[IDX_ENTRY];
    if (read_all(t->ifd, b, IDX_ENTRY, (off_t)(FILE_HDR + i * IDX_ENTRY)) != 1)
      return hc_fail(HC_E_IO, "%s.idx: read failed", t->path);
    uint64_t off = hc_get64(b), len = hc_get32(b + 16);
    if (hc_crc32c(0, b, 20) != hc_get32(b + 20) || off != expect || !len ||
        off + len > size) { /* a damaged region may be shorter */
      info->index_bad = count - i;
      break;
    }
    HC_TRY(push(t, off, hc_get64(b + 8), (uint32_t)len));
    expect = off + len;
  }
  /* The last indexed record may be the one a crash tore; the entries
   * chain, so the one before it ends where it starts. */
  uint64_t r;
  uint32_t l;
  if (t->n && !check_record(t, t->last_off, size, &r, &l)) {
    t->n--;
    t->end = t->last_off;
    info->index_bad++;
  }
  t->idx_n = t->n;
  return HC_OK;
}

static hc_status write_entry(hc_take *t, uint64_t i, entry e) {
  uint8_t b[IDX_ENTRY];
  hc_put64(b, e.off);
  hc_put64(b + 8, e.recv_ns);
  hc_put32(b + 16, e.len);
  hc_put32(b + 20, hc_crc32c(0, b, 20));
  return write_all(t->ifd, b, IDX_ENTRY, (off_t)(FILE_HDR + i * IDX_ENTRY),
                   "take index");
}

/* Entry i < n: from FILE.idx, checked again, or a reader's scanned one. */
static hc_status get_entry(hc_take *t, uint64_t i, entry *e) {
  if (t->mode == HC_TAKE_READ && i >= t->idx_n) {
    *e = t->e[i - t->idx_n];
    return HC_OK;
  }
  uint8_t b[IDX_ENTRY];
  if (read_all(t->ifd, b, IDX_ENTRY, (off_t)(FILE_HDR + i * IDX_ENTRY)) != 1 ||
      hc_crc32c(0, b, 20) != hc_get32(b + 20))
    return hc_fail(HC_E_FORMAT, "%s.idx: entry %llu damaged", t->path,
                   (unsigned long long)i);
  *e = (entry){hc_get64(b), hc_get64(b + 8), hc_get32(b + 16)};
  return HC_OK;
}

/* Append mode: both files end exactly at the last good record (the
 * entries of re-indexed records are written as they are found). */
static hc_status repair(hc_take *t) {
  uint8_t h[FILE_HDR] = {0};
  memcpy(h, idx_magic, 8);
  hc_put32(h + 8, VERSION);
  HC_TRY(write_all(t->ifd, h, FILE_HDR, 0, "take index"));
  if (ftruncate(t->fd, (off_t)t->end) != 0 ||
      ftruncate(t->ifd, (off_t)(FILE_HDR + t->n * IDX_ENTRY)) != 0)
    return hc_fail(HC_E_IO, "%s: cannot cut the torn tail: %s", t->path,
                   strerror(errno));
  return hc_take_sync(t);
}

static hc_status init_data(hc_take *t, uint64_t *size) {
  uint8_t h[FILE_HDR] = {0};
  if (*size == 0 && t->mode == HC_TAKE_APPEND) {
    memcpy(h, data_magic, 8);
    hc_put32(h + 8, VERSION);
    HC_TRY(write_all(t->fd, h, FILE_HDR, 0, "take file"));
    *size = FILE_HDR;
    t->version = VERSION;
    return HC_OK;
  }
  if (*size < FILE_HDR || read_all(t->fd, h, FILE_HDR, 0) != 1 ||
      memcmp(h, data_magic, 8) != 0)
    return hc_fail(HC_E_FORMAT, "%s: not a hullcast take file", t->path);
  t->version = hc_get32(h + 8);
  if (t->version != 1 && t->version != VERSION)
    return hc_fail(HC_E_FORMAT, "%s: take version %u, expected 1..%u", t->path,
                   t->version, VERSION);
  return HC_OK;
}

/* The next intact record after damage at t->end, looked for as far as the
 * longest record reaches (a damaged record hides at most its own bytes);
 * 0 when there is none: the rest is a torn tail. */
static hc_status resync(hc_take *t, uint64_t size, uint64_t *next) {
  *next = 0;
  uint64_t from = t->end + 1,
           to = t->end + REC_HDR + HC_TAKE_MAX_HEADER + HC_TAKE_MAX_PAYLOAD;
  if (to > size)
    to = size;
  enum { CHUNK = 1 << 20 };
  uint8_t *b = malloc(CHUNK + 3);
  if (!b)
    return hc_fail(HC_E_NOMEM, "take scan");
  uint8_t magic[4];
  hc_put32(magic, REC_MAGIC);
  for (uint64_t at = from; at + REC_HDR <= to && !*next; at += CHUNK) {
    size_t len = (size_t)(to - at < CHUNK + 3 ? to - at : CHUNK + 3);
    if (read_all(t->fd, b, len, (off_t)at) != 1)
      break;
    for (uint8_t *p = b;
         !*next && (p = memmem(p, len - (size_t)(p - b), magic, 4)) != NULL;
         p++) {
      uint64_t r, off = at + (uint64_t)(p - b);
      uint32_t l;
      if (p - b < CHUNK && check_record(t, off, size, &r, &l))
        *next = off;
    }
  }
  free(b);
  return HC_OK;
}

/* A record (or damaged region) found by the scan past the good index
 * entries; appending writes its entry at once, as it keeps none in memory
 * (a read in append mode fetches it from FILE.idx). */
static hc_status found(hc_take *t, uint64_t off, uint64_t recv_ns,
                       uint32_t len) {
  HC_TRY(push(t, off, recv_ns, len));
  if (t->mode != HC_TAKE_APPEND)
    return HC_OK;
  return write_entry(t, t->n - 1, (entry){off, recv_ns, len});
}

static hc_status recover(hc_take *t, hc_take_info *info) {
  struct stat st;
  if (fstat(t->fd, &st) != 0)
    return hc_fail(HC_E_IO, "%s: %s", t->path, strerror(errno));
  uint64_t size = (uint64_t)st.st_size;
  HC_TRY(init_data(t, &size));
  t->end = FILE_HDR;
  if (t->ifd >= 0)
    HC_TRY(load_index(t, size, info));
  uint64_t indexed = t->n, r;
  uint32_t l;
  for (;;) {
    while (check_record(t, t->end, size, &r, &l))
      HC_TRY(found(t, t->end, r, l));
    uint64_t next;
    HC_TRY(resync(t, size, &next));
    if (!next)
      break;
    /* The damaged bytes stay indexed as one record that fails its check:
     * a replay skips and counts it, and the index stays contiguous. */
    HC_TRY(found(t, t->end, 0, (uint32_t)(next - t->end)));
    info->damaged++;
  }
  info->reindexed = t->n - indexed;
  info->cut_bytes = size - t->end;
  info->records = t->n;
  if (t->mode == HC_TAKE_APPEND)
    return repair(t);
  return HC_OK;
}

hc_status hc_take_open(hc_take **out, const char *path, hc_take_mode mode,
                       hc_take_info *info) {
  *out = NULL;
  hc_take_info dummy = {0};
  info = info ? info : &dummy;
  memset(info, 0, sizeof *info);
  hc_take *t = calloc(1, sizeof *t);
  if (!t)
    return hc_fail(HC_E_NOMEM, "take");
  t->mode = mode;
  snprintf(t->path, sizeof t->path, "%s", path);
  char ipath[4200];
  snprintf(ipath, sizeof ipath, "%s.idx", path);
  int fl = mode == HC_TAKE_APPEND ? O_RDWR | O_CREAT : O_RDONLY;
  t->fd = open(path, fl | O_CLOEXEC, 0644);
  t->ifd = open(ipath, fl | O_CLOEXEC, 0644);
  hc_status s = HC_OK;
  if (t->fd < 0 || (t->ifd < 0 && mode == HC_TAKE_APPEND))
    s = hc_fail(HC_E_IO, "%s: %s", t->fd < 0 ? path : ipath, strerror(errno));
  if (s == HC_OK)
    s = recover(t, info);
  if (s != HC_OK) {
    hc_take_close(t);
    return s;
  }
  *out = t;
  return HC_OK;
}

void hc_take_close(hc_take *t) {
  if (!t)
    return;
  if (t->fd >= 0)
    close(t->fd);
  if (t->ifd >= 0)
    close(t->ifd);
  free(t->e);
  free(t->buf);
  free(t);
}

hc_status hc_take_append(hc_take *t, uint64_t recv_ns, const void *hdr,
                         size_t hdr_len, const void *payload,
                         size_t payload_len) {
  if (t->mode != HC_TAKE_APPEND)
    return hc_fail(HC_E_INVAL, "%s: opened for reading", t->path);
  if (hdr_len > HC_TAKE_MAX_HEADER || payload_len > HC_TAKE_MAX_PAYLOAD)
    return hc_fail(HC_E_SIZE, "take record of %zu + %zu bytes too large",
                   hdr_len, payload_len);
  size_t total = REC_HDR + hdr_len + payload_len;
  HC_TRY(grow_buf(t, total));
  uint8_t *b = t->buf;
  hc_put32(b, REC_MAGIC);
  hc_put32(b + 4, (uint32_t)hdr_len);
  hc_put32(b + 8, (uint32_t)payload_len);
  hc_put64(b + 12, recv_ns);
  if (hdr_len)
    memcpy(b + REC_HDR, hdr, hdr_len);
  if (payload_len)
    memcpy(b + REC_HDR + hdr_len, payload, payload_len);
  hc_put32(b + 20,
           hc_crc32c(hc_crc32c(0, b, 20), b + REC_HDR, hdr_len + payload_len));
  uint64_t off = t->end;
  HC_TRY(write_all(t->fd, b, total, (off_t)off, "take file"));
  HC_TRY(push(t, off, recv_ns, (uint32_t)total));
  return write_entry(t, t->n - 1, (entry){off, recv_ns, (uint32_t)total});
}

hc_status hc_take_sync(hc_take *t) {
  if (fdatasync(t->fd) != 0 || fdatasync(t->ifd) != 0)
    return hc_fail(HC_E_IO, "%s: sync failed: %s", t->path, strerror(errno));
  return HC_OK;
}

uint64_t hc_take_count(const hc_take *t) { return t->n; }

hc_status hc_take_read(hc_take *t, uint64_t i, hc_take_record *rec) {
  if (i >= t->n)
    return hc_fail(HC_E_INVAL, "take record %llu of %llu",
                   (unsigned long long)i, (unsigned long long)t->n);
  entry e = {0};
  HC_TRY(get_entry(t, i, &e));
  uint64_t r;
  uint32_t l;
  if (!check_record(t, e.off, t->end, &r, &l) || l != e.len)
    return hc_fail(HC_E_FORMAT, "%s: record %llu damaged", t->path,
                   (unsigned long long)i);
  uint8_t h[REC_HDR];
  if (read_all(t->fd, h, REC_HDR, (off_t)e.off) != 1)
    return hc_fail(HC_E_IO, "%s: read failed", t->path);
  rec->recv_ns = r;
  rec->hdr_len = hc_get32(h + 4);
  rec->payload_len = hc_get32(h + 8);
  rec->hdr = t->buf;
  rec->payload = t->buf + rec->hdr_len;
  rec->session = !rec->hdr_len && !rec->payload_len;
  return HC_OK;
}

hc_status hc_take_mark_session(hc_take *t, uint64_t now_ns) {
  if (t->mode == HC_TAKE_APPEND && t->version == 1) {
    /* Readers of version 1 would take the marker for a bad packet. */
    uint8_t v[4];
    hc_put32(v, VERSION);
    HC_TRY(write_all(t->fd, v, 4, 8, "take file"));
    t->version = VERSION;
  }
  return hc_take_append(t, now_ns, NULL, 0, NULL, 0);
}
