/* Levelled logging to stderr. */
#ifndef HC_LOG_H
#define HC_LOG_H

typedef enum {
  HC_LOG_ERROR,
  HC_LOG_WARN,
  HC_LOG_INFO,
  HC_LOG_DEBUG
} hc_log_level;

void hc_log_set_level(hc_log_level level);
/* The name that starts every line (a tool's own, e.g. "hullcast-eval";
 * "hullcast" until set). Set once, before threads start. */
void hc_log_set_program(const char *name);
hc_log_level hc_log_get_level(void);
/* Parses "error|warn|info|debug"; returns -1 on an unknown name. */
int hc_log_parse_level(const char *name);
void hc_log(hc_log_level level, const char *fmt, ...)
    __attribute__((format(printf, 2, 3)));

/* A tool's exit status once stdout is flushed: rc, or 1 (with an error
 * line) when stdout lost what was written to it (a full disk, a closed
 * pipe), so that lost output never exits 0. */
int hc_stdout_status(int rc);

#define hc_error(...) hc_log(HC_LOG_ERROR, __VA_ARGS__)
#define hc_warn(...) hc_log(HC_LOG_WARN, __VA_ARGS__)
#define hc_info(...) hc_log(HC_LOG_INFO, __VA_ARGS__)
#define hc_debug(...) hc_log(HC_LOG_DEBUG, __VA_ARGS__)

#endif
