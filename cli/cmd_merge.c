/* cli/cmd_merge.c: `hiersah merge FILES... -o OUT`: joins the record files
 * of a sweep's jobs (or of several sweeps and pareto runs) into one,
 * sorted and deduplicated by configuration key (analysis/jsonl_in.h). */
#include <stdlib.h>
#include <string.h>

#include "analysis/jsonl_in.h"
#include "scenes/progress.h"
#include "gridopts.h"
#include "scenes/outfile.h"

static void help(FILE *f) {
    fprintf(f,
            "usage: hiersah merge FILE... -o OUT [--json] [--quiet]\n"
            "\nJoins JSON-lines record files (the outputs of `hiersah sweep` jobs,\n"
            "`hiersah pareto --out`) into OUT: every record must be a JSON object with a\n"
            "string \"key\" (its configuration); the output is sorted by key, and a key\n"
            "that occurs more than once is kept once (its first occurrence in the order\n"
            "the files are given). OUT may be one of the inputs (it is written last, by\n"
            "a temporary file and rename). A malformed line stops the merge (exit 2)\n"
            "and names FILE:LINE; nothing is written then.\n\n"
            "  -o OUT             the merged file ('-': standard output; the summary\n"
            "                     then goes to stderr)\n"
            "  --json             the summary as one JSON object on one line: inputs,\n"
            "                     records read, records written, duplicates, output\n"
            "%s",
            cli_quiet_help);
}

int cmd_merge(int argc, char **argv) {
    cli_args a = {argc, 1, argv, "merge"};
    const char *out = NULL;
    int quiet = 0, json = 0;
    char **files = hs_xcalloc((size_t)argc, sizeof *files);
    size_t nf = 0;
    while (a.i < argc) {
        if (cli_flag(&a, "--help") || cli_flag(&a, "-h")) {
            help(stdout);
            hs_free(files);
            return 0;
        }
        if (cli_quiet_opt(&a, &quiet)) continue;
        if (cli_flag(&a, "--json")) {
            json = 1;
            continue;
        }
        if (cli_opt(&a, "-o", &out)) continue;
        const char *s = argv[a.i];
        if (s[0] == '-' && s[1]) cli_die(&a, CLI_USAGE, "unknown option '%s' (see --help)", s);
        files[nf++] = argv[a.i++];
    }
    if (!nf) cli_die(&a, CLI_USAGE, "no input files (see --help)");
    if (!out) cli_die(&a, CLI_USAGE, "-o OUT is required");
    hs_jrecs rs;
    memset(&rs, 0, sizeof rs);
    double t0 = hs_now();
    hs_prog pr;
    hs_prog_init(&pr, "merge (files)", nf, quiet);
    for (size_t i = 0; i < nf; i++) {
        hs_err err = {{0}};
        hs_status st = hs_jsonl_load(files[i], 1, 0, &rs, NULL, &err);
        if (st != HS_OK) cli_die(&a, cli_code(st), "%s", err.msg);
        hs_prog_step(&pr);
    }
    hs_prog_end(&pr);
    size_t read = rs.n, dups = 0;
    hs_jrecs_dedupe(&rs, &dups);
    hs_outfile of;
    hs_err err = {{0}};
    if (hs_outfile_open(&of, out, &err) != HS_OK) cli_die(&a, CLI_USAGE, "%s", err.msg);
    for (size_t i = 0; i < rs.n; i++) fprintf(of.fp, "%s\n", rs.r[i].line);
    if (hs_outfile_commit(&of, &err) != HS_OK) cli_die(&a, CLI_USAGE, "%s", err.msg);
    FILE *info = strcmp(out, "-") ? stdout : stderr;
    if (json) {
        fprintf(info, "{\"inputs\":[");
        for (size_t i = 0; i < nf; i++) {
            if (i) fputc(',', info);
            hs_json_str(info, files[i]);
        }
        fprintf(info,
                "],\"files\":%zu,\"records_read\":%zu,\"records\":%zu,\"duplicates\":%zu,"
                "\"output\":",
                nf, read, rs.n, dups);
        hs_json_str(info, out);
        fprintf(info, ",\"seconds\":%.6f}\n", hs_now() - t0);
    } else {
        fprintf(info, "merged %zu records from %zu files into %s (%zu duplicate keys dropped)\n",
                rs.n, nf, out, dups);
    }
    hs_jrecs_free(&rs);
    hs_free(files);
    return 0;
}
