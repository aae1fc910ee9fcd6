/* cli/cmd_report.c: `hiersah report DIR`: one self-contained HTML page and
 * a Markdown file of the sweep, pareto and check records in DIR
 * (analysis/report.h). */
#include <stdlib.h>
#include <string.h>

#include "scenes/progress.h"
#include "analysis/report.h"
#include "gridopts.h"

static void help(FILE *f) {
    fprintf(f, "usage: hiersah report DIR [-o PAGE.html] [--md FILE.md] [--json] [--quiet]\n"
               "\nReads every DIR/*.jsonl (the records of `hiersah sweep`, `sweep n|v`,\n"
               "`pareto --out DIR`, `check ... --json`) and writes one self-contained HTML\n"
               "page (default DIR/report.html: tables, inline SVG plots of work and time\n"
               "against n with linear fits and residuals, the Pareto fronts, q' against Q,\n"
               "DIR/*.png embedded; no network reference) and a Markdown file with the same\n"
               "tables and fits (default DIR/report.md). A malformed record names\n"
               "FILE:LINE (exit 2) and nothing is written.\n"
               "\n  -o PAGE.html       the page (default DIR/report.html)\n"
               "  --md FILE.md       the Markdown file (default DIR/report.md)\n"
               "  --json             print the summary as one JSON object\n"
               "  --quiet            no progress on stderr (shown only when it is a terminal)\n");
}

int cmd_report(int argc, char **argv) {
    cli_args a = {argc, 1, argv, "report"};
    const char *dir = NULL, *html = NULL, *md = NULL;
    int json = 0;
    while (a.i < argc) {
        if (cli_flag(&a, "--help") || cli_flag(&a, "-h")) {
            help(stdout);
            return 0;
        }
        if (cli_flag(&a, "--json")) {
            json = 1;
            continue;
        }
        if (cli_quiet_opt(&a, NULL)) continue;
        if (cli_opt(&a, "-o", &html)) continue;
        if (cli_opt(&a, "--md", &md)) continue;
        const char *s = argv[a.i];
        if (s[0] == '-' && s[1]) cli_die(&a, CLI_USAGE, "unknown option '%s' (see --help)", s);
        if (dir) cli_die(&a, CLI_USAGE, "one folder only ('%s' is a second)", s);
        dir = argv[a.i++];
    }
    if (!dir) cli_die(&a, CLI_USAGE, "no folder given (see --help)");
    char hp[4200], mp[4200];
    if (!html) snprintf(hp, sizeof hp, "%s/report.html", dir), html = hp;
    if (!md) snprintf(mp, sizeof mp, "%s/report.md", dir), md = mp;
    double t0 = hs_now();
    hs_report_stats st;
    hs_err err = {{0}};
    cli_steps_begin("report", 1);
    cli_phase("reading %s, writing %s", dir, html);
    hs_status s = hs_report_dir(dir, html, md, &st, &err);
    if (s != HS_OK) cli_die(&a, cli_code(s), "%s", err.msg);
    cli_steps_end();
    double secs = hs_now() - t0;
    if (json) {
        printf("{\"html\":");
        hs_json_str(stdout, html);
        printf(",\"md\":");
        hs_json_str(stdout, md);
        printf(",\"files\":%zu,\"records\":%zu,\"sweep\":%zu,\"pareto\":%zu,\"check\":%zu,"
               "\"other\":%zu,\"series\":%zu,\"plots\":%zu,\"images\":%zu,\"seconds\":",
               st.files, st.records, st.sweep, st.pareto, st.check, st.other, st.series, st.plots,
               st.images);
        hs_json_num(stdout, secs);
        printf("}\n");
    } else
        printf("wrote %s and %s: %zu records from %zu files (%zu sweep in %zu series, %zu "
               "pareto, %zu check, %zu other), %zu plots, %zu images, %.2f s\n",
               html, md, st.records, st.files, st.sweep, st.series, st.pareto, st.check, st.other,
               st.plots, st.images, secs);
    return 0;
}
