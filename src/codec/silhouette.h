/* Silhouette coder (codec HC_CODEC_SIL_ROWZ): each mask row is predicted
 * from the row above, the way CCITT G4 codes fax lines, and the symbol
 * stream is compressed with zstd (DESIGN.md "Packet and transport": plain
 * zstd on packed bits gives 795 B on the studio masks, a row predictor
 * should do better).
 *
 * A row is its list of run boundaries ("transitions") c[0] < c[1] < ...
 * <= width: foreground runs are [c[0], c[1]), [c[2], c[3]), ...; a run that
 * reaches the row end closes at width, so the list has even length. Row
 * y is coded against the list r[0..m) of row y-1 (empty above row 0),
 * with a reference index j that starts at 0, one symbol byte each:
 *   V(d) = HC_SIL_SYM_V0 + d, |d| <= HC_SIL_VMAX: next c = r[j] + d; j++.
 *   PASS: the reference pair r[j], r[j+1] has no counterpart; j += 2.
 *   H, varint a: next c is explicit: c = p + 1 + a with p the previous
 *        c of this row (c = a at the row start). Then j moves to the
 *        other parity: j = j - 1 (j + 1 when j is 0), and j += 2 while
 *        j < m and r[j] <= c (G4's b1: first boundary of the next
 *        boundary's direction right of c).
 *   EOL: end of the row.
 * Varints are LEB128 (7 bits a byte, low first), at most 3 bytes.
 * Binary masks code pixels equal to 255 (anything else is background, so
 * a shadow label 50 reads as background, as DESIGN.md "Formats" says);
 * masks with shadow labels code two such planes, 255 and 50, row by row
 * interleaved (foreground row, then shadow row). The compressed payload
 * is one zstd frame and nothing else. */
#ifndef HC_CODEC_SILHOUETTE_H
#define HC_CODEC_SILHOUETTE_H

#include <stddef.h>

#include "../core/image.h"
#include "packet.h"

enum {
  HC_SIL_VMAX = 16,
  HC_SIL_SYM_V0 = HC_SIL_VMAX, /* V(d) is V0 + d: bytes 0 .. 2 * VMAX */
  HC_SIL_SYM_PASS = 2 * HC_SIL_VMAX + 1,
  HC_SIL_SYM_H,
  HC_SIL_SYM_EOL,
};

/* zstd level unless told otherwise (the speed/size trade measured best). */
#define HC_SIL_DEFAULT_LEVEL 3
/* zstd window (log2 bytes) the encoder uses and the decoder accepts, so a
 * crafted frame cannot make the decoder allocate a large window. */
#define HC_SIL_WINDOW_LOG 20

typedef enum hc_sil_levels {
  HC_SIL_BINARY = 1, /* 0/255 */
  HC_SIL_SHADOW = 2, /* 0/50/255 */
} hc_sil_levels;

/* Reusable state: zstd contexts and row buffers. One per thread; frame
 * after frame it allocates nothing once warmed up. */
typedef struct hc_sil_coder hc_sil_coder;

/* level: zstd level, ZSTD_minCLevel() .. ZSTD_maxCLevel() (0: zstd's
 * default, 3). */
hc_status hc_sil_coder_new(hc_sil_coder **out, int level);
void hc_sil_coder_free(hc_sil_coder *c);

/* Largest payload any width x height mask can encode to (0 when the size
 * is out of range). Realistic masks need far less (about 0.5 KB at
 * 1024x768); encoders normally pass a smaller cap and get HC_E_SIZE for a
 * pathological mask. */
size_t hc_silhouette_bound(int width, int height, hc_sil_levels lv);

/* Encodes a 1-channel mask into dst[0..cap); *len gets the byte count.
 * c may be NULL (a temporary coder at the default level is used). */
hc_status hc_silhouette_encode(hc_sil_coder *c, const hc_image *mask,
                               hc_sil_levels lv, void *dst, size_t cap,
                               size_t *len);

/* Decodes a payload of a width x height mask. *out is either empty (data
 * NULL: allocated here, after the size and the zstd frame header passed
 * their checks) or an existing 1-channel image of that size, overwritten
 * (content undefined on failure). Every corrupt input is refused with its
 * reason in *why (may be NULL) and a message. c may be NULL. */
hc_status hc_silhouette_decode(hc_sil_coder *c, const void *src, size_t len,
                               int width, int height, hc_sil_levels lv,
                               hc_image *out, hc_codec_reject *why);

/* Decodes the payload of a parsed silhouette packet (either type). */
hc_status hc_silhouette_decode_packet(hc_sil_coder *c,
                                      const hc_packet_header *h,
                                      const void *payload, hc_image *out,
                                      hc_codec_reject *why);

#endif
