/* tests/test_verdict.c: check result records (proofs_check/verdict.h):
 * the exit-code mapping, the record's rules, JSON that parses with
 * snake_case keys and true/false, JUnit XML that is well formed and
 * escaped, and the human summary. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <unistd.h>

#include "check.h"
#include "jsonv.h"
#include "proofs_check/verdict.h"

/* Output captured in memory. (The buffer pointer lives on the heap: gcc
 * otherwise warns that the result may point into the helper's frame.) */
typedef struct capture {
    char *buf;
    size_t len;
    FILE *f;
} capture;

static capture *cap_open(void) {
    capture *c = hs_xcalloc(1, sizeof *c);
    c->f = open_memstream(&c->buf, &c->len);
    if (!c->f) {
        perror("open_memstream");
        exit(1);
    }
    return c;
}

static char *cap_close(capture *c) {
    fclose(c->f);
    char *s = c->buf;
    hs_free(c);
    return s;
}

static char *capture_json(const hs_check_result *r) {
    capture *c = cap_open();
    hs_check_json(r, c->f);
    return cap_close(c);
}

static char *capture_junit(const hs_check_result *const *r, size_t n) {
    capture *c = cap_open();
    hs_check_junit(r, n, "claims <&>", c->f);
    return cap_close(c);
}

static void exit_codes(void) {
    CHECK(hs_verdict_exit(HS_VERDICT_HOLDS) == 0);
    CHECK(hs_verdict_exit(HS_VERDICT_FAILS) == 1);
    CHECK(hs_verdict_exit(HS_VERDICT_BAD_INPUT) == 2);
    CHECK(hs_verdict_exit(HS_VERDICT_ASSUMPTIONS_NOT_MET) == 3);
    CHECK(!strcmp(hs_verdict_key(HS_VERDICT_ASSUMPTIONS_NOT_MET), "assumptions_not_met"));
    CHECK(!strcmp(hs_verdict_key(HS_VERDICT_BAD_INPUT), "bad_input"));
    CHECK(!strcmp(hs_verdict_key((hs_verdict)9), "unknown"));
    hs_verdict a[4] = {HS_VERDICT_HOLDS, HS_VERDICT_ASSUMPTIONS_NOT_MET, HS_VERDICT_HOLDS,
                       HS_VERDICT_HOLDS};
    CHECK(hs_verdict_worst(a, 0) == HS_VERDICT_HOLDS);
    CHECK(hs_verdict_worst(a, 1) == HS_VERDICT_HOLDS);
    CHECK(hs_verdict_worst(a, 4) == HS_VERDICT_ASSUMPTIONS_NOT_MET);
    a[2] = HS_VERDICT_FAILS;
    CHECK(hs_verdict_worst(a, 4) == HS_VERDICT_FAILS);
    a[3] = HS_VERDICT_BAD_INPUT;
    CHECK(hs_verdict_worst(a, 4) == HS_VERDICT_BAD_INPUT);
    a[0] = (hs_verdict)42; /* out of range counts as bad input */
    CHECK(hs_verdict_worst(a, 1) == HS_VERDICT_BAD_INPUT);
}

