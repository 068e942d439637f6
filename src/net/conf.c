#include "conf.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>

static char *trim(char *s) {
  while (*s == ' ' || *s == '\t')
    s++;
  char *e = s + strlen(s);
  while (e > s &&
         (e[-1] == ' ' || e[-1] == '\t' || e[-1] == '\n' || e[-1] == '\r'))
    *--e = '\0';
  return s;
}

hc_status hc_conf_read(const char *path, hc_conf_setting cb, void *user) {
  FILE *f = fopen(path, "r");
  if (!f)
    return hc_fail(HC_E_IO, "%s: %s", path, strerror(errno));
  char line[4096];
  hc_status s = HC_OK;
  for (int no = 1; s == HC_OK && fgets(line, sizeof line, f); no++) {
    if (!strchr(line, '\n') && !feof(f)) {
      s = hc_fail(HC_E_FORMAT, "%s:%d: line too long", path, no);
      break;
    }
    char *hash = strchr(line, '#');
    if (hash)
      *hash = '\0';
    char *eq = strchr(line, '='), *value = NULL;
    if (eq) {
      *eq = '\0';
      value = trim(eq + 1);
    }
    char *key = trim(line);
    if (!*key && !value)
      continue;
    if (!*key) {
      s = hc_fail(HC_E_FORMAT, "%s:%d: setting without a name", path, no);
      break;
    }
    s = cb(user, key, value);
    if (s != HC_OK) {
      char msg[1024];
      snprintf(msg, sizeof msg, "%s", hc_last_error());
      s = hc_fail(s, "%s:%d: %s", path, no, msg);
    }
  }
  fclose(f);
  return s;
}

int hc_conf_bool(const char *v) {
  if (!v || !strcmp(v, "1") || !strcmp(v, "yes") || !strcmp(v, "true") ||
      !strcmp(v, "on"))
    return 1;
  if (!strcmp(v, "0") || !strcmp(v, "no") || !strcmp(v, "false") ||
      !strcmp(v, "off"))
    return 0;
  return -1;
}
