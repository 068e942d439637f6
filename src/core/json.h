/* The little JSON the tools print: strings quoted and escaped. */
#ifndef HC_CORE_JSON_H
#define HC_CORE_JSON_H

#include <stdio.h>

/* Writes s as a JSON string literal: quotes, backslashes and control
 * characters escaped, UTF-8 as it is, and each byte that is not part of
 * well-formed UTF-8 (a Latin-1 file name) as U+FFFD, so that the output
 * stays valid JSON. */
void hc_json_str(FILE *to, const char *s);

#endif