static void record_rules(void) {
    hs_check_result r;
    hs_err err;
    CHECK(hs_check_init(&r, "Linear", "t", "5.2", &err) == HS_ERR_INPUT &&
          strstr(err.msg, "snake_case"));
    hs_check_free(&r);
    CHECK(hs_check_init(&r, "near-tie", "t", "5.2", &err) == HS_ERR_INPUT);
    CHECK(hs_check_init(&r, "linear", "", "5.2", &err) == HS_ERR_INPUT);
    CHECK(hs_check_init(&r, "_x", "t", "5.2", &err) == HS_ERR_INPUT);
    CHECK_OK(hs_check_init(&r, "linear", "work is O(n)", "section 5.2, Observation 2", &err), &err);
    CHECK_OK(hs_check_add_num(&r, "exponent", 1.01, NULL, &err), &err);
    CHECK(hs_check_add_num(&r, "exponent", 2, NULL, &err) == HS_ERR_INPUT &&
          strstr(err.msg, "twice"));
    CHECK(hs_check_add_int(&r, "badRefs", 1, NULL, &err) == HS_ERR_INPUT);
    CHECK(hs_check_add_bool(&r, "near-tie", 1, &err) == HS_ERR_INPUT);
    CHECK(hs_check_add_str(&r, "", "x", &err) == HS_ERR_INPUT);
    for (int i = 0; i < 40; i++) { /* grows past the first allocation */
        char name[16];
        snprintf(name, sizeof name, "v%d", i);
        CHECK_OK(hs_check_add_int(&r, name, i, "nodes", &err), &err);
    }
    CHECK(r.nvalues == 41);
    const hs_check_value *v = hs_check_find(&r, "v17");
    CHECK(v && v->kind == HS_VALUE_INT && v->i == 17 && !strcmp(v->unit, "nodes"));
    CHECK(!hs_check_find(&r, "v99"));
    CHECK(hs_check_set_verdict(&r, (hs_verdict)7, &err, "x") == HS_ERR_INPUT);
    CHECK(!r.verdict_set);
    /* A verdict never set is reported as bad input, not as holding. */
    char *s = capture_json(&r);
    CHECK(strstr(s, "\"verdict\":\"bad_input\"") && strstr(s, "\"exit_code\":2"));
    CHECK(strstr(s, "no verdict was set"));
    free(s);
    CHECK_OK(hs_check_set_verdict(&r, HS_VERDICT_HOLDS, &err, "exponent %.2f <= %.2f", 1.01, 1.05),
             &err);
    CHECK(r.verdict == HS_VERDICT_HOLDS && !strcmp(r.reason, "exponent 1.01 <= 1.05"));
    hs_check_free(&r);
    hs_check_free(&r); /* idempotent */
    CHECK(hs_snake_case("margin_v_log_n") && hs_snake_case("q2") && !hs_snake_case("2q") &&
          !hs_snake_case("a b") && !hs_snake_case(NULL));
}

/* Every object key in the JSON text s is snake_case. */
static int keys_snake(const char *s) {
    int in = 0;
    const char *start = NULL;
    char key[128];
    for (const char *p = s; *p; p++) {
        if (in) {
            if (*p == '\\') {
                p++;
                continue;
            }
            if (*p == '"') {
                in = 0;
                const char *q = p + 1;
                while (*q == ' ') q++;
                if (*q == ':') {
                    size_t n = (size_t)(p - start);
                    if (n >= sizeof key) return 0;
                    memcpy(key, start, n);
                    key[n] = 0;
                    if (!hs_snake_case(key)) {
                        fprintf(stderr, "key '%s' is not snake_case\n", key);
                        return 0;
                    }
                }
            }
        } else if (*p == '"') {
            in = 1;
            start = p + 1;
        }
    }
    return 1;
}

static void fill(hs_check_result *r, const char *claim, hs_verdict v, const char *reason) {
    hs_err err;
    if (hs_check_init(r, claim, "from-hierarchy trees are as good: q' <= Q",
                      "section 5.1, Observation 1", &err) != HS_OK ||
        hs_check_set_input(r, "courtyard n=100000 seed=7 \"quoted\" <a&b>", &err) != HS_OK ||
        hs_check_set_bound(r, 0.8, &err, "q' <= Q = %.2f", 0.8) != HS_OK ||
        hs_check_add_num(r, "q_sah", 0.5741, NULL, &err) != HS_OK ||
        hs_check_add_num(r, "q_hier", NAN, NULL, &err) != HS_OK ||
        hs_check_add_int(r, "cut_max", 103, "nodes", &err) != HS_OK ||
        hs_check_add_bool(r, "lazy", 1, &err) != HS_OK ||
        hs_check_add_bool(r, "complete", 0, &err) != HS_OK ||
        hs_check_add_str(r, "worst_node", "root/a\tb\nc\x01 & <d>", &err) != HS_OK ||
        hs_check_set_verdict(r, v, &err, "%s", reason) != HS_OK) {
        fprintf(stderr, "fill: %s\n", err.msg);
        exit(1);
    }
}

