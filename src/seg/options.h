/* The segmentation options shared by hullcast-seg and hullcast-node (and
 * the node's `key = value` config files): one row per stage parameter, so
 * that both tools accept the same names and --help lists every default. */
#ifndef HC_SEG_OPTIONS_H
#define HC_SEG_OPTIONS_H

#include <stdio.h>

#include "config.h"

typedef struct hc_seg_option {
  const char *name; /* long option name without the dashes */
  int has_arg;      /* 0: a flag */
  const char *help;
} hc_seg_option;

/* The table (stable order); returns its length. */
int hc_seg_options(const hc_seg_option **opts);
/* Index of a name in the table, -1 when it is not a segmentation option. */
int hc_seg_option_find(const char *name);
/* Applies option i with its value (NULL for flags). HC_E_INVAL with a
 * message naming the option on a bad value. */
hc_status hc_seg_option_apply(hc_seg_config *cfg, int i, const char *value);
/* --help lines with the defaults. */
void hc_seg_options_usage(FILE *to);

#endif
