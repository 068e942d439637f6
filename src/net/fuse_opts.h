/* hullcast-fuse's options (network and replay modes): one setter by long
 * option name for the command line and for `--config FILE` (`key = value`
 * lines with the same names, conf.h), so both accept the same settings.
 * The offline mode (--masks) has its own parser (src/fuse/offline.c). */
#ifndef HC_NET_FUSE_OPTS_H
#define HC_NET_FUSE_OPTS_H

#include <stdio.h>

#include "../hull/hull.h"
#include "fuse.h"

typedef struct hc_fuse_options {
  hc_fuse_config fuse;
  const char *control;   /* --control: PUB endpoint for the nodes */
  const char *rig, *out; /* --rig --out: a hull per handed-off frame */
  int obj, carve;
  const char *preview; /* --preview FILE.png: the last mesh, rendered */
  hc_hull_opts hull;
  char **owned; /* strings read from config files */
  int nowned;
} hc_fuse_options;

void hc_fuse_options_defaults(hc_fuse_options *o);
/* Frees the strings config files left in o. */
void hc_fuse_options_release(hc_fuse_options *o);

/* Sets an option by its long name; value NULL for a flag (in a config
 * file a flag may also be `name = yes|no`). Strings are kept by pointer.
 * HC_E_UNSUPPORTED for an unknown name, HC_E_INVAL for a bad value. */
hc_status hc_fuse_option(hc_fuse_options *o, const char *name,
                         const char *value);
/* 1 when the named option takes a value, 0 for flags, -1 unknown. */
int hc_fuse_option_has_arg(const char *name);
/* The option names (NULL-terminated), for getopt tables. */
const char *const *hc_fuse_option_names(void);
/* Reads a config file through hc_fuse_option; errors name FILE:LINE. */
hc_status hc_fuse_read_config(hc_fuse_options *o, const char *path);
/* hc_grid_setup's limits (src/hull/grid.c): a grid of at most this many
 * nodes, (nx + 3)(ny + 3)(nz + 3) for nx..nz cells, and this many cells
 * on an axis. A cube-like box fits --grid 1256 at most. */
#define HC_FUSE_GRID_MAX_NODES 2e9
#define HC_FUSE_GRID_MAX_AXIS 8192
/* With a --bbox, that --grid or --voxel gives a grid within those limits;
 * else HC_E_INVAL naming the largest --grid and smallest --voxel that
 * fit. Without a box, HC_OK (the box comes from the masks). */
hc_status hc_fuse_check_grid(const hc_hull_opts *o);
/* Checks the combination (after the file and the command line). */
hc_status hc_fuse_options_check(const hc_fuse_options *o);
/* Checks at start-up that the outputs can be written: --out and
 * --dump-masks are folders or can be created, --report (but "-") and
 * --preview are not folders and can be created or overwritten. Creates
 * nothing. HC_E_INVAL or HC_E_IO naming the option and the path. */
hc_status hc_fuse_check_paths(const hc_fuse_options *o);
void hc_fuse_usage(FILE *to);

#endif
