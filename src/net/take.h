/* Take files: every valid packet as the host received it, appended with its
 * arrival time, for `hullcast-fuse --record` and `--replay`.
 *
 * FILE holds a 16-byte file header ("HCTAKE" 0 1, u32 version, u32 0) and
 * then records, each self-checking (all little-endian):
 *   0 u32 "HCRC"  4 u32 header length  8 u32 payload length
 *  12 u64 arrival time (ns, CLOCK_REALTIME)
 *  20 u32 CRC-32C of bytes 0..19, the header frame and the payload frame
 *  24 header frame, payload frame
 * Version 2 adds session markers: a record with both frames empty, written
 * when a host run opens the take to record, so that a replay starts a new
 * synchroniser where the live host did. Version 1 takes (no markers) are
 * read as one session; appending to one makes it version 2.
 * FILE.idx holds a 16-byte header ("HCTIDX" 0 1, ...) and one 24-byte entry
 * per record: u64 offset, u64 arrival time, u32 record length, u32 CRC-32C
 * of the entry's first 20 bytes. Records are written before their entry,
 * with write(2) and no user-space buffer, so a crash loses at most the
 * record being written.
 *
 * Opening checks the index (entry CRCs, contiguous offsets inside the data,
 * the last indexed record's CRC), then scans records past the last good
 * entry: complete ones are indexed again; after a damaged one the scan
 * looks for the next intact record (its magic and CRC, within the longest
 * record's reach) and indexes the damaged bytes as one record that fails
 * hc_take_read; when none follows, the rest is the torn tail, cut (in
 * append mode) from both files. Neither mode keeps the index in memory,
 * so neither a recording host's memory nor a replay's grows with the take:
 * hc_take_read reads its entry from FILE.idx (checked again). Appending
 * writes the entries the scan finds (damaged regions included) to FILE.idx
 * at once; reading keeps those alone in memory (none for a take whose
 * index is whole; all of them for a take without FILE.idx). Session
 * markers are records: they are counted. */
#ifndef HC_NET_TAKE_H
#define HC_NET_TAKE_H

#include <stddef.h>
#include <stdint.h>

#include "../core/status.h"

#define HC_TAKE_MAX_HEADER 4096u
#define HC_TAKE_MAX_PAYLOAD (64u << 20)

typedef struct hc_take hc_take;

typedef enum { HC_TAKE_READ, HC_TAKE_APPEND } hc_take_mode;

/* What opening found and repaired. */
typedef struct hc_take_info {
  uint64_t records;   /* usable records */
  uint64_t index_bad; /* index entries that failed their checks */
  uint64_t reindexed; /* records found past the good index entries */
  uint64_t cut_bytes; /* torn tail of the data file (cut in append mode) */
  uint64_t damaged;   /* damaged regions found between intact records */
} hc_take_info;

typedef struct hc_take_record {
  uint64_t recv_ns;
  const uint8_t *hdr, *payload; /* valid until the next read */
  size_t hdr_len, payload_len;
  int session; /* a session marker (no frames): a new host run began */
} hc_take_record;

/* Append mode creates FILE (and FILE.idx) when missing. */
hc_status hc_take_open(hc_take **out, const char *path, hc_take_mode mode,
                       hc_take_info *info);
void hc_take_close(hc_take *t);

hc_status hc_take_append(hc_take *t, uint64_t recv_ns, const void *hdr,
                         size_t hdr_len, const void *payload,
                         size_t payload_len);
/* Marks the start of a recording session (see above). */
hc_status hc_take_mark_session(hc_take *t, uint64_t now_ns);
/* Flushes both files to the disk (power-loss safety; a crash of the
 * process needs no flush). */
hc_status hc_take_sync(hc_take *t);

uint64_t hc_take_count(const hc_take *t);
/* Record i (0 .. count - 1), its CRC checked again; HC_E_FORMAT when it
 * is damaged (the next one may still be read). */
hc_status hc_take_read(hc_take *t, uint64_t i, hc_take_record *rec);

#endif
