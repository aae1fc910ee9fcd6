/* tests/test_cli.c: the hiersah command end to end: help, exit codes, one-
 * line errors naming the file, no partial output, and every verb on small
 * generated scenes. Runs the built executable (HS_HIERSAH_EXE). */
#define _POSIX_C_SOURCE 200809L
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "check.h"

static char out_buf[1 << 20], err_buf[1 << 16];

/* Runs "hiersah ARGS" (a shell fragment), capturing stdout and stderr;
 * returns the exit status (or -1). */
static int run(const char *args) {
    char cmd[4096], ef[64];
    snprintf(ef, sizeof ef, "/tmp/hs_cli_err_%ld", (long)getpid());
    snprintf(cmd, sizeof cmd, "%s %s 2>%s", HS_HIERSAH_EXE, args, ef);
    FILE *p = popen(cmd, "r");
    if (!p) return -1;
    size_t n = fread(out_buf, 1, sizeof out_buf - 1, p);
    out_buf[n] = 0;
    int st = pclose(p);
    FILE *e = fopen(ef, "r");
    n = e ? fread(err_buf, 1, sizeof err_buf - 1, e) : 0;
    err_buf[n] = 0;
    if (e) fclose(e);
    remove(ef);
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

static const char *tmp(const char *name) {
    static char b[4][256];
    static int k;
    k = (k + 1) % 4;
    snprintf(b[k], sizeof b[k], "/tmp/hs_cli_%ld_%s", (long)getpid(), name);
    return b[k];
}

static int exists(const char *p) {
    struct stat st;
    return stat(p, &st) == 0;
}

static int lines(const char *s) {
    int n = 0;
    for (; *s; s++) n += *s == '\n';
    return n;
}

static void help_and_version(void) {
    CHECK(run("--help") == 0 && strstr(out_buf, "verbs:"));
    CHECK(run("--version") == 0 && strstr(out_buf, "hiersah "));
    const char *verbs[] = {"gen", "info", "build", "trace", "render", "table1", "sweep"};
    for (size_t i = 0; i < sizeof verbs / sizeof verbs[0]; i++) {
        char a[64];
        snprintf(a, sizeof a, "%s --help", verbs[i]);
        CHECK_MSG(run(a) == 0 && strstr(out_buf, "usage: hiersah"), "%s", verbs[i]);
    }
}

static void usage_errors(void) {
    CHECK(run("") == 2);
    CHECK(run("frobnicate") == 2 && strstr(err_buf, "unknown verb"));
    CHECK(run("gen courtyard --bogus -o x.glb") == 2 && strstr(err_buf, "unknown option"));
    CHECK(run("gen nosuchfamily -o x.glb") == 2 && strstr(err_buf, "unknown family"));
    CHECK(run("gen courtyard --n abc -o x.glb") == 2 && strstr(err_buf, "not a whole number"));
    CHECK(run("build --family courtyard --kd nosuch") == 2 && strstr(err_buf, "unknown builder"));
    CHECK(run("info") == 2 && strstr(err_buf, "no scene"));
    CHECK(run("trace --family soup --n 2000 --view nosuch") == 2 &&
          strstr(err_buf, "no view named"));
}

static void gen_info_roundtrip(void) {
    const char *f = tmp("rt.glb");
    char a[512];
    snprintf(a, sizeof a, "gen courtyard --n 20000 --seed 3 -o %s", f);
    CHECK_MSG(run(a) == 0, "%s", err_buf);
    snprintf(a, sizeof a, "info %s --json", f);
    CHECK_MSG(run(a) == 0, "%s", err_buf);
    CHECK(lines(out_buf) == 1 && strstr(out_buf, "\"triangles\":20000,"));
    CHECK(strstr(out_buf, "\"views\":[\"near\",\"far\"]"));
    /* The same figures when generating in memory. */
    char first[4096];
    snprintf(first, sizeof first, "%s", strstr(out_buf, "\"hier_nodes\""));
    *strstr(first, ",\"fanout_hist\"") = 0;
    CHECK(run("info --family courtyard --n 20000 --seed 3 --json") == 0);
    CHECK_MSG(strstr(out_buf, first) != NULL, "file and in-memory hierarchies differ: %s", first);
    remove(f);
}

/* Every malformed file of the corpus: exit 2, one line naming the file. */
static void bad_corpus(void) {
    const char *bad[] = {"IndexOutOfRange/IndexOutOfRange.gltf",
                         "IndexOutOfRange/AllIndicesOutOfRange.gltf",
                         "BoxWithInfinites-glTF-Binary/BoxWithInfinites.glb",
                         "MissingBin/BoxTextured.gltf",
                         "RecursiveNodes/RecursiveNodes.gltf",
                         "IncorrectVertexArrays/Cube.gltf",
                         "wrongTypes/badArray.gltf",
                         "wrongTypes/badNumber.gltf",
                         "SchemaFailures/sceneWrongType.gltf",
                         "TestNoRootNode/NoScene.gltf",
                         "TestNoRootNode/SceneWithoutNodes.gltf",
                         "draco/2CylinderEngine.gltf"};
    struct stat st;
    CHECK_MSG(stat(HS_ASSIMP_GLTF2, &st) == 0,
              "%s is missing: install the Debian package assimp-testmodels (./test.sh does)",
              HS_ASSIMP_GLTF2);
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        char a[1024];
        snprintf(a, sizeof a, "info '%s/%s'", HS_ASSIMP_GLTF2, bad[i]);
        int rc = run(a);
        CHECK_MSG(rc == 2, "%s: exit %d, stderr: %s", bad[i], rc, err_buf);
        CHECK_MSG(lines(err_buf) == 1 && strstr(err_buf, bad[i]), "%s: stderr: %s", bad[i],
                  err_buf);
        CHECK(out_buf[0] == 0);
    }
    char a[1024];
    snprintf(a, sizeof a, "info '%s/2CylinderEngine-glTF-Binary/2CylinderEngine.glb'",
             HS_ASSIMP_GLTF2);
    CHECK_MSG(run(a) == 0, "%s", err_buf);
}

