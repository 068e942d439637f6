/* Frames read ahead: a thread of its own decodes the next frames of an
 * hc_frames source while the caller works on the current one, so that
 * decoding (tens of ms for a 1080p PNG) and segmenting overlap. The same
 * frames, names, errors and end as hc_frames_next, in the same order. */
#ifndef HC_CAPTURE_PREFETCH_H
#define HC_CAPTURE_PREFETCH_H

#include "frames.h"

#define HC_PREFETCH_MAX 8

typedef struct hc_prefetch hc_prefetch;

/* Starts reading f ahead, at most `depth` frames (1..HC_PREFETCH_MAX). f
 * belongs to the reader until hc_prefetch_stop; the caller closes it after.
 * Without a thread (it cannot be started) frames are read on demand. */
hc_status hc_prefetch_start(hc_prefetch **out, hc_frames *f, int depth);

/* As hc_frames_next, waiting for the frame when it is not read yet; path
 * (path_len bytes) gets the frame's file, for messages. */
hc_status hc_prefetch_next(hc_prefetch *p, hc_image *img, char *name,
                           size_t name_len, char *path, size_t path_len,
                           int *done);

/* Stops the reader (frames read ahead are released) and frees p. */
void hc_prefetch_stop(hc_prefetch *p);

#endif
