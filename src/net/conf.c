#include "conf.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>

static int is_blank(char c) { return c == ' ' || c == '\t'; }

static char *trim(char *s) {
  while (is_blank(*s))
    s++;
  char *e = s + strlen(s);
  while (e > s && (is_blank(e[-1]) || e[-1] == '\n' || e[-1] == '\r'))
    *--e = '\0';
  return s;
}

/* Cuts s at a comment: '#' at its start or after a space or tab, so that
 * a '#' inside a value ("rep#1.json") is kept. 1 when cut. */
static int cut_comment(char *s, int after_blank) {
  for (char *p = s; *p; p++)
    if (*p == '#' && (p == s ? after_blank : is_blank(p[-1]))) {
      *p = '\0';
      return 1;
    }
  return 0;
}

/* The value after '=': quoted ("..." or '...', the quotes removed, '#'
 * inside kept) or plain (up to a comment). NULL with *why on an
 * unterminated quote or text after the closing one. */
static char *conf_value(char *v, const char **why) {
  int spaced = is_blank(*v); /* "key=#x" is the value "#x" */
  v = trim(v);
  if (*v != '"' && *v != '\'') {
    cut_comment(v, spaced);
    return trim(v);
  }
  char *close = strchr(v + 1, *v);
  if (!close) {
    *why = "unterminated quote";
    return NULL;
  }
  *close = '\0';
  char *rest = close + 1;
  rest += strspn(rest, " \t\r\n");
  if (*rest && !(*rest == '#' && rest > close + 1)) {
    *why = "text after the closing quote";
    return NULL;
  }
  return v + 1;
}

/* Splits one line into key and value (NULL: a bare key); *key "" for a
 * line without a setting. HC_E_FORMAT names the line. */
static hc_status conf_line(const char *path, int no, char *line, char **key,
                           char **value) {
  *key = line + strlen(line);
  *value = NULL;
  char *eq = strchr(line, '=');
  if (eq)
    *eq = '\0';
  if (cut_comment(line, 1)) /* in the name part: the rest is comment */
    eq = NULL;
  if (eq) {
    const char *why = NULL;
    if (!(*value = conf_value(eq + 1, &why)))
      return hc_fail(HC_E_FORMAT, "%s:%d: %s", path, no, why);
  }
  *key = trim(line);
  if (!**key && *value)
    return hc_fail(HC_E_FORMAT, "%s:%d: setting without a name", path, no);
  return HC_OK;
}

static hc_status conf_open(const char *path, FILE **out) {
  FILE *f = fopen(path, "r");
  if (!f)
    return hc_fail(HC_E_IO, "%s: %s", path, strerror(errno));
  struct stat st;
  if (fstat(fileno(f), &st) == 0 && S_ISDIR(st.st_mode)) {
    fclose(f);
    return hc_fail(HC_E_IO, "%s: is a directory, not a config file", path);
  }
  *out = f;
  return HC_OK;
}

hc_status hc_conf_read(const char *path, hc_conf_setting cb, void *user) {
  FILE *f = NULL;
  HC_TRY(conf_open(path, &f));
  char line[4096];
  hc_status s = HC_OK;
  for (int no = 1; s == HC_OK && fgets(line, sizeof line, f); no++) {
    if (!strchr(line, '\n') && !feof(f)) {
      s = hc_fail(HC_E_FORMAT, "%s:%d: line too long", path, no);
      break;
    }
    char *key = NULL, *value = NULL;
    s = conf_line(path, no, line, &key, &value);
    if (s != HC_OK || !*key) /* an error ends the loop; else no setting */
      continue;
    s = cb(user, key, value);
    if (s != HC_OK) {
      char msg[1024];
      snprintf(msg, sizeof msg, "%s", hc_last_error());
      s = hc_fail(s, "%s:%d: %s", path, no, msg);
    }
  }
  if (s == HC_OK && ferror(f))
    s = hc_fail(HC_E_IO, "%s: read error: %s", path, strerror(errno));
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