static void json_object(void) {
    hs_check_result r;
    fill(&r, "quality", HS_VERDICT_FAILS, "q' 0.83 > Q 0.8 \"at\" node\n7");
    r.seconds = 1.25;
    char *s = capture_json(&r);
    size_t len = strlen(s);
    CHECK(len > 1 && s[len - 1] == '\n'); /* one JSON line */
    CHECK(!memchr(s, '\n', len - 1));
    s[len - 1] = 0;
    CHECK_MSG(json_valid(s), "%s", s);
    CHECK(keys_snake(s));
    CHECK(!strncmp(s, "{\"schema\":\"hiersah-check/1\",\"claim\":\"quality\",", 46));
    CHECK(strstr(s, "\"verdict\":\"fails\",\"holds\":false,\"tested\":true,\"exit_code\":1"));
    CHECK(strstr(s, "\"measured\":{\"q_sah\":0.5741,\"q_hier\":null,\"cut_max\":103,\"lazy\":true,"
                    "\"complete\":false,\"worst_node\":\"root/a\\tb\\nc\\u0001 & <d>\"}"));
    CHECK(strstr(s, "\"units\":{\"cut_max\":\"nodes\"}"));
    CHECK(strstr(s, "\"bound\":\"q' <= Q = 0.80\",\"bound_value\":0.8"));
    CHECK(strstr(s, "\"reason\":\"q' 0.83 > Q 0.8 \\\"at\\\" node\\n7\""));
    CHECK(strstr(s, "\"input\":\"courtyard n=100000 seed=7 \\\"quoted\\\" <a&b>\""));
    CHECK(strstr(s, "\"seconds\":1.25}"));
    free(s);
    hs_check_free(&r);
    /* Untested: holds false, tested false, exit 3; no input and no
     * bound are null. */
    hs_err err;
    CHECK_OK(hs_check_init(&r, "assumptions", "the hierarchy is a rough sort", "section 5.1", &err),
             &err);
    CHECK_OK(hs_check_set_verdict(&r, HS_VERDICT_ASSUMPTIONS_NOT_MET, &err,
                                  "assumption 1: q_I 0.95 > Q"),
             &err);
    s = capture_json(&r);
    CHECK_MSG(json_valid(s), "%s", s);
    CHECK(keys_snake(s));
    CHECK(strstr(
        s, "\"verdict\":\"assumptions_not_met\",\"holds\":false,\"tested\":false,\"exit_code\":3"));
    CHECK(strstr(s, "\"input\":null") && strstr(s, "\"bound\":null,\"bound_value\":null"));
    CHECK(strstr(s, "\"measured\":{},\"units\":{},\"seconds\":null}"));
    free(s);
    hs_check_free(&r);
}

/* ==== a small XML well-formedness checker ============================= */

typedef struct xml_counts {
    int testsuite, testcase, failure, error, skipped, system_out;
} xml_counts;

static int xml_name_char(char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '-' ||
           c == '_' || c == '.' || c == ':';
}

/* An entity reference at p ("&...;"): returns its length or 0. */
static int xml_entity(const char *p) {
    const char *ents[5] = {"&amp;", "&lt;", "&gt;", "&quot;", "&apos;"};
    for (int i = 0; i < 5; i++)
        if (!strncmp(p, ents[i], strlen(ents[i]))) return (int)strlen(ents[i]);
    if (p[1] == '#') {
        int k = 2;
        while (p[k] >= '0' && p[k] <= '9') k++;
        if (k > 2 && p[k] == ';') return k + 1;
    }
    return 0;
}

/* Text or attribute characters: no raw '<', '&' only in references, no
 * control characters but tab, newline, carriage return. */
