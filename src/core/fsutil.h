/* Folders for the tools' outputs. */
#ifndef HC_CORE_FSUTIL_H
#define HC_CORE_FSUTIL_H

#include "status.h"

/* mkdir -p: path and its missing parents; HC_E_IO naming the first part
 * that cannot be made or is not a folder. */
hc_status hc_make_dirs(const char *path);

#endif
