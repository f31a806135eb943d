/* Shared helpers for segflux's INI files (read with iniparser): locating a key's line for
 * error messages, which iniparser does not keep. */
#ifndef SEGFLUX_INI_H
#define SEGFLUX_INI_H

#include <iniparser.h>

#include "segflux/core.h"

/* Line of "key = ..." inside "[sec]" of the file (case-insensitive); with key NULL the line
 * of the section header; 0 when not found. */
int sf_ini_locate(const char *path, const char *sec, const char *key);
/* Record SF_ECONFIG "PATH:LINE: [sec] key: msg" (or "PATH:LINE: [sec]: msg" without a key);
 * the line is located with sf_ini_locate, falling back to the section header. */
sf_status sf_ini_error(const char *path, const char *sec, const char *key, const char *msg);

/* Check every key of section sec against the NULL-terminated schema (case-insensitive);
 * an unknown key is an SF_ECONFIG error naming the file, line, key and the accepted keys. */
sf_status sf_ini_check_keys(const dictionary *d, const char *path, const char *sec, const char *const *schema);

/* Input checks before parsing (src/io/ini_input.c). sf_ini_precheck refuses a directory ("is
 * a directory") and a NUL byte (with its line); *has_bom (may be NULL) is set when the file
 * starts with a UTF-8 byte-order mark. sf_ini_load runs the checks and iniparser_load with the
 * BOM skipped; on failure *d is NULL and the message names the file and iniparser's reason.
 * sf_ini_skip_bom returns line past a BOM when lineno is 1, for readers that scan lines. */
sf_status sf_ini_precheck(const char *path, int *has_bom);
sf_status sf_ini_load(const char *path, dictionary **d);
const char *sf_ini_skip_bom(const char *line, int lineno);
/* Make iniparser print its own messages (for readers that call iniparser_load directly) on
 * stderr with control bytes escaped; sf_ini_load puts this printer back after its call. */
void sf_ini_install_error_printer(void);

#endif
