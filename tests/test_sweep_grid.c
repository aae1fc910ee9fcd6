/* tests/test_sweep_grid.c: the generic sweep (a grid of configurations,
 * analysis/sweep.h), its resumable record file, the jobs it emits (run
 * with GNU parallel), `hiersah merge`, and the progress meter. */
#include "runcli.h"

#include <jansson.h>

#include "analysis/jsonl_in.h"
#include "scenes/progress.h"
#include "analysis/sweep.h"
#include "check.h"

/* ---- units ------------------------------------------------------------ */

/* Cells enumerate the cross product; a builder that does not read a (or
 * samples) has one value there; every key is distinct. */
static void cells_keys(void) {
    const hs_accel_builder *b[3] = {hs_accel_builder_find("kd", "sort"),
                                    hs_accel_builder_find("kd", "hier"),
                                    hs_accel_builder_find("kd", "hier-scan")};
    CHECK(b[0] && b[1] && b[2]);
    const char *labels[2] = {"courtyard", "courtyard"};
    int isf[2] = {0, 0};
    unsigned long long ns[2] = {1000, 2000};
    const char *views[2] = {"near", "far"};
    unsigned a[3] = {10, 50, 200}, s[2] = {8, 32};
    hs_grid g = {2, labels, isf, ns, 1, 2, views, 3, b, 3, a, 2, s, 2, 0, 16, 16, 1};
    /* per scene and view: sort 1, hier 3, hier-scan 3 x 2; times 2 repeats */
    size_t per = (1 + 3 + 6) * 2;
    CHECK_EQ_U(hs_grid_count(&g), 2 * 2 * per);
    char(*keys)[1024] = calloc(hs_grid_count(&g), sizeof *keys);
    for (size_t k = 0; k < hs_grid_count(&g); k++) {
        hs_grid_cell c;
        hs_grid_cell_at(&g, k, &c);
        CHECK_EQ_U(c.index, k);
        CHECK_EQ_U(c.scene, k / (2 * per));
        CHECK_EQ_U(c.view, (k / per) % 2);
        const hs_accel_builder *bb = b[c.builder];
        CHECK((c.a != 0) == ((bb->options & HS_AOPT_A) != 0));
        CHECK((c.samples != 0) == ((bb->options & HS_AOPT_SAMPLES) != 0));
        hs_accel_params p;
        hs_grid_params(&g, &c, &p);
        if (c.a) CHECK_EQ_U(p.a, c.a);
        if (c.samples) CHECK_EQ_U(p.samples, c.samples);
        hs_grid_key(&g, &c, keys[k], sizeof keys[k]);
        CHECK(strstr(keys[k], bb->name));
        for (size_t j = 0; j < k; j++) CHECK_MSG(strcmp(keys[j], keys[k]), "%s twice", keys[k]);
    }
    free(keys);
}

/* The meter is silent when stderr is no terminal (ctest's case) and its
 * text has done/total, a rate and an ETA. */
static void progress_format(void) {
    hs_prog p;
    hs_prog_init(&p, "sweep", 10, 0);
    CHECK(p.on == isatty(2));
    hs_prog_init(&p, "sweep", 10, 1);
    CHECK(!p.on);
    char buf[256];
    hs_prog_format(&p, 4, 2.0, buf, sizeof buf);
    CHECK_MSG(strstr(buf, "sweep: 4/10") && strstr(buf, "2/s") && strstr(buf, "ETA 3s"), "%s", buf);
    hs_prog_format(&p, 4, 200.0, buf, sizeof buf);
    CHECK_MSG(strstr(buf, "ETA 5m00s"), "%s", buf);
    hs_prog_set(&p, 20); /* clamped, silent */
    CHECK_EQ_U(p.done, 10);
    hs_prog_end(&p);
}

/* ---- the verbs -------------------------------------------------------- */

#define GRID "--family courtyard --n 5000,10000 --builders sort,hier --a 10,50 --res 32x24"

