/* Status codes with messages: library code returns these, never exits. */
#ifndef HC_STATUS_H
#define HC_STATUS_H

typedef enum hc_status {
  HC_OK = 0,
  HC_E_INVAL,       /* bad argument or absurd parameter */
  HC_E_NOMEM,       /* allocation failed */
  HC_E_IO,          /* file could not be read or written */
  HC_E_FORMAT,      /* unknown or corrupt format */
  HC_E_SIZE,        /* image sizes do not match */
  HC_E_NODEV,       /* no OpenCL platform or device */
  HC_E_CL,          /* OpenCL call failed */
  HC_E_BUILD,       /* OpenCL program build failed */
  HC_E_UNSUPPORTED, /* valid request this build cannot do */
  HC_E_EMPTY,       /* nothing to work on (no frames, empty directory) */
  HC_E_NOMATCH,     /* an OpenCL platform/device selector matches none */
  HC_STATUS_COUNT
} hc_status;

/* Short fixed name of a code ("invalid argument"). */
const char *hc_status_name(hc_status s);

/* Per-thread detail message of the last failure. */
const char *hc_last_error(void);

/* Record a detail message and return the code, so that callers write
 * `return hc_fail(HC_E_IO, "cannot read %s", path);` */
hc_status hc_fail(hc_status s, const char *fmt, ...)
    __attribute__((format(printf, 2, 3)));

/* A failure carried from a worker thread to the thread that joins it:
 * messages are per thread, so a worker's would be lost otherwise. */
#define HC_NOTE_LEN 1024 /* as long as a thread's own message */

typedef struct hc_error_note {
  hc_status code; /* HC_OK: nothing noted */
  char msg[HC_NOTE_LEN];
} hc_error_note;

/* Notes s with this thread's last message, unless s is HC_OK or n holds
 * an earlier failure (the first one says what went wrong); returns s. */
hc_status hc_note_keep(hc_error_note *n, hc_status s);

/* Raises n's failure on this thread (code, and hc_last_error() its
 * message); HC_OK when nothing is noted. */
hc_status hc_note_raise(const hc_error_note *n);

#define HC_TRY(expr)                                                           \
  do {                                                                         \
    hc_status hc_try_s_ = (expr);                                              \
    if (hc_try_s_ != HC_OK)                                                    \
      return hc_try_s_;                                                        \
  } while (0)

#endif
