/* cli/cmd_check_hits.c: `hiersah check hits`, per-pixel hit files judged
 * against the exact oracle (proofs_check/claim_hits.h). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "analysis/hits.h"
#include "cli.h"
#include "proofs_check/claim_hits.h"

static void help(FILE *f) {
    fprintf(f,
            "usage: hiersah check hits FILE|--family F --hits A.txt [--hits B.txt]\n"
            "                          [--sample K] [--ray-seed S] [--max-judge M] [--list L]\n"
            "                          [--json]\n"
            "\n"
            "Judges per-pixel hit files (docs/formats.md \"Per-pixel hits\": `hiersah\n"
            "trace --hits-out`, or another renderer writing the same format, e.g.\n"
            "analysis/bench/embree_hits -o) against the exact ray oracle (CGAL-style\n"
            "exact arithmetic on the float rays and triangles). The camera in the\n"
            "file's header makes the same rays again, bit for bit. Judged are every\n"
            "pixel where A and B differ (at most --max-judge) and --sample random\n"
            "pixels. Each judged record is exact (the first hit; on a tie the\n"
            "lowest index), tie_other (another triangle at exactly the same t),\n"
            "farther (a triangle the ray hits, but behind the first hit), a false\n"
            "hit (the ray misses it) or a false miss.\n"
            "The claim: every judged pixel of A is exact or tie_other. B, when\n"
            "given, is judged and reported beside it.\n"
            "Exit status: 0 holds, 1 fails, 2 bad input, 3 error.\n"
            "\n"
            "  --hits FILE        a hits file; once (A) or twice (A, then B)\n"
            "  --sample K         random pixels judged besides the differing ones\n"
            "                     (default 1000; all of them when K >= pixels)\n"
            "  --ray-seed S       their seed (default 1)\n"
            "  --max-judge M      differing pixels judged at most (default 10000)\n"
            "  --list L           judged pixels listed that are not exact (default 20)\n"
            "  --json             JSON lines: the check (schema hiersah-check/1),\n"
            "                     then one {\"record\":\"pixel\",...} per listed pixel\n"
            "\n"
            "scene (the one the hits were traced on):\n%s",
            cli_scene_help);
}

static void print_pixels(const hs_claim_hits *x, const hs_hits *a, const hs_hits *b) {
    if (!x->nlist) return;
    printf("\npixels not exact in %s%s%s (first %zu):\n", a->builder, b ? " or " : "",
           b ? b->builder : "", x->nlist);
    printf("  %9s %5s %5s  %-22s %-22s  %s\n", "pixel", "x", "y", "A prim t verdict",
           b ? "B prim t verdict" : "", "exact prim t (ties)");
    for (size_t i = 0; i < x->nlist; i++) {
        const hs_hits_pixel *p = &x->list[i];
        char sa[64], sb[64] = "";
        snprintf(sa, sizeof sa, "%d %.9g %s", (int)p->prim[0], (double)p->t[0],
                 hs_hits_verdict_key(p->verdict[0]));
        if (b)
            snprintf(sb, sizeof sb, "%d %.9g %s", (int)p->prim[1], (double)p->t[1],
                     hs_hits_verdict_key(p->verdict[1]));
        printf("  %9llu %5llu %5llu  %-22s %-22s  %d %.17g (%u)", (unsigned long long)p->pixel,
               (unsigned long long)(p->pixel % a->w), (unsigned long long)(p->pixel / a->w), sa, sb,
               (int)p->exact_prim, p->exact_t, p->nties);
        for (int f = 0; f < (b ? 2 : 1); f++)
            if (p->verdict[f] == HS_HJ_FARTHER) printf("  %c gap %.3g", f ? 'B' : 'A', p->gap[f]);
        printf("\n");
    }
}

/* A JSON number, or null when it is not finite. */
static void jnum(const char *key, double v) {
    printf(",\"%s\":", key);
    if (isfinite(v))
        printf("%.17g", v);
    else
        printf("null");
}