/* Keys and counted work of a record file (for comparing two runs). */
static int key_work(const char *path, char *buf, size_t cap) {
    hs_jrecs rs;
    memset(&rs, 0, sizeof rs);
    hs_err err = {{0}};
    if (hs_jsonl_load(path, 1, 0, &rs, NULL, &err) != HS_OK) {
        fprintf(stderr, "%s\n", err.msg);
        return -1;
    }
    hs_jrecs_dedupe(&rs, NULL);
    size_t n = 0;
    buf[0] = 0;
    for (size_t i = 0; i < rs.n; i++) {
        json_t *o = json_loads(rs.r[i].line, 0, NULL);
        n += (size_t)snprintf(buf + n, cap - n, "%s %.0f\n", rs.r[i].key,
                              json_number_value(json_object_get(o, "work")));
        json_decref(o);
    }
    int m = (int)rs.n;
    hs_jrecs_free(&rs);
    return m;
}

/* A run writes one record per cell; a second run skips them all; a
 * record cut short at the end is dropped and its cell run again. */
static void resume(void) {
    const char *d = rc_tmpdir("grid");
    char cmd[1024], f[300];
    snprintf(f, sizeof f, "%s/s.jsonl", d);
    snprintf(cmd, sizeof cmd, "$H sweep " GRID " -o %s", f);
    CHECK_MSG(rc_sh(cmd) == 0, "%s", rc_err);
    CHECK(strstr(rc_out, "builder") && rc_lines(rc_out) == 7); /* header + 6 cells */
    char *s = rc_slurp(f);
    CHECK(s && rc_lines(s) == 6);
    CHECK(strstr(s, "\"schema\":\"hiersah-sweep/1\""));
    CHECK_MSG(rc_sh(cmd) == 0 && strstr(rc_err, "0 cells run, 6 were already"), "%s", rc_err);
    /* cut the last record short: resume drops it and runs that cell */
    char *last = s + strlen(s) - 1;
    while (last > s && last[-1] != '\n') last--;
    FILE *o = fopen(f, "w");
    fwrite(s, 1, (size_t)(last - s) + 20, o);
    fclose(o);
    CHECK_MSG(rc_sh(cmd) == 0 && strstr(rc_err, "dropping a record cut short") &&
                  strstr(rc_err, "1 cells run, 5 were already"),
              "%s", rc_err);
    char kw[8192], kw2[8192];
    CHECK_EQ_U(key_work(f, kw, sizeof kw), 6);
    char *s2 = rc_slurp(f);
    /* the five whole records are kept byte for byte */
    CHECK(s2 && !strncmp(s, s2, (size_t)(last - s)) && rc_lines(s2) == 6);
    /* the same cell by --cell K into another file has the same key and work */
    snprintf(cmd, sizeof cmd, "$H sweep " GRID " --cell 5 --quiet -o %s/c5.jsonl", d);
    CHECK_MSG(rc_sh(cmd) == 0 && rc_out[0] == 0, "%s", rc_err);
    snprintf(f, sizeof f, "%s/c5.jsonl", d);
    CHECK_EQ_U(key_work(f, kw2, sizeof kw2), 1);
    CHECK_MSG(strstr(kw, kw2), "%s not in\n%s", kw2, kw);
    free(s);
    free(s2);
    rc_rmdir(d);
}

/* The GNU parallel form: the emitted jobs, run by parallel, then merged,
 * give the serial sweep's records (same keys, same counted work). */
