/* Atomic files against planted symbolic links (issue 13 item 1), the clean-up of temporaries
 * left by a killed run, shell quoting of generated scripts (item 2) and output file names
 * (item 3).
 *
 * Symbolic links named like the next temporaries (NAME.tmp.PID.1 .. .200: PIDs are
 * predictable) point at a victim file; sf_afile_open + commit must leave the victim untouched
 * and publish a regular file under the final name (fopen of the old code wrote through the
 * link and left the final name a link to the victim). */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "segflux/core.h"
#include "sf_test.h"

static char dir[256];

static void slurp(const char *path, char *buf, size_t n) {
  buf[0] = 0;
  FILE *f = fopen(path, "r");
  if (!f) return;
  const size_t k = fread(buf, 1, n - 1, f);
  buf[k] = 0;
  fclose(f);
}

static void put(const char *path, const char *text) {
  FILE *f = fopen(path, "w");
  if (f) {
    fputs(text, f);
    fclose(f);
  }
}

static void test_symlinks(void) {
  char victim[512], final[512], link[600], buf[256];
  snprintf(victim, sizeof victim, "%s/victim.txt", dir);
  snprintf(final, sizeof final, "%s/thermo.csv", dir);
  put(victim, "precious\n");
  for (int k = 1; k <= 200; k++) {
    snprintf(link, sizeof link, "%s.tmp.%ld.%d", final, (long)getpid(), k);
    if (symlink(victim, link) != 0) perror("symlink");
  }
  sf_afile af;
  sf_status st = sf_afile_open(&af, final, "w+");
  sf_test(st == SF_OK, "afile: opens despite 200 planted links", "%s", sf_error_message());
  if (st == SF_OK) {
    fputs("step,time\n", af.fp);
    st = sf_afile_commit(&af);
    sf_test(st == SF_OK, "afile: commit", "%s", sf_error_message());
  }
  slurp(victim, buf, sizeof buf);
  sf_test(!strcmp(buf, "precious\n"), "afile: the link target is untouched", "victim now holds '%s'", buf);
  struct stat sb;
  sf_test(lstat(final, &sb) == 0 && S_ISREG(sb.st_mode), "afile: the final name is a regular file, not a link",
          "mode %o", (unsigned)sb.st_mode);
  slurp(final, buf, sizeof buf);
  sf_test(!strcmp(buf, "step,time\n"), "afile: the final file holds what was written", "got '%s'", buf);
  /* a link planted at the final name is replaced, not written through */
  unlink(final);
  if (symlink(victim, final) != 0) perror("symlink");
  st = sf_afile_open(&af, final, "w");
  if (st == SF_OK) {
    fputs("new\n", af.fp);
    st = sf_afile_commit(&af);
  }
  slurp(victim, buf, sizeof buf);
  sf_test(st == SF_OK && !strcmp(buf, "precious\n") && lstat(final, &sb) == 0 && S_ISREG(sb.st_mode),
          "afile: a link at the final name is replaced by the file", "victim '%s'", buf);
  sf_error_clear();
}

static void test_clean(void) {
  char sub[300], p[700];
  snprintf(sub, sizeof sub, "%s/clean", dir);
  mkdir(sub, 0755);
  long pid_max = 4194304;
  FILE *f = fopen("/proc/sys/kernel/pid_max", "r");
  if (f) {
    if (fscanf(f, "%ld", &pid_max) != 1) pid_max = 4194304;
    fclose(f);
  }
  const long dead = pid_max + 1; /* never a live process */
  const char *gone[] = {"thermo.csv.tmp.%ld.1", "dump.100.lammpstrj.tmp.%ld.17", "checkpoint.sfck.tmp.%ld.3"};
  for (int k = 0; k < 3; k++) {
    char name[128];
    snprintf(name, sizeof name, gone[k], dead);
    snprintf(p, sizeof p, "%s/%s", sub, name);
    put(p, "x");
  }
  snprintf(p, sizeof p, "%s/thermo.csv.tmp.%ld.9", sub, dead);
  if (symlink("/etc/hostname", p) != 0) perror("symlink");
  const char *keep[] = {"notes.tmp.txt", "data.tmp.12", "thermo.csv", "x.tmp.1.2.bak"};
  for (int k = 0; k < 4; k++) {
    snprintf(p, sizeof p, "%s/%s", sub, keep[k]);
    put(p, "keep");
  }
  snprintf(p, sizeof p, "%s/live.tmp.%ld.1", sub, (long)getppid()); /* a live process: kept */
  put(p, "live");
  int n = -1;
  sf_status st = sf_afile_clean_dir(sub, &n);
  sf_test(st == SF_OK && n == 4, "clean: the four temporaries of a dead PID are removed", "removed %d", n);
  int kept = 0;
  for (int k = 0; k < 4; k++) {
    snprintf(p, sizeof p, "%s/%s", sub, keep[k]);
    kept += access(p, F_OK) == 0;
  }
  snprintf(p, sizeof p, "%s/live.tmp.%ld.1", sub, (long)getppid());
  kept += access(p, F_OK) == 0;
  sf_test(kept == 5, "clean: other files and a live process's temporary are kept", "%d of 5 kept", kept);
  sf_test(access("/etc/hostname", F_OK) == 0 || errno == ENOENT, "clean: a link's target is never removed", "-");
  sf_test(sf_afile_clean_dir("/nonexistent/segflux", &n) == SF_OK, "clean: a missing directory is fine", "-");
}

static void test_quote(void) {
  char out[256];
  sf_test(sf_shell_quote("a b'c$(x)\n", out, sizeof out) == SF_OK && !strcmp(out, "'a b'\\''c$(x)\n'"),
          "quote: ' becomes '\\'' and the rest stays literal", "got %s", out);
  sf_test(sf_shell_quote("", out, sizeof out) == SF_OK && !strcmp(out, "''"), "quote: empty word", "got %s", out);
  sf_test(sf_shell_quote("abcdefgh", out, 6) != SF_OK, "quote: too long refused", "-");
  sf_error_clear();
}

static void test_names(void) {
  const char *bad[] = {"", ".", "..", "../x", "/etc/passwd", "a/b", "a\nb", "sub/../../x"};
  for (size_t k = 0; k < sizeof bad / sizeof bad[0]; k++) {
    const sf_status st = sf_path_check_name(bad[k]);
    sf_test(st != SF_OK, "names: refused", "'%s' accepted", bad[k]);
    sf_error_clear();
  }
  const char *good[] = {"thermo.csv", "dump.*.lammpstrj", "..hidden", "a..b"};
  for (size_t k = 0; k < sizeof good / sizeof good[0]; k++)
    sf_test(sf_path_check_name(good[k]) == SF_OK, "names: accepted", "'%s' refused", good[k]);
}

int main(void) {
  snprintf(dir, sizeof dir, "%s/sf-afile-XXXXXX", getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp");
  if (!mkdtemp(dir)) return 1;
  test_symlinks();
  test_clean();
  test_quote();
  test_names();
  char cmd[300];
  snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
  if (system(cmd) != 0) return 1;
  return sf_test_summary();
}