static int xml_chars_ok(const char *p, const char *end) {
    for (; p < end; p++) {
        unsigned char c = (unsigned char)*p;
        if (c == '<') return 0;
        if (c < 0x20 && c != '\t' && c != '\n' && c != '\r') return 0;
        if (c == '&') {
            int k = xml_entity(p);
            if (!k) return 0;
            p += k - 1;
        }
    }
    return 1;
}

static int xml_well_formed(const char *s, xml_counts *n) {
    memset(n, 0, sizeof *n);
    const char *decl = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>";
    if (strncmp(s, decl, strlen(decl))) return 0;
    const char *p = s + strlen(decl);
    char stack[16][32];
    int sp = 0, roots = 0;
    while (*p) {
        const char *lt = strchr(p, '<');
        const char *end = lt ? lt : p + strlen(p);
        if (!xml_chars_ok(p, end)) return 0;
        if (sp == 0)
            for (const char *q = p; q < end; q++)
                if (*q != ' ' && *q != '\n') return 0; /* text outside the root */
        if (!lt) break;
        p = lt + 1;
        int closing = *p == '/';
        if (closing) p++;
        char name[32];
        int k = 0;
        while (xml_name_char(*p) && k < 31) name[k++] = *p++;
        name[k] = 0;
        if (!k) return 0;
        if (closing) {
            if (*p++ != '>' || sp == 0 || strcmp(stack[sp - 1], name)) return 0;
            sp--;
            continue;
        }
        /* attributes */
        for (;;) {
            while (*p == ' ') p++;
            if (*p == '>' || (*p == '/' && p[1] == '>')) break;
            int a = 0;
            while (xml_name_char(*p)) p++, a++;
            if (!a || *p++ != '=' || *p++ != '"') return 0;
            const char *q = strchr(p, '"');
            if (!q || !xml_chars_ok(p, q)) return 0;
            p = q + 1;
            if (*p != ' ' && *p != '>' && *p != '/') return 0;
        }
        if (!strcmp(name, "testsuite")) n->testsuite++;
        if (!strcmp(name, "testcase")) n->testcase++;
        if (!strcmp(name, "failure")) n->failure++;
        if (!strcmp(name, "error")) n->error++;
        if (!strcmp(name, "skipped")) n->skipped++;
        if (!strcmp(name, "system-out")) n->system_out++;
        if (sp == 0) roots++;
        if (*p == '/') {
            p += 2;
            continue;
        }
        p++;
        if (sp == 16) return 0;
        strcpy(stack[sp++], name);
    }
    return sp == 0 && roots == 1;
}

