#include "fsutil.h"

#include <errno.h>
#include <string.h>
#include <sys/stat.h>

hc_status hc_make_dirs(const char *path) {
  char buf[4096];
  size_t n = strlen(path);
  if (n == 0 || n >= sizeof buf)
    return hc_fail(HC_E_INVAL, "output path too long or empty");
  memcpy(buf, path, n + 1);
  for (size_t i = 1; i <= n; i++) {
    if (buf[i] != '/' && buf[i] != 0)
      continue;
    char c = buf[i];
    buf[i] = 0;
    struct stat st;
    if (mkdir(buf, 0777) != 0 && errno != EEXIST)
      return hc_fail(HC_E_IO, "%s: cannot create: %s", buf, strerror(errno));
    if (stat(buf, &st) != 0 || !S_ISDIR(st.st_mode))
      return hc_fail(HC_E_IO, "%s: not a directory", buf);
    buf[i] = c;
  }
  return HC_OK;
}
