/* C interface to the small libcamera shim: one camera, one stream in the
 * default viewfinder (or still) configuration at a requested size, packed
 * RGB frames in FrameBufferAllocator buffers, mmap'ed once. Completed
 * requests are handed to a C callback on libcamera's thread; the C side
 * queues them and gives each back with hc_lc_requeue. */
#ifndef HC_SHIM_LIBCAMERA_H
#define HC_SHIM_LIBCAMERA_H

#ifdef __cplusplus
extern "C" {
#endif

#include <stddef.h>
#include <stdint.h>

#include "../core/status.h"

typedef struct hc_lc hc_lc;

/* Byte order in memory. libcamera's DRM-style names are the reverse:
 * formats::RGB888 is B,G,R in memory, formats::XRGB8888 B,G,R,X. */
typedef enum hc_lc_layout {
  HC_LC_BGR24,  /* formats::RGB888 */
  HC_LC_RGB24,  /* formats::BGR888 */
  HC_LC_BGRX32, /* formats::XRGB8888 */
  HC_LC_RGBX32  /* formats::XBGR8888 */
} hc_lc_layout;

typedef struct hc_lc_config {
  int width, height; /* 0: the role's default size */
  int still;         /* StillCapture role instead of Viewfinder */
  int buffers;       /* 0: the configuration's default count */
} hc_lc_config;

typedef struct hc_lc_info {
  int width, height; /* as configured (libcamera may adjust the request) */
  size_t stride;     /* bytes per row */
  hc_lc_layout layout;
  int buffers; /* requests in flight; cookies are 0 .. buffers-1 */
  char camera_id[128];
} hc_lc_info;

enum { HC_LC_FRAME_OK = 0, HC_LC_FRAME_CANCELLED, HC_LC_FRAME_ERROR };

typedef struct hc_lc_frame {
  uint64_t cookie;     /* give back with hc_lc_requeue */
  const uint8_t *data; /* the mapped frame; valid until requeued */
  size_t bytes;        /* bytes the camera wrote */
  uint64_t ts_ns;      /* sensor timestamp, CLOCK_MONOTONIC ns (0: none) */
  uint64_t sequence;   /* the camera's frame counter */
  int status;          /* HC_LC_FRAME_* */
} hc_lc_frame;

/* Called on libcamera's thread for each completed request: must not block
 * and must not call back into the shim. */
typedef void (*hc_lc_complete_fn)(void *ctx, const hc_lc_frame *f);

/* id: a libcamera camera id, or an index into the camera list ("0").
 * Acquires and configures the camera and maps its buffers. */
hc_status hc_lc_open(hc_lc **out, const char *id, const hc_lc_config *cfg,
                     hc_lc_info *info);
/* Starts the camera and queues every request. */
hc_status hc_lc_start(hc_lc *c, hc_lc_complete_fn fn, void *ctx);
/* Gives a completed request back to the camera (thread-safe). */
hc_status hc_lc_requeue(hc_lc *c, uint64_t cookie);
/* Stops the camera (no callback runs after it returns), unmaps, releases. */
void hc_lc_close(hc_lc *c);

#ifdef __cplusplus
}
#endif

#endif