static void junit_xml(void) {
    /* The checker rejects what it must. */
    xml_counts c;
    CHECK(xml_well_formed("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<a x=\"1\"><b/></a>\n", &c));
    CHECK(!xml_well_formed("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<a><b></a></b>", &c));
    CHECK(!xml_well_formed("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<a>x & y</a>", &c));
    CHECK(!xml_well_formed("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<a t=\"<\"/>", &c));
    CHECK(!xml_well_formed("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<a>\x01</a>", &c));
    CHECK(!xml_well_formed("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<a/><b/>", &c));
    hs_check_result r[4];
    fill(&r[0], "linear", HS_VERDICT_HOLDS, "class n, margin 29.2");
    fill(&r[1], "lazy", HS_VERDICT_FAILS, "work grows like n: \"v + n\" <beats> v + log n & more");
    fill(&r[2], "quality", HS_VERDICT_ASSUMPTIONS_NOT_MET, "assumption 1: q_I 0.94 > Q 0.9");
    fill(&r[3], "cut", HS_VERDICT_BAD_INPUT, "scene.glb: node 3 \x02 has no bounds");
    r[0].seconds = 2.5;
    r[1].seconds = 0.5;
    const hs_check_result *rp[4] = {&r[0], &r[1], &r[2], &r[3]};
    char *s = capture_junit(rp, 4);
    CHECK_MSG(xml_well_formed(s, &c), "%s", s);
    CHECK(c.testsuite == 1 && c.testcase == 4 && c.failure == 1 && c.error == 1 && c.skipped == 1 &&
          c.system_out == 4);
    CHECK(strstr(s,
                 "<testsuite name=\"claims &lt;&amp;&gt;\" tests=\"4\" failures=\"1\" errors=\"1\" "
                 "skipped=\"1\" time=\"3.000\">"));
    CHECK(strstr(s, "<testcase classname=\"hiersah.check\" name=\"linear\" time=\"2.500\">"));
    CHECK(strstr(s, "<failure type=\"fails\" message=\"work grows like n: &quot;v + n&quot; "
                    "&lt;beats&gt; v + log n &amp; more\">"));
    CHECK(strstr(s, "<skipped message=\"assumptions not met, claim not tested: assumption 1: "
                    "q_I 0.94 &gt; Q 0.9\"/>"));
    CHECK(strstr(s, "<error type=\"bad_input\" message=\"scene.glb: node 3 ? has no bounds\">"));
    CHECK(strstr(s, "worst_node root/a\tb\nc? &amp; &lt;d&gt;"));
    CHECK(strstr(s, "q_hier nan") || strstr(s, "q_hier -nan"));
    CHECK(!strchr(s, '\x01') && !strchr(s, '\x02'));
    /* The passing case has no failure element inside it. */
    const char *a = strstr(s, "name=\"linear\""), *b = strstr(s, "name=\"lazy\"");
    CHECK(a && b && a < b);
    const char *fl = strstr(a, "<failure");
    CHECK(fl && fl > b);
    free(s);
    /* No checks: an empty, well-formed suite. */
    s = capture_junit(rp, 0);
    CHECK(xml_well_formed(s, &c) && c.testsuite == 1 && c.testcase == 0);
    CHECK(strstr(s, "tests=\"0\" failures=\"0\" errors=\"0\" skipped=\"0\">"));
    free(s);
    for (int i = 0; i < 4; i++) hs_check_free(&r[i]);
}

static void junit_file(void) {
    hs_check_result r;
    fill(&r, "kd", HS_VERDICT_HOLDS, "0 bad references");
    const hs_check_result *rp[1] = {&r};
    char path[64];
    snprintf(path, sizeof path, "/tmp/hs_test_junit_%ld.xml", (long)getpid());
    hs_err err;
    CHECK_OK(hs_check_junit_write(rp, 1, "claims <&>", path, &err), &err);
    FILE *f = fopen(path, "rb");
    CHECK(f != NULL);
    char buf[8192];
    size_t n = fread(buf, 1, sizeof buf - 1, f);
    fclose(f);
    remove(path);
    buf[n] = 0;
    char *want = capture_junit(rp, 1);
    CHECK(!strcmp(buf, want));
    free(want);
    CHECK(hs_check_junit_write(rp, 1, NULL, "/nonexistent-dir/x.xml", &err) == HS_ERR_IO &&
          strstr(err.msg, "/nonexistent-dir/x.xml"));
    hs_check_free(&r);
}

static void human_summary(void) {
    hs_check_result r;
    fill(&r, "quality", HS_VERDICT_ASSUMPTIONS_NOT_MET, "assumption 2 fails at root/3/1");
    capture *c = cap_open();
    hs_check_print(&r, c->f);
    char *buf = cap_close(c);
    CHECK_MSG(strstr(buf, "claim    quality: from-hierarchy trees are as good: q' <= Q\n"), "%s",
              buf);
    CHECK(strstr(buf, "section  section 5.1, Observation 1\n"));
    CHECK(strstr(buf, "  cut_max                      103 nodes\n"));
    CHECK(strstr(buf, "  lazy                         yes\n"));
    CHECK(strstr(buf, "bound    q' <= Q = 0.80\n"));
    CHECK(strstr(buf, "verdict  ASSUMPTIONS NOT MET (claim not tested) (exit 3): assumption 2 "
                      "fails at root/3/1\n"));
    free(buf);
    hs_check_free(&r);
}

HS_TEST_MAIN(HS_CASE(exit_codes), HS_CASE(record_rules), HS_CASE(json_object), HS_CASE(junit_xml),
             HS_CASE(junit_file), HS_CASE(human_summary))
