/* PNG writer for 8-bit images: one fixed filter (Up; None at level 0) and
 * libdeflate, or the literals-only coder of huffdeflate.h.
 * libpng tries five filters on every row and zlib's deflate is slower;
 * on noisy 1080p frames this writes about twice as fast, with files about
 * a tenth larger. Readers see an ordinary PNG (any decoder reads it). */
#ifndef HC_CORE_PNG_H
#define HC_CORE_PNG_H

#include <stddef.h>
#include <stdint.h>

#include "image.h"

/* Fastest compressing libdeflate level; 2-12 compress more, more slowly,
 * and 0 stores the rows uncompressed (no filter), about 4x faster than 1
 * and about twice the size on noisy frames. */
#define HC_PNG_LEVEL_FAST 1

/* Not a deflate level: the Up filter, then literals only, one Huffman
 * code per strip of rows (huffdeflate.h). On noisy frames it is about 4x
 * faster than level 1 and a little smaller; on flat images (masks), where
 * runs are everything, it is many times larger. */
#define HC_PNG_HUFFMAN (-1)

/* Not a deflate level either: the Up filter, then runs of repeated bytes
 * as deflate matches at distance 1 with the fixed code (hc_rle_zlib). For
 * masks: on a 1080p one about 0.3 ms against level 1's 6 ms, files a few
 * times larger (tens of KB). Rows the runs shrink less than 8 times (a
 * grey photograph: runs alone made about 1.1x its raw size) are coded
 * again at HC_PNG_LEVEL_FAST. */
#define HC_PNG_RLE (-2)

/* Encodes im (1 channel: grey; 3: RGB; 4: RGBA written as RGB, alpha
 * dropped as the other writers do) into a malloc'd *buf of *len bytes. */
hc_status hc_png_encode(const hc_image *im, int level, uint8_t **buf,
                        size_t *len);
/* Encodes and writes path; a failed or short write is an error naming the
 * file, and the partial file is removed. */
hc_status hc_png_write(const char *path, const hc_image *im, int level);

#endif
