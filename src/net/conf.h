/* Config files of the daemons: `key = value` lines with the names of the
 * long options (a flag is `key` alone, or `key = yes|no|true|false|1|0`),
 * blank lines ignored. A comment starts with `#` at the start of a line or
 * after a space or tab (`rep#1.json` is a value, `30 # fps` is 30). A
 * value in matching double or single quotes is taken without them, `#`
 * and spaces inside included; an unterminated quote, or text after the
 * closing one, is refused. A directory or unreadable file is refused. */
#ifndef HC_NET_CONF_H
#define HC_NET_CONF_H

#include "../core/status.h"

/* Called per setting; value is NULL for a bare key. A non-HC_OK result
 * stops the read (the message is prefixed with FILE:LINE). */
typedef hc_status (*hc_conf_setting)(void *user, const char *key,
                                     const char *value);

hc_status hc_conf_read(const char *path, hc_conf_setting cb, void *user);

/* For flag values: 1 (yes/true/on/1/NULL), 0 (no/false/off/0), -1 else. */
int hc_conf_bool(const char *value);

#endif