static void no_partial_output(void) {
    CHECK(run("gen courtyard --n 5000 -o /nonexistent-dir/x.glb") == 2);
    CHECK(strstr(err_buf, "/nonexistent-dir/x.glb"));
    const char *f = tmp("never.glb");
    char a[512];
    snprintf(a, sizeof a, "gen courtyard --n 1 -o %s", f);
    CHECK(run(a) == 2 && !exists(f));
    /* A bad input file leaves no output either. */
    const char *bad = tmp("bad.gltf"), *png = tmp("bad.png");
    FILE *b = fopen(bad, "w");
    CHECK(b != NULL);
    fputs("{\"asset\":{\"version\":\"2.0\"},\"nodes\":[{\"children\":[0]}],\"scenes\":[{\"nodes\":["
          "0]}]}",
          b);
    fclose(b);
    snprintf(a, sizeof a, "render %s -o %s", bad, png);
    CHECK(run(a) == 2 && !exists(png) && strstr(err_buf, bad));
    remove(bad);
}

/* --dump-triangles alone used to be ignored silently. */
static void dump_triangles_needs_dump(void) {
    CHECK(run("build --family soup --n 200 --kd sort --dump-triangles") == 2);
    CHECK_MSG(strstr(err_buf, "--dump-triangles needs --dump"), "%s", err_buf);
    const char *d = tmp("tris.json");
    char a[512];
    snprintf(a, sizeof a, "build --family soup --n 200 --kd sort --dump %s --dump-triangles", d);
    CHECK_MSG(run(a) == 0, "%s", err_buf);
    FILE *f = fopen(d, "r");
    CHECK(f != NULL);
    size_t n = fread(out_buf, 1, sizeof out_buf - 1, f);
    out_buf[n] = 0;
    fclose(f);
    CHECK(strstr(out_buf, "\"triangles\":["));
    remove(d);
}

