/* hc_source_open: dispatches a source spec on its prefix. */
#include "source.h"

#include <stdio.h>
#include <string.h>

static int kind_is(const char *spec, size_t n, const char *kind) {
  return n == strlen(kind) && !strncmp(spec, kind, n);
}

hc_status hc_source_check_spec(const char *spec) {
  const char *colon = spec ? strchr(spec, ':') : NULL;
  if (!colon || !colon[1])
    return hc_fail(HC_E_INVAL,
                   "source '%s': expected v4l2:/dev/videoX, libcamera:ID, "
                   "files:DIR, video:FILE or synth:DIR",
                   spec ? spec : "");
  size_t n = (size_t)(colon - spec);
  static const char *const kinds[] = {"v4l2", "libcamera", "files", "video",
                                      "synth"};
  for (size_t i = 0; i < sizeof kinds / sizeof kinds[0]; i++)
    if (kind_is(spec, n, kinds[i]))
      return HC_OK;
  return hc_fail(HC_E_INVAL, "source '%s': unknown kind '%.*s'", spec, (int)n,
                 spec);
}

hc_status hc_source_open(hc_source **out, const char *spec,
                         const hc_source_options *opt) {
  *out = NULL;
  HC_TRY(hc_source_check_spec(spec));
  const char *colon = strchr(spec, ':');
  size_t n = (size_t)(colon - spec);
  const char *arg = colon + 1;
  hc_status s;
  if (kind_is(spec, n, "v4l2"))
    s = hc_source_open_v4l2(out, arg, opt);
  else if (kind_is(spec, n, "libcamera"))
    s = hc_source_open_libcamera(out, arg, opt);
  else { /* files, video, synth: the check left only these */
    char kind[8];
    memcpy(kind, spec, n);
    kind[n] = '\0';
    s = hc_source_open_replay(out, kind, arg, opt);
  }
  if (s == HC_OK && *out)
    snprintf((*out)->spec, sizeof((*out)->spec), "%s", spec);
  return s;
}
