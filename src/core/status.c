#include "status.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>

static _Thread_local char last_error[HC_NOTE_LEN]; /* notes copy it whole */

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
    [HC_E_NOMATCH] = "no OpenCL device matches",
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

hc_status hc_note_keep(hc_error_note *n, hc_status s) {
  if (s != HC_OK && n->code == HC_OK) {
    size_t len = strnlen(last_error, sizeof n->msg - 1);
    memcpy(n->msg, last_error, len);
    n->msg[len] = 0;
    n->code = s;
  }
  return s;
}

hc_status hc_note_raise(const hc_error_note *n) {
  return n->code == HC_OK ? HC_OK : hc_fail(n->code, "%s", n->msg);
}
