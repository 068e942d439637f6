/* A set of strings, for tools that must not write two outputs under one
 * name (two inputs with the same base name from different folders). */
#ifndef HC_CORE_NAMESET_H
#define HC_CORE_NAMESET_H

#include <stddef.h>

typedef struct hc_nameset {
  char **slot; /* open addressing, NULL = free */
  size_t cap, n;
} hc_nameset; /* zero-initialised = empty */

/* Adds a copy of name: 0 when it was new, 1 when already there, -1 when
 * out of memory (the set is unchanged). */
int hc_nameset_add(hc_nameset *s, const char *name);
int hc_nameset_has(const hc_nameset *s, const char *name);
void hc_nameset_free(hc_nameset *s);

#endif