static void parallel_jobs(void) {
    if (system("parallel --version > /dev/null 2>&1") != 0) {
        printf("skipped: GNU parallel is not installed (Debian package parallel; "
               "scripts/setup.sh installs it)\n");
        exit(77);
    }
    const char *d = rc_tmpdir("par");
    char cmd[2048], f[300];
    snprintf(cmd, sizeof cmd,
             "cd %s && $H sweep " GRID " -o all.jsonl --emit-jobs > jobs.txt && "
             "parallel -j2 --halt now,fail=1 < jobs.txt && "
             "$H merge all.jsonl.jobs/cell-*.jsonl -o all.jsonl",
             d);
    CHECK_MSG(rc_sh(cmd) == 0, "%s", rc_err);
    CHECK_MSG(strstr(rc_out, "merged 6 records from 6 files"), "%s", rc_out);
    snprintf(f, sizeof f, "%s/jobs.txt", d);
    char *jobs = rc_slurp(f);
    CHECK(jobs && rc_lines(jobs) == 6 && strstr(jobs, "--cell 5 -o all.jsonl.jobs/cell-5.jsonl"));
    free(jobs);
    snprintf(cmd, sizeof cmd, "cd %s && $H sweep " GRID " --quiet -o serial.jsonl", d);
    CHECK_MSG(rc_sh(cmd) == 0, "%s", rc_err);
    char a[8192], b[8192];
    snprintf(f, sizeof f, "%s/all.jsonl", d);
    CHECK_EQ_U(key_work(f, a, sizeof a), 6);
    snprintf(f, sizeof f, "%s/serial.jsonl", d);
    CHECK_EQ_U(key_work(f, b, sizeof b), 6);
    CHECK_MSG(!strcmp(a, b), "parallel:\n%s\nserial:\n%s", a, b);
    /* emitting again: nothing left to do */
    snprintf(cmd, sizeof cmd, "cd %s && $H sweep " GRID " -o all.jsonl --emit-jobs", d);
    CHECK_MSG(rc_sh(cmd) == 0 && strstr(rc_out, "nothing to do"), "%s", rc_out);
    rc_rmdir(d);
}

/* The Slurm form: one array script over the pending cells. */
static void slurm_script(void) {
    const char *d = rc_tmpdir("slurm");
    char cmd[1024];
    snprintf(cmd, sizeof cmd, "cd %s && $H sweep " GRID " -o s.jsonl --emit-jobs --slurm", d);
    CHECK_MSG(rc_sh(cmd) == 0, "%s", rc_err);
    CHECK_MSG(strstr(rc_out, "#!/bin/bash") && strstr(rc_out, "#SBATCH --array=0-5") &&
                  strstr(rc_out, "CELLS=(0 1 2 3 4 5)") && strstr(rc_out, "--cell \"$K\"") &&
                  strstr(rc_out, "hiersah merge"),
              "%s", rc_out);
    rc_rmdir(d);
}

/* merge: malformed lines name FILE:LINE and write nothing; duplicate
 * keys are kept once. */
static void merge_errors(void) {
    const char *d = rc_tmpdir("merge");
    char cmd[1024], f[300];
    struct {
        const char *text, *msg;
    } bad[] = {{"{\"key\":\"a\"}\n[1]\n", "bad.jsonl:2: not a JSON object"},
               {"{\"key\":\"a\"}\n{\"key\":\n", "bad.jsonl:2:"},
               {"{\"key\":7}\n", "bad.jsonl:1: record has no string \"key\""},
               {"\n", "bad.jsonl:1: empty line"},
               {"{\"key\":\"a\",\"key\":\"b\"}\n", "bad.jsonl:1:"}};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        snprintf(f, sizeof f, "%s/bad.jsonl", d);
        FILE *o = fopen(f, "w");
        fputs(bad[i].text, o);
        fclose(o);
        snprintf(cmd, sizeof cmd, "cd %s && $H merge bad.jsonl -o out.jsonl", d);
        CHECK_MSG(rc_sh(cmd) == 2 && strstr(rc_err, bad[i].msg), "case %zu: %s", i, rc_err);
        snprintf(f, sizeof f, "%s/out.jsonl", d);
        CHECK(!rc_exists(f));
    }
    snprintf(cmd, sizeof cmd,
             "cd %s && printf '{\"key\":\"b\",\"v\":1}\\n{\"key\":\"a\"}\\n' > x.jsonl && "
             "printf '{\"key\":\"b\",\"v\":2}\\n' > y.jsonl && $H merge x.jsonl y.jsonl -o m.jsonl",
             d);
    CHECK_MSG(rc_sh(cmd) == 0 && strstr(rc_out, "merged 2 records from 2 files") &&
                  strstr(rc_out, "1 duplicate"),
              "%s %s", rc_out, rc_err);
    snprintf(f, sizeof f, "%s/m.jsonl", d);
    char *m = rc_slurp(f);
    CHECK_MSG(m && !strcmp(m, "{\"key\":\"a\"}\n{\"key\":\"b\",\"v\":1}\n"), "%s", m ? m : "");
    free(m);
    snprintf(cmd, sizeof cmd, "cd %s && $H merge missing.jsonl -o m2.jsonl", d);
    CHECK_MSG(rc_sh(cmd) == 2 && strstr(rc_err, "missing.jsonl: cannot read"), "%s", rc_err);
    rc_rmdir(d);
}

