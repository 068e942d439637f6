#include "nameset.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

static size_t name_hash(const char *s) { /* FNV-1a */
  uint64_t h = 0xcbf29ce484222325ull;
  for (; *s; s++)
    h = (h ^ (unsigned char)*s) * 0x100000001b3ull;
  return (size_t)h;
}

/* The slot holding name, or the free slot where it would go (cap > n). */
static size_t find(char *const *slot, size_t cap, const char *name) {
  size_t i = name_hash(name) & (cap - 1);
  while (slot[i] && strcmp(slot[i], name) != 0)
    i = (i + 1) & (cap - 1);
  return i;
}

static int grow(hc_nameset *s) {
  size_t cap = s->cap ? 2 * s->cap : 64;
  char **slot = calloc(cap, sizeof *slot);
  if (!slot)
    return -1;
  for (size_t i = 0; i < s->cap; i++)
    if (s->slot[i])
      slot[find(slot, cap, s->slot[i])] = s->slot[i];
  free(s->slot);
  s->slot = slot;
  s->cap = cap;
  return 0;
}

int hc_nameset_has(const hc_nameset *s, const char *name) {
  return s->cap && s->slot[find(s->slot, s->cap, name)] != NULL;
}

int hc_nameset_add(hc_nameset *s, const char *name) {
  if (hc_nameset_has(s, name))
    return 1;
  if (2 * (s->n + 1) > s->cap && grow(s) != 0) /* load at most 1/2 */
    return -1;
  char *copy = strdup(name);
  if (!copy)
    return -1;
  s->slot[find(s->slot, s->cap, name)] = copy;
  s->n++;
  return 0;
}

void hc_nameset_free(hc_nameset *s) {
  for (size_t i = 0; i < s->cap; i++)
    free(s->slot[i]);
  free(s->slot);
  *s = (hc_nameset){0};
}
