/* tests/test_report.c: `hiersah report DIR` (analysis/report.h) over a
 * folder holding a generic sweep, a pareto run, check records and a
 * Figure 5 sweep: the page is written, self-contained (no http(s)
 * reference, no external source) and holds the expected tables and plots;
 * bad folders and malformed records exit 2 and write nothing. */
#include "runcli.h"

#include "check.h"

static int count(const char *s, const char *what) {
    int n = 0;
    for (const char *p = s; (p = strstr(p, what)); p += strlen(what)) n++;
    return n;
}

static void page(void) {
    const char *d = rc_tmpdir("report");
    char cmd[2048], f[300];
    snprintf(cmd, sizeof cmd,
             "cd %s && $H sweep --family courtyard --n 5k..40k:5 --builders sort,hier --res 16x12 "
             "--quiet -o grid.jsonl && "
             "$H pareto courtyard --n 10k --builders sort,hier --a 10,50 --samples 32 --res 16x12 "
             "--quiet --out . > /dev/null && "
             "$H check quality --family courtyard --n 10k --Q 0.85 --json > check.jsonl; "
             "$H check assumptions --family courtyard --n 10k --json >> check.jsonl; "
             "printf '{\"other\":1}\\n' > misc.jsonl",
             d);
    rc_sh(cmd); /* the checks exit 1 or 3 by design: look at the files */
    snprintf(f, sizeof f, "%s/grid.jsonl", d);
    char *g = rc_slurp(f);
    CHECK_MSG(g && rc_lines(g) == 10, "%s", rc_err);
    free(g);
    snprintf(cmd, sizeof cmd, "$H report %s", d);
    CHECK_MSG(rc_sh(cmd) == 0, "%s", rc_err);
    CHECK_MSG(strstr(rc_out, "10 sweep in 2 series") && strstr(rc_out, "1 other"), "%s", rc_out);
    snprintf(f, sizeof f, "%s/report.html", d);
    char *h = rc_slurp(f);
    CHECK(h);
    CHECK_MSG(!strstr(h, "http://") && !strstr(h, "https://"), "network reference in %s", f);
    CHECK(!strstr(h, "src=\"") || count(h, "src=\"") == count(h, "src=\"data:"));
    CHECK(!strstr(h, "<link") && !strstr(h, "<script"));
    CHECK(!strncmp(h, "<!DOCTYPE html>", 15) && strstr(h, "</html>"));
    CHECK(strstr(h, "<h2>Sweeps</h2>") && strstr(h, "<h2>Speed against error (pareto)</h2>") &&
          strstr(h, "<h2>Checks</h2>") && strstr(h, "<h2>Records of no known kind</h2>"));
    CHECK(strstr(h, "<th>n</th><th>work</th><th>work/n</th>"));
    CHECK(strstr(h, "<th>configuration</th><th>build time (s)</th>"));
    CHECK(strstr(h, "<th>claim</th><th>input</th><th>verdict</th>"));
    CHECK_EQ_U(count(h, "fit work = "), 2);
    CHECK_EQ_U(count(h, "complexity class of work"), 2);
    CHECK(strstr(h, "residuals of the linear fits") && strstr(h, "Pareto front") &&
          strstr(h, "q&#39;") == NULL && strstr(h, "against Q"));
    /* per series: work, time, residuals; pareto: 2; q' against Q: 1 */
    CHECK_EQ_U(count(h, "<svg "), 2 * 3 + 2 + 1);
    CHECK_EQ_U(count(h, "<svg "), count(h, "</svg>"));
    free(h);
    snprintf(f, sizeof f, "%s/report.md", d);
    char *m = rc_slurp(f);
    CHECK(m && strstr(m, "| n | work | work/n |") && strstr(m, "| configuration |") &&
          strstr(m, "| claim |") && strstr(m, "fit work = "));
    free(m);
    /* a second report reads the same records (its own outputs are not .jsonl) */
    snprintf(cmd, sizeof cmd, "$H report %s --json -o %s/r2.html --md %s/r2.md", d, d, d);
    CHECK_MSG(rc_sh(cmd) == 0 && strstr(rc_out, "\"sweep\":10") && strstr(rc_out, "\"plots\":9"),
              "%s %s", rc_out, rc_err);
    rc_rmdir(d);
}

static void bad_input(void) {
    const char *d = rc_tmpdir("repbad");
    char cmd[1024], f[300];
    snprintf(cmd, sizeof cmd, "$H report %s", d);
    CHECK_MSG(rc_sh(cmd) == 2 && strstr(rc_err, "no .jsonl record file"), "%s", rc_err);
    snprintf(cmd, sizeof cmd, "cd %s && printf '{\"a\":1}\\n{\"a\":\\n' > x.jsonl && $H report .",
             d);
    CHECK_MSG(rc_sh(cmd) == 2 && strstr(rc_err, "x.jsonl:2:"), "%s", rc_err);
    snprintf(f, sizeof f, "%s/report.html", d);
    CHECK(!rc_exists(f));
    CHECK_MSG(rc_sh("$H report /nonexistent-folder") == 2 &&
                  strstr(rc_err, "/nonexistent-folder: cannot read"),
              "%s", rc_err);
    CHECK(rc_sh("$H report") == 2 && strstr(rc_err, "no folder"));
    rc_rmdir(d);
}

HS_TEST_MAIN(HS_CASE(page), HS_CASE(bad_input))