/* Whole numbers: exact, range errors said as such, hex and octal refused. */
static void number_forms(void) {
    /* 1e20 is a whole number, too large: "out of range", not "not a whole number". */
    CHECK(run("gen soup --n 1e20 -o /dev/null") == 2);
    CHECK_MSG(strstr(err_buf, "'1e20' is out of range") && !strstr(err_buf, "not a whole"), "%s",
              err_buf);
    CHECK(run("gen soup --n 99999999999999999999999 -o /dev/null") == 2 &&
          strstr(err_buf, "out of range"));
    CHECK(run("gen soup --n 0 -o /dev/null") == 2 && strstr(err_buf, "out of range"));
    CHECK(run("gen soup --n -5 -o /dev/null") == 2 && strstr(err_buf, "out of range"));
    /* Hexadecimal and octal-looking forms are refused, not read in base 16 or 8. */
    CHECK(run("gen soup --n 0x10 -o /dev/null") == 2);
    CHECK_MSG(strstr(err_buf, "'0x10'") && strstr(err_buf, "hexadecimal"), "%s", err_buf);
    CHECK(run("gen soup --n 0X1F -o /dev/null") == 2 && strstr(err_buf, "hexadecimal"));
    CHECK(run("gen soup --n 010 -o /dev/null") == 2 && strstr(err_buf, "octal"));
    /* Other malformed forms. */
    const char *bad[] = {"1.5", "2.5e-3k", "inf", "nan", "1e",   "k",
                         "",    "' 5'",    "5x",  "+5",  "1e3.5"};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        char a[128];
        snprintf(a, sizeof a, "gen soup --n %s -o /dev/null", bad[i][0] ? bad[i] : "''");
        CHECK_MSG(run(a) == 2 && strstr(err_buf, "not a whole number"), "%s: %s", bad[i], err_buf);
    }
    /* Accepted forms give the same scene as the plain number. */
    const char *good[][2] = {{"1e3", "1000"},      {"2k", "2000"},    {"1.5k", "1500"},
                             {"0.002M", "2000"},   {"15e2", "1500"},  {"1000.0", "1000"},
                             {"0.0015e6", "1500"}, {"2.5e-1k", "250"}};
    for (size_t i = 0; i < sizeof good / sizeof good[0]; i++) {
        char a[256];
        snprintf(a, sizeof a, "gen soup --n %s -o /dev/null --json", good[i][0]);
        CHECK_MSG(run(a) == 0, "%s: %s", good[i][0], err_buf);
        char want[64];
        snprintf(want, sizeof want, "\"requested_n\":%s,", good[i][1]);
        CHECK_MSG(strstr(out_buf, want), "%s: %s", good[i][0], out_buf);
    }
    /* The full 64-bit seed range is exact (a double would round it). */
    CHECK(run("gen soup --n 100 --seed 18446744073709551615 -o /dev/null --json") == 0);
    CHECK_MSG(strstr(out_buf, "\"seed\":18446744073709551615,"), "%s", out_buf);
    CHECK(run("gen soup --n 100 --seed 18446744073709551616 -o /dev/null") == 2 &&
          strstr(err_buf, "out of range"));
}

/* gen writes glTF only: other extensions are refused before generating. */
static void gen_extensions(void) {
    const char *f = tmp("x.obj");
    char a[512];
    snprintf(a, sizeof a, "gen soup --n 100 -o %s", f);
    CHECK(run(a) == 2 && !exists(f));
    CHECK_MSG(strstr(err_buf, f) && strstr(err_buf, ".glb") && strstr(err_buf, ".gltf"), "%s",
              err_buf);
    snprintf(a, sizeof a, "gen soup --n 100 -o %s", tmp("noext"));
    CHECK(run(a) == 2 && !exists(tmp("noext")));
    /* Any case; .glb is binary, .gltf is JSON. */
    const char *g1 = tmp("UP.GLB"), *g2 = tmp("up.GlTf");
    snprintf(a, sizeof a, "gen soup --n 100 -o %s", g1);
    CHECK_MSG(run(a) == 0, "%s", err_buf);
    snprintf(a, sizeof a, "gen soup --n 100 -o %s", g2);
    CHECK_MSG(run(a) == 0, "%s", err_buf);
    char head[4] = {0};
    FILE *h = fopen(g1, "rb");
    CHECK(h && fread(head, 1, 4, h) == 4);
    fclose(h);
    CHECK(memcmp(head, "glTF", 4) == 0);
    h = fopen(g2, "rb");
    CHECK(h && fread(head, 1, 1, h) == 1);
    fclose(h);
    CHECK(head[0] == '{');
    remove(g1);
    remove(g2);
    /* '-' writes JSON glTF to stdout and the summary to stderr. */
    CHECK(run("gen soup --n 100 -o -") == 0);
    CHECK(out_buf[0] == '{' && strstr(out_buf, "\"asset\"") && strstr(err_buf, "wrote"));
}