static void json_pixels(const hs_claim_hits *x, int have_b) {
    for (size_t i = 0; i < x->nlist; i++) {
        const hs_hits_pixel *p = &x->list[i];
        printf("{\"record\":\"pixel\",\"pixel\":%llu", (unsigned long long)p->pixel);
        for (int f = 0; f < (have_b ? 2 : 1); f++) {
            printf(",\"%s_prim\":%d", f ? "b" : "a", (int)p->prim[f]);
            jnum(f ? "b_t" : "a_t", (double)p->t[f]);
            printf(",\"%s_verdict\":\"%s\"", f ? "b" : "a", hs_hits_verdict_key(p->verdict[f]));
            jnum(f ? "b_gap" : "a_gap", p->gap[f]);
        }
        printf(",\"exact_prim\":%d", (int)p->exact_prim);
        jnum("exact_t", p->exact_t);
        printf(",\"ties\":%u}\n", p->nties);
    }
}

int cmd_check_hits(int argc, char **argv) {
    cli_args a = {argc, 2, argv, "check hits"};
    cli_scene_src src;
    memset(&src, 0, sizeof src);
    hs_claim_hits_opts o;
    hs_claim_hits_opts_default(&o);
    const char *files[2] = {NULL, NULL}, *v;
    int nfiles = 0, json = 0;
    while (a.i < argc) {
        if (cli_flag(&a, "--help") || cli_flag(&a, "-h")) {
            help(stdout);
            return CLI_OK;
        }
        if (cli_flag(&a, "--json")) {
            json = 1;
            continue;
        }
        if (cli_opt(&a, "--hits", &v)) {
            if (nfiles == 2) cli_die(&a, CLI_USAGE, "--hits given more than twice");
            files[nfiles++] = v;
            continue;
        }
        if (cli_opt(&a, "--sample", &v)) {
            o.sample = cli_uint("--sample", v, 0, 1ull << 28);
            continue;
        }
        if (cli_opt(&a, "--ray-seed", &v)) {
            o.seed = cli_uint("--ray-seed", v, 0, UINT64_MAX);
            continue;
        }
        if (cli_opt(&a, "--max-judge", &v)) {
            o.max_judge = cli_uint("--max-judge", v, 0, 1ull << 28);
            continue;
        }
        if (cli_opt(&a, "--list", &v)) {
            o.list_max = (unsigned)cli_uint("--list", v, 0, 100000);
            continue;
        }
        if (cli_scene_opt(&a, &src)) continue;
        if (argv[a.i][0] == '-')
            cli_die(&a, CLI_USAGE, "unknown option '%s' (see --help)", argv[a.i]);
        if (src.file) cli_die(&a, CLI_USAGE, "more than one FILE given ('%s')", argv[a.i]);
        src.file = argv[a.i++];
    }
    if (!nfiles) cli_die(&a, CLI_USAGE, "no --hits FILE given (see --help)");
    hs_hits hf[2];
    memset(hf, 0, sizeof hf);
    hs_err err = {{0}};
    for (int f = 0; f < nfiles; f++) {
        hs_status st = hs_hits_read(files[f], &hf[f], &err);
        if (st != HS_OK) cli_die(&a, cli_code(st), "%s", err.msg);
    }
    hs_hier *h = NULL;
    hs_scene *s = cli_scene_load(&a, &src, &h);
    const char *what = src.file ? src.file : src.family;
    hs_claim_hits x;
    hs_check_result r;
    double t0 = hs_now();
    hs_status st = hs_claim_hits_run(h, &hf[0], nfiles == 2 ? &hf[1] : NULL, &o, what, &x, &r,
                                     &err);
    r.seconds = hs_now() - t0;
    if (st != HS_OK && st != HS_ERR_INPUT) cli_die(&a, cli_code(st), "%s", err.msg);
    if (json) {
        hs_check_json(&r, stdout);
        json_pixels(&x, nfiles == 2);
    } else {
        hs_check_print(&r, stdout);
        print_pixels(&x, &hf[0], nfiles == 2 ? &hf[1] : NULL);
    }
    int code = hs_verdict_exit(r.verdict);
    hs_claim_hits_free(&x);
    hs_check_free(&r);
    for (int f = 0; f < nfiles; f++) hs_hits_free(&hf[f]);
    hs_hier_free(h);
    hs_scene_free(s);
    return code;
}
