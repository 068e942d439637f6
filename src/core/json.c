#include "json.h"

void hc_json_str(FILE *to, const char *s) {
  fputc('"', to);
  for (; *s; s++) {
    unsigned char ch = (unsigned char)*s;
    if (ch == '"' || ch == '\\')
      fprintf(to, "\\%c", ch);
    else if (ch < 0x20)
      fprintf(to, "\\u%04x", ch);
    else
      fputc(ch, to);
  }
  fputc('"', to);
}
