/* Offline frame sources: image files, directories of images (sorted by
 * name) and video files, read in order as RGBA frames with a name each. */
#ifndef HC_CAPTURE_FRAMES_H
#define HC_CAPTURE_FRAMES_H

#include "../core/image.h"

typedef struct hc_frames hc_frames;

/* Expands paths: a directory contributes its .png/.jpg/.jpeg/.bmp files,
 * a video file its frames. Unknown entries fail with the path named. */
hc_status hc_frames_open(hc_frames **out, char *const *paths, int npaths);
void hc_frames_close(hc_frames *f);

/* Number of frames when known in advance (images); -1 for video. */
int hc_frames_count(const hc_frames *f);

/* Next frame into *img (allocated; release with hc_image_release) and its
 * output base name (input stem, or VIDEO-STEM_%06d for video frames).
 * *done is set at the end. A frame that cannot be read returns its error;
 * the caller may count it and go on to the next one. */
hc_status hc_frames_next(hc_frames *f, hc_image *img, char *name,
                         size_t name_len, int *done);

/* Path of the last frame returned (for messages). */
const char *hc_frames_current(const hc_frames *f);

#endif
