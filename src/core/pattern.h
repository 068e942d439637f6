/* File-name patterns: printf-style with exactly one %d conversion (flags
 * from "-+ 0", width and precision up to 2 digits each; "%%" is a literal
 * percent sign), e.g. "in%06d.png" or "masks/cam_%d.png". The pattern is
 * checked before it is ever used as a format, so user text never reaches
 * printf unchecked. */
#ifndef HC_CORE_PATTERN_H
#define HC_CORE_PATTERN_H

#include <stddef.h>

#include "status.h"

#define HC_PATTERN_MAX 256
/* Room for any expansion: a pattern of fewer than HC_PATTERN_MAX
 * characters whose conversion (2 characters at least) writes at most 100
 * (a width or precision of 99, and a sign), and the NUL. */
#define HC_PATTERN_NAME_MAX (HC_PATTERN_MAX + 128)

hc_status hc_pattern_check(const char *pattern);
/* Where the one conversion lies: pattern[*start, *end), e.g. [2, 6) for
 * "in%06d.png". */
hc_status hc_pattern_span(const char *pattern, size_t *start, size_t *end);
/* Expands a pattern for n; HC_E_INVAL if it is bad or does not fit. */
hc_status hc_pattern_format(const char *pattern, int n, char *buf, size_t size);
/* True when name is exactly the expansion of pattern for some n (stored). */
int hc_pattern_match(const char *pattern, const char *name, int *n);

#endif
