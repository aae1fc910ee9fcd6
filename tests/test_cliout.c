/* tests/test_cliout.c: what every verb prints, and where (cli/cli.h,
 * scenes/progress.h; issue 13, item 5):
 *  - under a pseudo-terminal (forkpty) every long-running verb draws its
 *    progress meter on stderr and nothing of it reaches stdout, which is a
 *    file here; --quiet silences it; with stderr not a terminal there is
 *    none;
 *  - every verb that prints results prints JSON with --json: each line of
 *    its stdout parses (jansson) as one JSON object;
 *  - every verb's --help lists --json and --quiet.
 * Inputs are tiny (a 5,000-triangle courtyard): the meter draws at a
 * verb's first step whatever the run's length. */
#define _DEFAULT_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <jansson.h>
#include <pty.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "check.h"
#include "runcli.h"
#include "scenes/progress.h"

static char pty_buf[1 << 18];
static const char *dir;

/* Runs the shell fragment cmd ($H is hiersah, $D the test's folder) with
 * stdin, stdout and stderr on a fresh pseudo-terminal, then stdout moved to
 * the file $D/stdout by the fragment's own redirection (appended here).
 * pty_buf gets what reached the terminal (stderr); rc_out the file. Returns
 * the exit status or -1. */
static int run_pty(const char *cmd) {
    char full[4096], outp[512];
    snprintf(outp, sizeof outp, "%s/stdout", dir);
    snprintf(full, sizeof full, "H='%s'; D='%s'; export H D; ( %s ) > '%s'", HS_HIERSAH_EXE, dir,
             cmd, outp);
    int master;
    pid_t pid = forkpty(&master, NULL, NULL, NULL);
    if (pid < 0) return -1;
    if (pid == 0) {
        execl("/bin/sh", "sh", "-c", full, (char *)NULL);
        _exit(127);
    }
    size_t n = 0;
    for (;;) {
        ssize_t k = read(master, pty_buf + n, sizeof pty_buf - 1 - n);
        if (k > 0) {
            n += (size_t)k;
            if (n + 1 >= sizeof pty_buf) break;
            continue;
        }
        if (k < 0 && errno == EINTR) continue;
        break; /* EIO: the child closed the terminal */
    }
    pty_buf[n] = 0;
    close(master);
    int st;
    if (waitpid(pid, &st, 0) != pid) return -1;
    char *o = rc_slurp(outp);
    snprintf(rc_out, sizeof rc_out, "%s", o ? o : "");
    free(o);
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

/* Every line of s parses as a JSON object; returns the number of lines or
 * -1 (printing the bad line). */
static int json_lines(const char *s, const char *what) {
    int n = 0;
    while (*s) {
        const char *e = strchr(s, '\n');
        size_t len = e ? (size_t)(e - s) : strlen(s);
        char *line = malloc(len + 1);
        memcpy(line, s, len);
        line[len] = 0;
        json_error_t je;
        json_t *o = json_loads(line, 0, &je);
        int ok = o && json_is_object(o);
        if (!ok)
            fprintf(stderr, "%s: line %d is not a JSON object (%s): %.200s\n", what, n + 1, je.text,
                    line);
        json_decref(o);
        free(line);
        if (!ok) return -1;
        n++;
        s += len + (e != NULL);
    }
    return n;
}

static void setup(void) {
    dir = rc_tmpdir("cliout");
    char c[512];
    snprintf(c, sizeof c, "\"$H\" gen courtyard --n 5000 -o '%s/c.glb' --quiet", dir);
    setenv("D", dir, 1);
    CHECK_MSG(rc_sh(c) == 0, "%s", rc_err);
}

/* One verb: its command line with --json (output options under $D), the
 * meter's label, the exit codes it may give (0, or 1 for a claim that does
 * not hold on so small a scene, 3 for a check whose assumptions fail). */
typedef struct verb_case {
    const char *cmd, *meter;
    int rc_max;
} verb_case;

static const verb_case verbs[] = {
    {"gen courtyard --n 5000 -o $D/g.glb --json", "gen: 1/2 generating courtyard", 0},
    {"info $D/c.glb --json", "info: 1/3 loading", 0},
    {"build $D/c.glb --kd hier-scan --json", "build: 3/4 building (hier-scan", 0},
    {"trace $D/c.glb --res 32x24 --json", "trace: 4/4 tracing view near", 0},
    {"render $D/c.glb -o $D/r.png --res 32x24 --json", "render: 4/4 tracing and writing", 0},
    {"audit $D/c.glb --json", "audit: 5/5 soup build", 1},
    {"check kd $D/c.glb --rays 50 --json", "check kd: 5/5 exact leaf contents", 1},
    {"check linear --base 5k --max 20k --points 3 --json", "check linear (sizes): 3/3", 1},
    {"check lazy --n 5k --max 20k --points 3 --res 32x24 --json",
     "check lazy (n sweep, then v sweep): 6/6", 1},
    {"check assumptions $D/c.glb --json", "check assumptions: 2/2 from-hierarchy tree", 1},
    {"anim --n 20k --frames 2 --res 32x24 --json", "anim (frames): 2/2", 0},
    {"robust --cases closed --builders sort --rays 20 --json", "robust (case x builder rows): 1/1",
     1},
    {"table1 --scene $D/c.glb --res 16x12 --repeat 1 --json", "table1 (cells): 16/16", 0},
    {"sweep n --base 5000 --max 20000 --points 3 --res 16x12 -o $D/sn --json", "sweep n: 3/3", 0},
    {"sweep --family courtyard --n 5000 --builders hier-scan --res 16x12 -o $D/s.jsonl --json",
     "sweep: 1/1", 0},
    {"pareto $D/c.glb --builders hier-scan --a 4,50 --samples 8 --json",
     "pareto (counting builds): 4/4", 0},
    {"merge $D/s.jsonl $D/s.jsonl -o $D/m.jsonl --json", "merge (files): 2/2", 0},
    {"bench $D/c.glb --builders sort,hier --repeat 1 --res 32x24 --json",
     "bench (counting sort): 0/2", 0},
    {"report $D --json", "report: 1/1 reading", 0},
};
#define NVERBS (sizeof verbs / sizeof verbs[0])

/* The shell fragment of a case; the grid sweep starts from no records
 * (it resumes, and would print none the second time). */
static void verb_cmd(char *c, size_t cap, const verb_case *v, const char *extra) {
    snprintf(c, cap, "%s\"$H\" %s%s",
             strstr(v->cmd, "sweep --family") ? "rm -f \"$D/s.jsonl\"; " : "", v->cmd, extra);
}

/* Under a terminal: the meter on stderr, the results (JSON) on stdout, no
 * control character in them. */
static void progress_pty(void) {
    setup();
    for (size_t i = 0; i < NVERBS; i++) {
        char c[1024];
        verb_cmd(c, sizeof c, &verbs[i], "");
        int rc = run_pty(c);
        CHECK_MSG(rc >= 0 && rc <= verbs[i].rc_max, "%s: exit %d: %.300s", verbs[i].cmd, rc,
                  pty_buf);
        CHECK_MSG(strstr(pty_buf, "\r\033[K") && strstr(pty_buf, verbs[i].meter),
                  "%s: no meter '%s' on the terminal: %.300s", verbs[i].cmd, verbs[i].meter,
                  pty_buf);
        CHECK_MSG(!strchr(rc_out, '\r') && !strchr(rc_out, '\033'),
                  "%s: control characters on stdout", verbs[i].cmd);
        CHECK_MSG(json_lines(rc_out, verbs[i].cmd) >= 1, "%s: stdout %.200s", verbs[i].cmd, rc_out);
        /* the meter's last line is cleared before anything else is written
         * (the terminal turns a newline into \r\n) */
        const char *last = NULL;
        for (const char *q = pty_buf; (q = strstr(q, verbs[i].meter)); q++) last = q;
        const char *clr = last ? strstr(last, "\r\033[K") : NULL,
                   *nl = last ? strchr(last, '\n') : NULL;
        CHECK_MSG(clr && (!nl || clr < nl), "%s: meter not cleared: %s", verbs[i].cmd,
                  last ? last : "");
    }
    rc_rmdir(dir);
}

/* --quiet: nothing drawn under a terminal; stderr not a terminal: nothing
 * drawn either (and the same results). */
static void quiet_and_redirected(void) {
    setup();
    for (size_t i = 0; i < NVERBS; i++) {
        char c[1024];
        verb_cmd(c, sizeof c, &verbs[i], " --quiet");
        int rc = run_pty(c);
        CHECK_MSG(rc >= 0 && rc <= verbs[i].rc_max, "%s --quiet: exit %d", verbs[i].cmd, rc);
        CHECK_MSG(!strstr(pty_buf, "\033[K") && !strstr(pty_buf, verbs[i].meter),
                  "%s --quiet: meter drawn: %.300s", verbs[i].cmd, pty_buf);
        CHECK_MSG(json_lines(rc_out, verbs[i].cmd) >= 1, "%s --quiet: %.200s", verbs[i].cmd,
                  rc_out);
        verb_cmd(c, sizeof c, &verbs[i], "");
        rc = rc_sh(c);
        CHECK_MSG(rc >= 0 && rc <= verbs[i].rc_max, "%s: exit %d", verbs[i].cmd, rc);
        CHECK_MSG(!strchr(rc_err, '\033') && !strchr(rc_err, '\r'),
                  "%s: meter on a redirected stderr: %.300s", verbs[i].cmd, rc_err);
        CHECK_MSG(json_lines(rc_out, verbs[i].cmd) >= 1, "%s: %.200s", verbs[i].cmd, rc_out);
    }
    rc_rmdir(dir);
}

/* Every verb that prints results: --json gives JSON objects, one a line,
 * with the fields a machine needs (spot checks per verb). The verbs with
 * meters are above; these are the rest, and field checks for render and
 * merge (new in issue 13). */
static void json_every_verb(void) {
    setup();
    static const struct {
        const char *cmd, *fields[4];
        int rc_max;
    } more[] = {
        {"render $D/c.glb -o $D/r.png --res 32x24 --json",
         {"\"file\":", "\"rays\":768", "\"build_counters\":{\"work\":", "\"trace_counters\":"},
         0},
        {"render $D/c.glb -o $D/h.png --res 32x24 --heatmap --json",
         {"\"image\":\"heatmap\"", "\"file_height\":", "\"hits\":", NULL},
         0},
        {"merge $D/s.jsonl $D/s.jsonl -o $D/m.jsonl --json",
         {"\"records\":1", "\"duplicates\":1", "\"records_read\":2", "\"output\":"},
         0},
        {"check quality $D/c.glb --json", {"\"schema\":\"hiersah-check/1\"", NULL}, 3},
        {"check cut $D/c.glb --json", {"\"claim\":", NULL}, 1},
        {"check all $D/c.glb --quick --rays 20 --json",
         {"\"schema\":\"hiersah-check/1\"", NULL},
         3},
        {"bench $D/c.glb --repeat 1 --res 32x24 --json", {"\"row\":", "\"work\":", NULL}, 0},
        {"report $D --json", {NULL}, 0},
    };
    char c[1024];
    snprintf(c, sizeof c,
             "\"$H\" sweep --family courtyard --n 5000 --builders hier-scan --res "
             "16x12 -o $D/s.jsonl --quiet");
    CHECK_MSG(rc_sh(c) == 0, "%s", rc_err);
    for (size_t i = 0; i < sizeof more / sizeof more[0]; i++) {
        snprintf(c, sizeof c, "\"$H\" %s --quiet", more[i].cmd);
        int rc = rc_sh(c);
        CHECK_MSG(rc >= 0 && rc <= more[i].rc_max, "%s: exit %d: %s", more[i].cmd, rc, rc_err);
        CHECK_MSG(json_lines(rc_out, more[i].cmd) >= 1, "%s: %.200s", more[i].cmd, rc_out);
        for (int k = 0; k < 4 && more[i].fields[k]; k++)
            CHECK_MSG(strstr(rc_out, more[i].fields[k]), "%s: no %s in %.400s", more[i].cmd,
                      more[i].fields[k], rc_out);
    }
    /* render: the file it names exists and is a PNG */
    char p[512];
    snprintf(p, sizeof p, "%s/r.png", dir);
    char *png = rc_slurp(p);
    CHECK(png && !memcmp(png, "\x89PNG", 4));
    free(png);
    /* merge to standard output: the records on stdout, the summary on stderr */
    CHECK(rc_sh("\"$H\" merge $D/s.jsonl -o - --json") == 0);
    CHECK(json_lines(rc_out, "merge -o -") == 1 && strstr(rc_out, "\"key\":"));
    CHECK(strstr(rc_err, "\"records\":1"));
    rc_rmdir(dir);
}

/* Every verb's --help lists --json and --quiet. */
static void help_lists_options(void) {
    static const char *const v[] = {"gen",          "info",       "build",
                                    "trace",        "render",     "table1",
                                    "sweep",        "pareto",     "merge",
                                    "report",       "audit",      "anim",
                                    "bench",        "robust",     "check kd",
                                    "check linear", "check lazy", "check quality",
                                    "check cut",    "check all",  "check assumptions"};
    for (size_t i = 0; i < sizeof v / sizeof v[0]; i++) {
        char c[256];
        snprintf(c, sizeof c, "\"$H\" %s --help", v[i]);
        CHECK_MSG(rc_sh(c) == 0, "%s --help", v[i]);
        CHECK_MSG(strstr(rc_out, "--json"), "%s --help: no --json", v[i]);
        CHECK_MSG(strstr(rc_out, "--quiet"), "%s --help: no --quiet", v[i]);
    }
}

/* The step meter's text: step/steps and the phase, no rate or ETA. */
static void step_format(void) {
    hs_prog p;
    hs_prog_init_steps(&p, "build", 4, 1);
    CHECK(!p.on);
    hs_prog_phase(&p, "loading x.glb");
    hs_prog_phase(&p, "hierarchy");
    char buf[256];
    hs_prog_format(&p, p.done, 3.2, buf, sizeof buf);
    CHECK_MSG(!strcmp(buf, "build: 2/4 hierarchy, 3s elapsed"), "%s", buf);
    for (int i = 0; i < 5; i++) hs_prog_phase(&p, "more");
    CHECK_EQ_U(p.done, 4);
    hs_prog_end(&p);
    /* process-wide quiet */
    hs_prog_quiet_all(1);
    CHECK(!hs_prog_would_draw(0));
    hs_prog_quiet_all(0);
    CHECK(hs_prog_would_draw(0) == isatty(2));
}

/* A step meter's elapsed time moves during a phase that makes no call:
 * the ticker redraws it (stderr moved onto a pseudo-terminal in this
 * process). Waits up to 5 s for three draws (one per 0.5 s is due). */
static void ticker_redraws(void) {
    int m, sl;
    CHECK(openpty(&m, &sl, NULL, NULL, NULL) == 0);
    fflush(stderr);
    int saved = dup(2);
    CHECK(saved >= 0 && dup2(sl, 2) == 2);
    fcntl(m, F_SETFL, fcntl(m, F_GETFL) | O_NONBLOCK);
    hs_prog p;
    hs_prog_init_steps(&p, "tick", 2, 0);
    int on = p.on;
    hs_prog_phase(&p, "long phase");
    size_t n = 0;
    int draws = 0;
    for (int i = 0; i < 50 && draws < 3; i++) {
        usleep(100000);
        ssize_t k = read(m, pty_buf + n, sizeof pty_buf - 1 - n);
        if (k > 0) n += (size_t)k;
        pty_buf[n] = 0;
        draws = 0;
        for (const char *q = pty_buf; (q = strstr(q, "tick: 1/2 long phase")); q++) draws++;
    }
    hs_prog_end(&p);
    fflush(stderr);
    dup2(saved, 2);
    close(saved);
    close(sl);
    close(m);
    CHECK(on);
    CHECK_MSG(draws >= 3, "%d draws: %s", draws, pty_buf);
    /* quiet: no thread, no draw */
    hs_prog_init_steps(&p, "tick", 2, 1);
    CHECK(!p.on);
    hs_prog_end(&p);
}

HS_TEST_MAIN({"progress_pty", progress_pty}, {"quiet_and_redirected", quiet_and_redirected},
             {"json_every_verb", json_every_verb}, {"help_lists_options", help_lists_options},
             {"step_format", step_format}, {"ticker_redraws", ticker_redraws})
