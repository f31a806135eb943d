/* Report writer for `segflux demo` and `segflux sweep collect`: the same content as Markdown
 * (report.md, figures linked) and as one self-contained HTML page (report.html, figures
 * embedded as data: URIs in base64, RFC 4648), both written atomically. Text given to the
 * writer is plain text: it is escaped for HTML and written as is to Markdown. */
#define _POSIX_C_SOURCE 200809L
#include "report.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void html_escape(FILE *f, const char *s) {
  for (; *s; s++) {
    if (*s == '<') fputs("&lt;", f);
    else if (*s == '>') fputs("&gt;", f);
    else if (*s == '&') fputs("&amp;", f);
    else if (*s == '"') fputs("&quot;", f);
    else fputc(*s, f);
  }
}

/* Text with `code` spans (backticks), **bold** and *italic* (a single asterisk with a closing
 * one later in the text) rendered in HTML. */
static void html_inline(FILE *f, const char *s) {
  int code = 0, bold = 0, ital = 0;
  char buf[2] = {0, 0};
  for (; *s; s++) {
    if (*s == '`') {
      fputs(code ? "</code>" : "<code>", f);
      code = !code;
    } else if (!code && s[0] == '*' && s[1] == '*') {
      fputs(bold ? "</b>" : "<b>", f);
      bold = !bold;
      s++;
    } else if (!code && s[0] == '*' && (ital || strchr(s + 1, '*'))) {
      fputs(ital ? "</i>" : "<i>", f);
      ital = !ital;
    } else {
      buf[0] = *s;
      html_escape(f, buf);
    }
  }
  if (code) fputs("</code>", f);
  if (bold) fputs("</b>", f);
  if (ital) fputs("</i>", f);
}

sf_status sf_report_open(sf_report *r, const char *dir, const char *title) {
  memset(r, 0, sizeof *r);
  snprintf(r->dir, sizeof r->dir, "%s", dir);
  char path[sizeof r->dir + 32];
  snprintf(path, sizeof path, "%s/report.md", dir);
  SF_CHECK(sf_afile_open(&r->md, path, "w"));
  snprintf(path, sizeof path, "%s/report.html", dir);
  if (sf_afile_open(&r->html, path, "w") != SF_OK) {
    sf_afile_abort(&r->md);
    return SF_ERROR(SF_EIO, "cannot write %s", path);
  }
  fprintf(r->md.fp, "# %s\n\n", title);
  FILE *h = r->html.fp;
  fputs("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
        "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\"><title>",
        h);
  html_escape(h, title);
  fputs("</title>\n<style>body{font-family:sans-serif;max-width:70em;margin:2em auto;padding:0 1em;line-height:1.45}"
        "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:.25em .6em;text-align:right}"
        "th{background:#eee}td:first-child,th:first-child{text-align:left}img{max-width:100%;box-sizing:border-box;border:1px solid #ddd}"
        "figure{margin:1.5em 0}figcaption{font-size:.9em;color:#444}code{background:#f4f4f4;padding:0 .2em}"
        /* on a phone, wide tables and figures scroll sideways instead of shrinking to unreadable text */
        ".tw{overflow-x:auto}.fw{overflow-x:auto}"
        "@media (max-width:700px){body{margin:1em auto}.fw.wide img{max-width:none;width:200%}"
        "td,th{padding:.2em .35em}}"
        "</style></head><body>\n<h1>",
        h);
  html_escape(h, title);
  fputs("</h1>\n", h);
  return SF_OK;
}

void sf_report_h2(sf_report *r, const char *title) {
  fprintf(r->md.fp, "## %s\n\n", title);
  fputs("<h2>", r->html.fp);
  html_escape(r->html.fp, title);
  fputs("</h2>\n", r->html.fp);
}

void sf_report_p(sf_report *r, const char *fmt, ...) {
  char buf[8192];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(buf, sizeof buf, fmt, ap);
  va_end(ap);
  fprintf(r->md.fp, "%s\n\n", buf);
  fputs("<p>", r->html.fp);
  html_inline(r->html.fp, buf);
  fputs("</p>\n", r->html.fp);
}

