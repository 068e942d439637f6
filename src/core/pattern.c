#include "pattern.h"

#include <errno.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Skips up to max digits; -1 when there are more. */
static long skip_digits(const char *s, size_t *j, int max) {
  int k = 0;
  while (s[*j] >= '0' && s[*j] <= '9') {
    if (++k > max)
      return -1;
    (*j)++;
  }
  return k;
}

/* Checks one conversion starting at pat[i] == '%' (not "%%"); sets *end
 * past it. Only int conversions may reach snprintf with our one argument. */
static hc_status parse_conversion(const char *pat, size_t i, size_t *end) {
  size_t j = i + 1;
  int flags = 0;
  while (pat[j] && strchr("-+ 0", pat[j]) && flags++ < 4)
    j++;
  if (skip_digits(pat, &j, 2) < 0)
    return hc_fail(HC_E_INVAL, "pattern '%s': width too large", pat);
  if (pat[j] == '.') {
    size_t p0 = ++j;
    if (skip_digits(pat, &j, 2) < 0)
      return hc_fail(HC_E_INVAL, "pattern '%s': precision too large", pat);
    /* A precision of 0 ("%.d", "%.0d") writes no digit for frame 0: its
     * name could not be told apart, nor matched back. */
    if (strtol(pat + p0, NULL, 10) == 0)
      return hc_fail(HC_E_INVAL,
                     "pattern '%s': precision 0 writes nothing for frame 0",
                     pat);
  }
  if (pat[j] != 'd')
    return hc_fail(HC_E_INVAL,
                   "pattern '%s': only %%d conversions are allowed "
                   "(bad conversion at offset %zu)",
                   pat, i);
  *end = j + 1;
  return HC_OK;
}

/* Finds the one %d conversion: pat[*start, *end). */
static hc_status pattern_parse(const char *pat, size_t *start, size_t *end) {
  if (!pat || !*pat)
    return hc_fail(HC_E_INVAL, "empty file-name pattern");
  if (strlen(pat) >= HC_PATTERN_MAX)
    return hc_fail(HC_E_INVAL, "pattern too long (max %d characters)",
                   HC_PATTERN_MAX - 1);
  int count = 0;
  for (size_t i = 0; pat[i]; i++) {
    if (pat[i] != '%')
      continue;
    if (pat[i + 1] == '%') {
      i++;
      continue;
    }
    size_t e = 0;
    HC_TRY(parse_conversion(pat, i, &e));
    *start = i;
    *end = e;
    count++;
    i = e - 1;
  }
  if (count != 1)
    return hc_fail(HC_E_INVAL,
                   "pattern '%s' needs exactly one %%d conversion, found %d",
                   pat, count);
  return HC_OK;
}

hc_status hc_pattern_check(const char *pattern) {
  size_t s = 0, e = 0;
  return pattern_parse(pattern, &s, &e);
}

hc_status hc_pattern_span(const char *pattern, size_t *start, size_t *end) {
  return pattern_parse(pattern, start, end);
}

hc_status hc_pattern_format(const char *pattern, int n, char *buf,
                            size_t size) {
  HC_TRY(hc_pattern_check(pattern));
  /* The check above leaves exactly one int conversion (and "%%"), so the
   * user's pattern is a safe format for one int argument. */
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wformat-nonliteral"
  int r = snprintf(buf, size, pattern, n);
#pragma GCC diagnostic pop
  if (r < 0 || (size_t)r >= size)
    return hc_fail(HC_E_INVAL, "pattern '%s': expansion for %d too long",
                   pattern, n);
  return HC_OK;
}

/* Literal text of pat[from, to) with "%%" as '%'. */
static void unescape(const char *pat, size_t from, size_t to, char *out) {
  size_t k = 0;
  for (size_t i = from; i < to; i++) {
    out[k++] = pat[i];
    if (pat[i] == '%' && i + 1 < to && pat[i + 1] == '%')
      i++;
  }
  out[k] = 0;
}

/* The number between prefix and suffix: optional padding and sign, then
 * digits; trailing spaces (from a '-' flag) allowed. */
static int parse_middle(const char *s, size_t len, int *n) {
  char buf[128]; /* a width of up to 99 (parse_conversion) */
  if (len == 0 || len >= sizeof buf)
    return 0;
  memcpy(buf, s, len);
  buf[len] = 0;
  char *end;
  errno = 0;
  long v = strtol(buf, &end, 10);
  if (end == buf || errno || v < INT_MIN || v > INT_MAX)
    return 0;
  while (*end == ' ')
    end++;
  if (*end)
    return 0;
  *n = (int)v;
  return 1;
}

int hc_pattern_match(const char *pattern, const char *name, int *n) {
  size_t s = 0, e = 0;
  if (pattern_parse(pattern, &s, &e) != HC_OK)
    return 0;
  char pre[HC_PATTERN_MAX], suf[HC_PATTERN_MAX];
  unescape(pattern, 0, s, pre);
  unescape(pattern, e, strlen(pattern), suf);
  size_t lp = strlen(pre), ls = strlen(suf), ln = strlen(name);
  if (ln < lp + ls || strncmp(name, pre, lp) != 0 ||
      strcmp(name + ln - ls, suf) != 0)
    return 0;
  int v;
  if (!parse_middle(name + lp, ln - lp - ls, &v))
    return 0;
  /* Exact only: "in7.png" is no expansion of "in%06d.png". */
  char again[HC_PATTERN_NAME_MAX];
  if (hc_pattern_format(pattern, v, again, sizeof again) != HC_OK ||
      strcmp(again, name) != 0)
    return 0;
  *n = v;
  return 1;
}