/* Bad options exit 2 with a message naming the option. */
static void bad_options(void) {
    struct {
        const char *args, *msg;
    } bad[] = {{"sweep --family courtyard --builders nosuch -o /tmp/x.jsonl", "unknown builder"},
               {"sweep --family courtyard", "-o OUT.jsonl is required"},
               {"sweep --family nosuch -o /tmp/x.jsonl", "unknown family 'nosuch'"},
               {"sweep --family courtyard --n 10k..1k:3 -o /tmp/x.jsonl", "must grow"},
               {"sweep --family courtyard --a 10,,20 -o /tmp/x.jsonl", "empty item"},
               {"sweep --family courtyard --cell 99 -o /tmp/x.jsonl", "--cell 99"},
               {"sweep --family courtyard --slurm -o /tmp/x.jsonl", "--slurm goes with"},
               {"sweep --family courtyard --bogus -o /tmp/x.jsonl", "unknown option '--bogus'"},
               {"merge -o /tmp/x.jsonl", "no input files"},
               {"sweep --family courtyard -o -", "must be a file"},
               {"sweep nosuchfile.glb", "sweep what?"}};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        char cmd[512];
        snprintf(cmd, sizeof cmd, "$H %s", bad[i].args);
        CHECK_MSG(rc_sh(cmd) == 2 && strstr(rc_err, bad[i].msg), "%s: %s", bad[i].args, rc_err);
    }
}

/* sweep n keeps its behaviour and gains --json: the records of
 * PREFIX.jsonl on stdout instead of the table. */
static void legacy_json(void) {
    const char *d = rc_tmpdir("f5");
    char cmd[1024], f[300];
    snprintf(cmd, sizeof cmd, "$H sweep n --base 5000 --max 20000 --points 2 --res 16x12 -o %s/f5",
             d);
    CHECK_MSG(rc_sh(cmd) == 0 && strstr(rc_out, "fit work") && strstr(rc_out, "work/n"), "%s",
              rc_err);
    snprintf(cmd, sizeof cmd,
             "$H sweep n --base 5000 --max 20000 --points 2 --res 16x12 --json --quiet -o %s/f5",
             d);
    CHECK_MSG(rc_sh(cmd) == 0, "%s", rc_err);
    snprintf(f, sizeof f, "%s/f5.jsonl", d);
    char *j = rc_slurp(f);
    CHECK_MSG(j && !strcmp(j, rc_out) && rc_lines(j) == 2 && !strncmp(j, "{\"sweep\":\"n\"", 12),
              "%s", rc_out);
    free(j);
    rc_rmdir(d);
}

HS_TEST_MAIN(HS_CASE(legacy_json), HS_CASE(cells_keys), HS_CASE(progress_format), HS_CASE(resume),
             HS_CASE(parallel_jobs), HS_CASE(slurm_script), HS_CASE(merge_errors),
             HS_CASE(bad_options))
