/* segflux JSON reading (src/io/json.c): the files segflux itself writes and reads back
 * (fit.json, sl_fit.json, aggregate.json, sweep state), parsed by jansson.
 *
 * Values are looked up by path: keys joined by '.', array elements as [i], for example
 * "quadratic.A_l" or "entries[0].ratio". */
#ifndef SEGFLUX_JSON_H
#define SEGFLUX_JSON_H

#include <stdio.h>

#include "segflux/core.h"

typedef struct sf_json sf_json;

/* Parse a whole file. Syntax errors read "FILE:LINE:COLUMN: invalid JSON: ...". */
sf_status sf_json_load(const char *path, sf_json **out);
void sf_json_destroy(sf_json **j);
/* The file name given to sf_json_load. */
const char *sf_json_path(const sf_json *j);
/* 1 if path names a value (of any type), 0 otherwise. */
int sf_json_has(const sf_json *j, const char *path);
/* 1 and *v if path names a number (null reads as NaN, true/false as 1/0); 0 otherwise. */
int sf_json_number(const sf_json *j, const char *path, double *v);
/* 1 and *s (owned by j) if path names a string; 0 otherwise. */
int sf_json_string(const sf_json *j, const char *path, const char **s);
/* Number of elements if path names an array, -1 otherwise. */
long sf_json_array_size(const sf_json *j, const char *path);

/* Write v with printf's "%.*g" (prec digits), or null when it is not finite (JSON has no inf
 * or nan). Returns 1 when null was written. */
int sf_json_put_number(FILE *f, int prec, double v);

#endif
