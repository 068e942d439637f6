/* Frame sources of a capture node, behind one interface: V4L2, libcamera,
 * replay of files / video / a hullcast-synth take. Each kind lives in its
 * own file and fills an hc_source with its ops; hc_source_open dispatches
 * on the spec's prefix. */
#ifndef HC_CAPTURE_SOURCE_H
#define HC_CAPTURE_SOURCE_H

#include <signal.h>
#include <stdint.h>

#include "../core/image.h"

typedef struct hc_source_options {
  int camera;        /* camera index (synth:DIR reads DIR/cam%02d) */
  double fps;        /* replay pacing in frames/s; 0: as fast as possible */
  int loop;          /* replay: start again at the end */
  int width, height; /* live sources: requested size; 0: the default */
  int masks;         /* replay: frames are masks (1 channel), --passthrough */
  /* Replay: a paced wait ends early when *stop is set (may be NULL). */
  volatile sig_atomic_t *stop;
} hc_source_options;

typedef struct hc_source hc_source;

typedef struct hc_source_ops {
  /* Next frame (RGBA, or 1 channel with opt.masks) into *img, allocated by
   * the call or reused when already the right shape; capture time in ns
   * (CLOCK_REALTIME). *eof at the end of a replay. */
  hc_status (*next)(hc_source *s, hc_image *img, uint64_t *ts_ns, int *eof);
  /* The take's empty-studio plate when the source has one (synth:); NULL
   * or *have = 0 otherwise. */
  hc_status (*plate)(hc_source *s, hc_image *plate, int *have);
  void (*close)(hc_source *s);
} hc_source_ops;

struct hc_source {
  const hc_source_ops *ops;
  void *impl;
  char spec[256];
};

/* spec: v4l2:/dev/videoX | libcamera:ID | files:DIR | video:FILE | synth:DIR */
hc_status hc_source_open(hc_source **out, const char *spec,
                         const hc_source_options *opt);
/* Checks a spec's form (a known kind and an argument) without opening
 * anything, for option checks before a run. */
hc_status hc_source_check_spec(const char *spec);

/* The kinds (hc_source_open calls these). */
hc_status hc_source_open_replay(hc_source **out, const char *kind,
                                const char *arg, const hc_source_options *opt);
hc_status hc_source_open_v4l2(hc_source **out, const char *device,
                              const hc_source_options *opt);
hc_status hc_source_open_libcamera(hc_source **out, const char *id,
                                   const hc_source_options *opt);

static inline hc_status hc_source_next(hc_source *s, hc_image *img,
                                       uint64_t *ts_ns, int *eof) {
  return s->ops->next(s, img, ts_ns, eof);
}
static inline hc_status hc_source_plate(hc_source *s, hc_image *plate,
                                        int *have) {
  *have = 0;
  return s->ops->plate ? s->ops->plate(s, plate, have) : HC_OK;
}
static inline void hc_source_close(hc_source *s) {
  if (s)
    s->ops->close(s);
}

#endif