static void build_validate_all(void) {
    const char *k[] = {"sort", "sort-clip", "scan", "hier", "hier-scan"};
    const char *fam[] = {"courtyard", "conference", "hard"};
    for (size_t f = 0; f < 3; f++)
        for (size_t i = 0; i < 5; i++) {
            char a[256];
            snprintf(a, sizeof a, "build --family %s --n 20000 --kd %s --validate --json", fam[f],
                     k[i]);
            int rc = run(a);
            CHECK_MSG(rc == 0 && strstr(out_buf, "\"valid\":true"), "%s %s: exit %d %s", fam[f],
                      k[i], rc, err_buf);
        }
    const char *d = tmp("dump.json");
    char a[256];
    snprintf(a, sizeof a, "build --family soup --n 3000 --kd sort --dump %s --dump-triangles", d);
    CHECK(run(a) == 0 && exists(d));
    FILE *f = fopen(d, "r");
    char head[64] = "";
    CHECK(f && fread(head, 1, 40, f) > 0);
    fclose(f);
    CHECK(strstr(head, "\"format\":\"hiersah-kdtree\""));
    remove(d);
}

static void trace_render(void) {
    CHECK_MSG(run("trace --family courtyard --n 20000 --kd hier --res 64x48 --view near --view far "
                  "--json") == 0,
              "%s", err_buf);
    CHECK(lines(out_buf) == 2 && strstr(out_buf, "\"view\":\"far\""));
    const char *p1 = tmp("r.png"), *p2 = tmp("h.png");
    char a[512];
    snprintf(a, sizeof a, "render --family conference --n 20000 --res 80x60 -o %s", p1);
    CHECK_MSG(run(a) == 0 && exists(p1), "%s", err_buf);
    snprintf(a, sizeof a, "render --family conference --n 20000 --res 80x60 --heatmap -o %s", p2);
    CHECK_MSG(run(a) == 0 && exists(p2), "%s", err_buf);
    remove(p1);
    remove(p2);
}

/* A lazy tree expanded fully has the eager tree's figures. */
static void lazy_expand_all(void) {
    char eager[4096], a[256];
    CHECK(run("build --family courtyard --n 20000 --kd hier-scan --json") == 0);
    snprintf(eager, sizeof eager, "%s", strstr(out_buf, "\"metrics\""));
    snprintf(a, sizeof a,
             "build --family courtyard --n 20000 --kd hier-scan --lazy --expand-all --json");
    CHECK(run(a) == 0);
    CHECK_MSG(strstr(out_buf, eager) != NULL, "lazy expanded metrics differ from eager");
}

static void table1_small(void) {
    CHECK_MSG(run("table1 --n 20000 --res 64x48") == 0, "%s", err_buf);
    CHECK(strstr(out_buf, "Lazy Scan Hier") && strstr(out_buf, "lazy+scan+hier vs lazy+scan"));
    CHECK(strstr(out_buf, "hiersah-lean"));
    CHECK(run("table1 --n 20000 --res 64x48 --json") == 0 && lines(out_buf) == 16);
    /* A finer input hierarchy: F_I drops to the group size; bad sizes are
     * usage errors. */
    CHECK_MSG(run("table1 --n 20000 --res 64x48 --repeat 1 --mesh-group 16") == 0, "%s", err_buf);
    CHECK(strstr(out_buf, "F_I 16 (meshes grouped by --mesh-group)") != NULL);
    CHECK(strstr(out_buf, "F_I = 16)") != NULL);
    CHECK(run("table1 --n 20000 --res 64x48 --mesh-group 1") == 2);
    CHECK(strstr(err_buf, "--mesh-group") != NULL);
}