void sf_report_table_begin(sf_report *r, int ncol, const char *const *head) {
  r->ncol = ncol;
  FILE *m = r->md.fp, *h = r->html.fp;
  fputs("|", m);
  fputs("<div class=\"tw\"><table><tr>", h);
  for (int k = 0; k < ncol; k++) {
    fprintf(m, " %s |", head[k]);
    fputs("<th>", h);
    html_inline(h, head[k]);
    fputs("</th>", h);
  }
  fputs("\n|", m);
  for (int k = 0; k < ncol; k++) fputs("---|", m);
  fputs("\n", m);
  fputs("</tr>\n", h);
}

void sf_report_row(sf_report *r, const char *const *cells) {
  FILE *m = r->md.fp, *h = r->html.fp;
  fputs("|", m);
  fputs("<tr>", h);
  for (int k = 0; k < r->ncol; k++) {
    fprintf(m, " %s |", cells[k]);
    fputs("<td>", h);
    html_inline(h, cells[k]);
    fputs("</td>", h);
  }
  fputs("\n", m);
  fputs("</tr>\n", h);
}

void sf_report_table_end(sf_report *r) {
  fputs("\n", r->md.fp);
  fputs("</table></div>\n", r->html.fp);
}

static void base64(FILE *f, const unsigned char *p, size_t n) {
  static const char T[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  for (size_t i = 0; i < n; i += 3) {
    const unsigned v = (unsigned)p[i] << 16 | (i + 1 < n ? (unsigned)p[i + 1] << 8 : 0) | (i + 2 < n ? p[i + 2] : 0);
    fputc(T[v >> 18 & 63], f);
    fputc(T[v >> 12 & 63], f);
    fputc(i + 1 < n ? T[v >> 6 & 63] : '=', f);
    fputc(i + 2 < n ? T[v & 63] : '=', f);
  }
}

int sf_report_figure(sf_report *r, const char *relpath, const char *caption) {
  char path[sizeof r->dir + 1024];
  snprintf(path, sizeof path, "%s/%s", r->dir, relpath);
  FILE *in = fopen(path, "rb");
  unsigned char *buf = NULL;
  long n = -1;
  if (in && fseek(in, 0, SEEK_END) == 0 && (n = ftell(in)) > 0 && fseek(in, 0, SEEK_SET) == 0) {
    buf = malloc((size_t)n);
    if (buf && fread(buf, 1, (size_t)n, in) != (size_t)n) {
      free(buf);
      buf = NULL;
    }
  }
  if (in) fclose(in);
  if (!buf) {
    sf_report_p(r, "(figure `%s` is missing: gnuplot did not run or failed; its script is next to it)", relpath);
    return 0;
  }
  fprintf(r->md.fp, "![%s](%s)\n\n*%s*\n\n", caption, relpath, caption);
  FILE *h = r->html.fp;
  /* PNG width from IHDR (bytes 16-19): figures wider than 1200 px scroll on a phone */
  const unsigned long w = n > 24 ? (unsigned long)buf[16] << 24 | (unsigned long)buf[17] << 16 |
                                       (unsigned long)buf[18] << 8 | (unsigned long)buf[19]
                                 : 0;
  fprintf(h, "<figure><div class=\"fw%s\"><img alt=\"", w > 1200 ? " wide" : "");
  html_escape(h, caption);
  fputs("\" src=\"data:image/png;base64,", h);
  base64(h, buf, (size_t)n);
  fputs("\"></div><figcaption>", h);
  html_inline(h, caption);
  fputs("</figcaption></figure>\n", h);
  free(buf);
  return 1;
}

sf_status sf_report_close(sf_report *r) {
  fputs("</body></html>\n", r->html.fp);
  sf_status st = sf_afile_commit(&r->md);
  if (st != SF_OK) {
    sf_afile_abort(&r->html);
    return st;
  }
  return sf_afile_commit(&r->html);
}

void sf_report_abort(sf_report *r) {
  if (r->md.fp) sf_afile_abort(&r->md);
  if (r->html.fp) sf_afile_abort(&r->html);
}
