#include "status.h"

#include <stdarg.h>
#include <stdio.h>

static _Thread_local char last_error[1024];

static const char *const names[HC_STATUS_COUNT] = {
    [HC_OK] = "ok",
    [HC_E_INVAL] = "invalid argument",
    [HC_E_NOMEM] = "out of memory",
    [HC_E_IO] = "i/o error",
    [HC_E_FORMAT] = "bad format",
    [HC_E_SIZE] = "size mismatch",
    [HC_E_NODEV] = "no OpenCL device",
    [HC_E_CL] = "OpenCL error",
    [HC_E_BUILD] = "OpenCL build failed",
    [HC_E_UNSUPPORTED] = "unsupported",
    [HC_E_EMPTY] = "nothing to do",
};

const char *hc_status_name(hc_status s) {
  if ((unsigned)s >= HC_STATUS_COUNT)
    return "unknown status";
  return names[s];
}

const char *hc_last_error(void) { return last_error; }

hc_status hc_fail(hc_status s, const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(last_error, sizeof last_error, fmt, ap);
  va_end(ap);
  return s;
}
