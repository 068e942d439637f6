/* hc_source_open: dispatches a source spec on its prefix. */
#include "source.h"

#include <stdio.h>
#include <string.h>

hc_status hc_source_open(hc_source **out, const char *spec,
                         const hc_source_options *opt) {
  *out = NULL;
  const char *colon = strchr(spec, ':');
  if (!colon || !colon[1])
    return hc_fail(HC_E_INVAL,
                   "source '%s': expected v4l2:/dev/videoX, libcamera:ID, "
                   "files:DIR, video:FILE or synth:DIR",
                   spec);
  size_t n = (size_t)(colon - spec);
  const char *arg = colon + 1;
  hc_status s;
  if (n == 4 && !strncmp(spec, "v4l2", 4))
    s = hc_source_open_v4l2(out, arg, opt);
  else if (n == 9 && !strncmp(spec, "libcamera", 9))
    s = hc_source_open_libcamera(out, arg, opt);
  else if ((n == 5 && !strncmp(spec, "files", 5)) ||
           (n == 5 && !strncmp(spec, "video", 5)) ||
           (n == 5 && !strncmp(spec, "synth", 5))) {
    char kind[8];
    memcpy(kind, spec, n);
    kind[n] = '\0';
    s = hc_source_open_replay(out, kind, arg, opt);
  } else
    return hc_fail(HC_E_INVAL, "source '%s': unknown kind '%.*s'", spec, (int)n,
                   spec);
  if (s == HC_OK && *out)
    snprintf((*out)->spec, sizeof((*out)->spec), "%s", spec);
  return s;
}