static void sweep_small(void) {
    const char *pre = tmp("sw");
    char a[512], f[300];
    snprintf(a, sizeof a, "sweep n --base 5000 --max 40000 --points 3 --res 32x24 -o %s", pre);
    CHECK_MSG(run(a) == 0, "%s", err_buf);
    CHECK(strstr(out_buf, "fit work"));
    snprintf(f, sizeof f, "%s.jsonl", pre);
    CHECK(exists(f));
    FILE *j = fopen(f, "r");
    int n = 0, c;
    while ((c = fgetc(j)) != EOF) n += c == '\n';
    fclose(j);
    CHECK_EQ_U(n, 3);
    remove(f);
    snprintf(f, sizeof f, "%s.png", pre);
    remove(f);
    snprintf(a, sizeof a, "sweep v --n 20000 --points 3 --res 32x24 -o %s", pre);
    CHECK_MSG(run(a) == 0, "%s", err_buf);
    snprintf(f, sizeof f, "%s.jsonl", pre);
    remove(f);
    snprintf(f, sizeof f, "%s.png", pre);
    remove(f);
}

/* Every family's .glb passes the Khronos validator with no errors. */
static void families_validate(void) {
    char mod[700], a[1200];
    snprintf(mod, sizeof mod, "%s/tools/node_modules/gltf-validator/package.json", HS_REPO_ROOT);
    struct stat st;
    if (system("node --version > /dev/null 2>&1") != 0 || stat(mod, &st) != 0) {
        printf(
            "skipped: node or %s missing (./test.sh installs them: npm install --prefix tools)\n",
            mod);
        exit(77);
    }
    const char *fam[] = {"courtyard", "conference", "city", "forest",  "soup",
                         "random",    "chain",      "wide", "overlap", "hard"};
    for (size_t i = 0; i < sizeof fam / sizeof fam[0]; i++) {
        const char *f = tmp("val.glb");
        snprintf(a, sizeof a, "gen %s --n 20000 --occluded 1000 -o %s", fam[i], f);
        CHECK_MSG(run(a) == 0, "%s: %s", fam[i], err_buf);
        snprintf(a, sizeof a, "node '%s/tools/gltf_validate.js' %s > /tmp/hs_val_%ld.txt 2>&1",
                 HS_REPO_ROOT, f, (long)getpid());
        int rc = system(a);
        snprintf(a, sizeof a, "/tmp/hs_val_%ld.txt", (long)getpid());
        FILE *r = fopen(a, "r");
        char msg[2048] = "";
        if (r) {
            size_t n = fread(msg, 1, sizeof msg - 1, r);
            msg[n] = 0;
            fclose(r);
        }
        remove(a);
        CHECK_MSG(rc == 0 && strstr(msg, " 0 errors"), "%s: validator: %s", fam[i], msg);
        remove(f);
    }
    const char *f = tmp("ecef.glb");
    snprintf(a, sizeof a,
             "%s gen city --n 20000 --ecef -o %s >/dev/null && node '%s/tools/gltf_validate.js' %s "
             ">/dev/null",
             HS_HIERSAH_EXE, f, HS_REPO_ROOT, f);
    CHECK_MSG(system(a) == 0, "city --ecef fails validation");
    remove(f);
}

HS_TEST_MAIN(HS_CASE(help_and_version), HS_CASE(usage_errors), HS_CASE(gen_info_roundtrip),
             HS_CASE(bad_corpus), HS_CASE(no_partial_output), HS_CASE(build_validate_all),
             HS_CASE(trace_render), HS_CASE(lazy_expand_all), HS_CASE(table1_small),
             HS_CASE(sweep_small), HS_CASE(families_validate), HS_CASE(dump_triangles_needs_dump),
             HS_CASE(number_forms), HS_CASE(gen_extensions))
