#include "json.h"

/* Length of the well-formed UTF-8 sequence at s (1..4), or 0 when the
 * bytes there are not one (overlong forms and surrogates included). */
static int utf8_len(const unsigned char *s) {
  unsigned c = s[0];
  int n = c < 0x80                ? 1
          : c >= 0xc2 && c < 0xe0 ? 2
          : c >= 0xe0 && c < 0xf0 ? 3
          : c >= 0xf0 && c < 0xf5 ? 4
                                  : 0;
  for (int i = 1; i < n; i++)
    if ((s[i] & 0xc0) != 0x80)
      return 0;
  if ((n == 3 && c == 0xe0 && s[1] < 0xa0) ||
      (n == 3 && c == 0xed && s[1] >= 0xa0) ||
      (n == 4 && c == 0xf0 && s[1] < 0x90) ||
      (n == 4 && c == 0xf4 && s[1] >= 0x90))
    return 0;
  return n;
}

void hc_json_str(FILE *to, const char *str) {
  const unsigned char *s = (const unsigned char *)str;
  fputc('"', to);
  while (*s) {
    int n = utf8_len(s);
    if (n == 0) { /* not UTF-8: JSON cannot carry the byte itself */
      fputs("\\ufffd", to);
      s++;
    } else if (*s == '"' || *s == '\\') {
      fprintf(to, "\\%c", *s++);
    } else if (*s < 0x20) {
      fprintf(to, "\\u%04x", *s++);
    } else {
      fwrite(s, 1, (size_t)n, to);
      s += n;
    }
  }
  fputc('"', to);
}
