/* Input hygiene of src/core/input.c and src/io/ini_input.c (issue 13 item 15): the escaping of
 * control bytes in messages (ESC, C1 controls, invalid UTF-8 escaped; valid UTF-8 kept; a
 * recorded error is stored escaped), a directory refused as such, a NUL byte refused with its
 * line, a UTF-8 BOM accepted by sf_ini_load and skipped by the line scanners, iniparser's
 * syntax error naming the real file when a BOM-less copy was parsed. */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "segflux/ini.h"
#include "sf_test.h"

static void write_file(const char *path, const char *data, size_t n) {
  FILE *f = fopen(path, "wb");
  if (f) {
    fwrite(data, 1, n, f);
    fclose(f);
  }
}

static void escapes(void) {
  char out[256];
  sf_str_escape(out, sizeof out, "a\x1b[2Jb");
  sf_test(!strcmp(out, "a\\x1b[2Jb"), "ESC sequence escaped", "got '%s'", out);
  sf_str_escape(out, sizeof out, "tab\tnl\ncr\r del\x7f");
  sf_test(!strcmp(out, "tab\\tnl\\ncr\\r del\\x7f"), "tab, newline, CR, DEL escaped", "got '%s'", out);
  sf_str_escape(out, sizeof out, "d = 2 \xc2\xb5m, 20\xc2\xb0, \xe2\x89\xa4");
  sf_test(!strcmp(out, "d = 2 \xc2\xb5m, 20\xc2\xb0, \xe2\x89\xa4"), "valid UTF-8 kept", "got '%s'", out);
  sf_str_escape(out, sizeof out,
                "csi\xc2\x9b"
                "31m raw\x9b lone\xff overlong\xc0\xaf");
  sf_test(!strcmp(out, "csi\\xc2\\x9b31m raw\\x9b lone\\xff overlong\\xc0\\xaf"), "C1 control, invalid UTF-8 escaped",
          "got '%s'", out);
  sf_test(!sf_str_needs_escape("plain text \xc2\xb5m") && sf_str_needs_escape("a\x1b"), "sf_str_needs_escape", "%s",
          "");
  char small[5];
  const size_t n = sf_str_escape(small, sizeof small,
                                 "ab\x1b"
                                 "cdef");
  sf_test(n == 2 && !strcmp(small, "ab"), "truncation at a whole escape", "got '%s' (%zu)", small, n);
  sf_error_clear();
  SF_ERROR(SF_ECONFIG, "bad value '%s'", "\x1b]0;title\x07");
  sf_test_str(sf_error_message(), "bad value '\\x1b]0;title\\x07'", "a recorded error is stored escaped");
  sf_error_clear();
}

static void prechecks(const char *dir) {
  char p[512], q[512];
  int bom = -1;
  snprintf(p, sizeof p, "%s/adir", dir);
  mkdir(p, 0755);
  sf_error_clear();
  sf_test(sf_ini_precheck(p, &bom) == SF_EIO, "directory as configuration: SF_EIO", "%s", sf_error_message());
  sf_test_str(sf_error_message(), "adir': is a directory", "... says it is a directory");
  sf_error_clear();
  sf_test(sf_input_check(p, "checkpoint") == SF_EIO, "sf_input_check: directory refused", "%s", sf_error_message());
  sf_test_str(sf_error_message(), "cannot read checkpoint", "... naming what was read");
  sf_error_clear();
  snprintf(p, sizeof p, "%s/nul.ini", dir);
  write_file(p, "[a]\nb = 1\nc = 2\0x\n", 17);
  sf_test(sf_ini_precheck(p, &bom) == SF_ECONFIG, "NUL byte refused", "%s", sf_error_message());
  sf_test_str(sf_error_message(), "nul.ini:3: NUL byte", "... with its line");
  sf_error_clear();
  snprintf(p, sizeof p, "%s/bom.ini", dir);
  write_file(p, "\xef\xbb\xbf[sec]\nkey = 5\n", 17);
  sf_test(sf_ini_precheck(p, &bom) == SF_OK && bom == 1, "BOM detected", "%s", sf_error_message());
  dictionary *d = NULL;
  sf_test(sf_ini_load(p, &d) == SF_OK && d, "BOM file loads", "%s", sf_error_message());
  sf_test(d && iniparser_getint(d, "sec:key", 0) == 5, "BOM file: [sec] key read", "%s", "");
  if (d) iniparser_freedict(d);
  sf_test(sf_ini_locate(p, "sec", "key") == 2 && sf_ini_locate(p, "sec", NULL) == 1, "BOM file: lines located", "%d %d",
          sf_ini_locate(p, "sec", "key"), sf_ini_locate(p, "sec", NULL));
  snprintf(q, sizeof q, "%s/bomsyntax.ini", dir);
  write_file(q, "\xef\xbb\xbf[sec]\nkey = 5\nbroken\n", 24);
  sf_error_clear();
  sf_test(sf_ini_load(q, &d) == SF_ECONFIG && !d, "BOM file with a syntax error refused", "%s", sf_error_message());
  sf_test_str(sf_error_message(), "syntax error in ", "... iniparser's reason");
  sf_test(strstr(sf_error_message(), "bomsyntax.ini (3)") && !strstr(sf_error_message(), "/proc/"),
          "... naming the real file and line, not the temporary copy", "%s", sf_error_message());
  sf_error_clear();
}

int main(void) {
  char dir[] = "/tmp/segflux-hygiene-XXXXXX";
  if (!mkdtemp(dir)) return 1;
  escapes();
  prechecks(dir);
  char cmd[600];
  snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
  if (system(cmd) != 0) sf_test_note("could not remove %s", dir);
  return sf_test_summary();
}
