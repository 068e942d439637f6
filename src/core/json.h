/* The little JSON the tools print: strings quoted and escaped. */
#ifndef HC_CORE_JSON_H
#define HC_CORE_JSON_H

#include <stdio.h>

/* Writes s as a JSON string literal: quotes, backslashes and control
 * characters escaped; other bytes (UTF-8 file names) as they are. */
void hc_json_str(FILE *to, const char *s);

#endif
