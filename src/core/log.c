#include "log.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>

static hc_log_level current = HC_LOG_INFO;
static const char *const tags[] = {"error", "warn", "info", "debug"};
static const char *program = "hullcast";

void hc_log_set_program(const char *name) {
  program = name ? name : "hullcast";
}

void hc_log_set_level(hc_log_level level) { current = level; }
hc_log_level hc_log_get_level(void) { return current; }

int hc_log_parse_level(const char *name) {
  for (int i = 0; i < 4; i++)
    if (strcmp(name, tags[i]) == 0)
      return i;
  return -1;
}

void hc_log(hc_log_level level, const char *fmt, ...) {
  if (level > current)
    return;
  va_list ap;
  va_start(ap, fmt);
  fprintf(stderr, "%s: %s: ", program, tags[level]);
  vfprintf(stderr, fmt, ap);
  fputc('\n', stderr);
  va_end(ap);
}

int hc_stdout_status(int rc) {
  if (fflush(stdout) == 0 && !ferror(stdout))
    return rc;
  hc_error("stdout: write failed: output lost");
  return rc ? rc : 1;
}
