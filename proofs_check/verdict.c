/* proofs_check/verdict.c: check result records and their human, JSON and
 * JUnit XML outputs (see verdict.h). */
#include "verdict.h"
#include "analysis/json_out.h"

#include <inttypes.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

/* ==== verdicts ======================================================== */

static const char *const verdict_keys[4] = {"holds", "fails", "bad_input", "assumptions_not_met"};
static const char *const verdict_words[4] = {"HOLDS", "FAILS", "BAD INPUT",
                                             "ASSUMPTIONS NOT MET (claim not tested)"};

const char *hs_verdict_key(hs_verdict v) { return (unsigned)v < 4 ? verdict_keys[v] : "unknown"; }

int hs_verdict_exit(hs_verdict v) {
    switch (v) {
    case HS_VERDICT_HOLDS: return 0;
    case HS_VERDICT_FAILS: return 1;
    case HS_VERDICT_BAD_INPUT: return 2;
    case HS_VERDICT_ASSUMPTIONS_NOT_MET: return 3;
    }
    return 2;
}

static int rank(hs_verdict v) {
    switch (v) {
    case HS_VERDICT_HOLDS: return 0;
    case HS_VERDICT_ASSUMPTIONS_NOT_MET: return 1;
    case HS_VERDICT_FAILS: return 2;
    default: return 3;
    }
}

hs_verdict hs_verdict_worst(const hs_verdict *v, size_t n) {
    hs_verdict w = HS_VERDICT_HOLDS;
    for (size_t i = 0; i < n; i++)
        if (rank(v[i]) > rank(w)) w = (unsigned)v[i] < 4 ? v[i] : HS_VERDICT_BAD_INPUT;
    return w;
}

/* ==== the record ====================================================== */

int hs_snake_case(const char *s) {
    if (!s || !(*s >= 'a' && *s <= 'z')) return 0;
    for (; *s; s++)
        if (!((*s >= 'a' && *s <= 'z') || (*s >= '0' && *s <= '9') || *s == '_')) return 0;
    return 1;
}

#if defined(__GNUC__)
__attribute__((format(printf, 1, 0)))
#endif
static char *
vfmt(const char *fmt, va_list ap) {
    va_list aq;
    va_copy(aq, ap);
    int len = vsnprintf(NULL, 0, fmt, aq);
    va_end(aq);
    if (len < 0) return NULL;
    char *s = hs_trymalloc((size_t)len + 1);
    if (s) vsnprintf(s, (size_t)len + 1, fmt, ap);
    return s;
}

hs_status hs_check_init(hs_check_result *r, const char *claim, const char *title,
                        const char *section, hs_err *err) {
    memset(r, 0, sizeof *r);
    r->bound_value = NAN;
    r->seconds = NAN;
    r->verdict = HS_VERDICT_BAD_INPUT;
    if (!hs_snake_case(claim))
        return hs_fail(err, HS_ERR_INPUT, "check: claim name '%s' is not snake_case",
                       claim ? claim : "(null)");
    if (!title || !*title || !section || !*section)
        return hs_fail(err, HS_ERR_INPUT, "check %s: title and section must not be empty", claim);
    r->claim = hs_strdup(claim);
    r->title = hs_strdup(title);
    r->section = hs_strdup(section);
    if (!r->claim || !r->title || !r->section) {
        hs_check_free(r);
        return hs_fail(err, HS_ERR_NOMEM, "out of memory (check result)");
    }
    return HS_OK;
}

void hs_check_free(hs_check_result *r) {
    if (!r) return;
    hs_free(r->claim);
    hs_free(r->title);
    hs_free(r->section);
    hs_free(r->input);
    hs_free(r->bound);
    hs_free(r->reason);
    for (size_t i = 0; i < r->nvalues; i++) {
        hs_free(r->values[i].name);
        hs_free(r->values[i].unit);
        hs_free(r->values[i].str);
    }
    hs_free(r->values);
    memset(r, 0, sizeof *r);
    r->bound_value = NAN;
    r->seconds = NAN;
}

hs_status hs_check_set_input(hs_check_result *r, const char *input, hs_err *err) {
    char *s = input ? hs_strdup(input) : NULL;
    if (input && !s) return hs_fail(err, HS_ERR_NOMEM, "out of memory (check result)");
    hs_free(r->input);
    r->input = s;
    return HS_OK;
}

hs_status hs_check_set_bound(hs_check_result *r, double value, hs_err *err, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    char *s = vfmt(fmt, ap);
    va_end(ap);
    if (!s) return hs_fail(err, HS_ERR_NOMEM, "out of memory (check result)");
    hs_free(r->bound);
    r->bound = s;
    r->bound_value = value;
    return HS_OK;
}

hs_status hs_check_set_verdict(hs_check_result *r, hs_verdict v, hs_err *err, const char *fmt,
                               ...) {
    if ((unsigned)v > 3)
        return hs_fail(err, HS_ERR_INPUT, "check %s: unknown verdict %d", r->claim ? r->claim : "?",
                       (int)v);
    va_list ap;
    va_start(ap, fmt);
    char *s = vfmt(fmt, ap);
    va_end(ap);
    if (!s) return hs_fail(err, HS_ERR_NOMEM, "out of memory (check result)");
    hs_free(r->reason);
    r->reason = s;
    r->verdict = v;
    r->verdict_set = 1;
    return HS_OK;
}

const hs_check_value *hs_check_find(const hs_check_result *r, const char *name) {
    for (size_t i = 0; i < r->nvalues; i++)
        if (strcmp(r->values[i].name, name) == 0) return &r->values[i];
    return NULL;
}

static hs_status add(hs_check_result *r, const char *name, const char *unit, hs_check_value **out,
                     hs_err *err) {
    if (!hs_snake_case(name))
        return hs_fail(err, HS_ERR_INPUT, "check %s: value name '%s' is not snake_case",
                       r->claim ? r->claim : "?", name ? name : "(null)");
    if (hs_check_find(r, name))
        return hs_fail(err, HS_ERR_INPUT, "check %s: value '%s' added twice",
                       r->claim ? r->claim : "?", name);
    if (r->nvalues == r->cap) {
        size_t nc = r->cap ? 2 * r->cap : 8;
        hs_check_value *nv = hs_tryrealloc(r->values, nc * sizeof *nv);
        if (!nv) return hs_fail(err, HS_ERR_NOMEM, "out of memory (check result)");
        r->values = nv;
        r->cap = nc;
    }
    hs_check_value *v = &r->values[r->nvalues];
    memset(v, 0, sizeof *v);
    v->name = hs_strdup(name);
    v->unit = unit ? hs_strdup(unit) : NULL;
    if (!v->name || (unit && !v->unit)) {
        hs_free(v->name);
        hs_free(v->unit);
        return hs_fail(err, HS_ERR_NOMEM, "out of memory (check result)");
    }
    r->nvalues++;
    *out = v;
    return HS_OK;
}

hs_status hs_check_add_num(hs_check_result *r, const char *name, double x, const char *unit,
                           hs_err *err) {
    hs_check_value *v;
    hs_status st = add(r, name, unit, &v, err);
    if (st != HS_OK) return st;
    v->kind = HS_VALUE_NUM;
    v->num = x;
    return HS_OK;
}

hs_status hs_check_add_int(hs_check_result *r, const char *name, int64_t x, const char *unit,
                           hs_err *err) {
    hs_check_value *v;
    hs_status st = add(r, name, unit, &v, err);
    if (st != HS_OK) return st;
    v->kind = HS_VALUE_INT;
    v->i = x;
    return HS_OK;
}

hs_status hs_check_add_bool(hs_check_result *r, const char *name, int x, hs_err *err) {
    hs_check_value *v;
    hs_status st = add(r, name, NULL, &v, err);
    if (st != HS_OK) return st;
    v->kind = HS_VALUE_BOOL;
    v->b = x != 0;
    return HS_OK;
}

hs_status hs_check_add_str(hs_check_result *r, const char *name, const char *x, hs_err *err) {
    char *s = hs_strdup(x ? x : "");
    if (!s) return hs_fail(err, HS_ERR_NOMEM, "out of memory (check result)");
    hs_check_value *v;
    hs_status st = add(r, name, NULL, &v, err);
    if (st != HS_OK) {
        hs_free(s);
        return st;
    }
    v->kind = HS_VALUE_STR;
    v->str = s;
    return HS_OK;
}

/* ==== human summary =================================================== */

static hs_verdict verdict_of(const hs_check_result *r) {
    return r->verdict_set ? r->verdict : HS_VERDICT_BAD_INPUT;
}

static void value_text(const hs_check_value *v, FILE *f) {
    switch (v->kind) {
    case HS_VALUE_NUM: fprintf(f, "%.6g", v->num); break;
    case HS_VALUE_INT: fprintf(f, "%" PRId64, v->i); break;
    case HS_VALUE_BOOL: fputs(v->b ? "yes" : "no", f); break;
    case HS_VALUE_STR: fputs(v->str, f); break;
    }
    if (v->unit) fprintf(f, " %s", v->unit);
}

void hs_check_print(const hs_check_result *r, FILE *f) {
    hs_verdict v = verdict_of(r);
    fprintf(f, "claim    %s: %s\n", r->claim ? r->claim : "?", r->title ? r->title : "");
    fprintf(f, "section  %s\n", r->section ? r->section : "");
    if (r->input) fprintf(f, "input    %s\n", r->input);
    for (size_t i = 0; i < r->nvalues; i++) {
        fprintf(f, "  %-28s ", r->values[i].name);
        value_text(&r->values[i], f);
        fputc('\n', f);
    }
    if (r->bound) fprintf(f, "bound    %s\n", r->bound);
    fprintf(f, "verdict  %s (exit %d)%s%s\n", verdict_words[v], hs_verdict_exit(v),
            r->reason ? ": " : "",
            r->reason ? r->reason : (r->verdict_set ? "" : ": no verdict was set"));
}

/* ==== JSON ============================================================ */

void hs_check_json(const hs_check_result *r, FILE *f) {
    hs_verdict v = verdict_of(r);
    fputs("{\"schema\":", f);
    hs_json_str_or_null(f, HS_CHECK_SCHEMA);
    fputs(",\"claim\":", f);
    hs_json_str_or_null(f, r->claim);
    fputs(",\"title\":", f);
    hs_json_str_or_null(f, r->title);
    fputs(",\"section\":", f);
    hs_json_str_or_null(f, r->section);
    fputs(",\"input\":", f);
    hs_json_str_or_null(f, r->input);
    fputs(",\"verdict\":", f);
    hs_json_str_or_null(f, hs_verdict_key(v));
    fprintf(f, ",\"holds\":%s,\"tested\":%s,\"exit_code\":%d",
            v == HS_VERDICT_HOLDS ? "true" : "false",
            v == HS_VERDICT_HOLDS || v == HS_VERDICT_FAILS ? "true" : "false", hs_verdict_exit(v));
    fputs(",\"reason\":", f);
    hs_json_str_or_null(f, r->reason ? r->reason : (r->verdict_set ? "" : "no verdict was set"));
    fputs(",\"bound\":", f);
    hs_json_str_or_null(f, r->bound);
    fputs(",\"bound_value\":", f);
    hs_json_num(f, r->bound_value);
    fputs(",\"measured\":{", f);
    for (size_t i = 0; i < r->nvalues; i++) {
        const hs_check_value *x = &r->values[i];
        if (i) fputc(',', f);
        hs_json_str_or_null(f, x->name);
        fputc(':', f);
        switch (x->kind) {
        case HS_VALUE_NUM: hs_json_num(f, x->num); break;
        case HS_VALUE_INT: fprintf(f, "%" PRId64, x->i); break;
        case HS_VALUE_BOOL: fputs(x->b ? "true" : "false", f); break;
        case HS_VALUE_STR: hs_json_str_or_null(f, x->str); break;
        }
    }
    fputs("},\"units\":{", f);
    int first = 1;
    for (size_t i = 0; i < r->nvalues; i++) {
        if (!r->values[i].unit) continue;
        if (!first) fputc(',', f);
        first = 0;
        hs_json_str_or_null(f, r->values[i].name);
        fputc(':', f);
        hs_json_str_or_null(f, r->values[i].unit);
    }
    fputs("},\"seconds\":", f);
    hs_json_num(f, r->seconds);
    fputs("}\n", f);
}

/* ==== JUnit XML ======================================================= */

/* Escapes s for XML text and attribute values; control characters other
 * than tab and newline (which XML 1.0 cannot carry) become '?'; in
 * attributes tab and newline are written as character references. */
static void xesc(FILE *f, const char *s, int attr) {
    if (!s) return;
    for (const unsigned char *p = (const unsigned char *)s; *p; p++) {
        switch (*p) {
        case '&': fputs("&amp;", f); break;
        case '<': fputs("&lt;", f); break;
        case '>': fputs("&gt;", f); break;
        case '"': fputs("&quot;", f); break;
        case '\'': fputs("&apos;", f); break;
        case '\n': fputs(attr ? "&#10;" : "\n", f); break;
        case '\t': fputs(attr ? "&#9;" : "\t", f); break;
        default:
            if (*p < 0x20 || *p == 0x7f)
                fputc('?', f);
            else
                fputc(*p, f);
        }
    }
}

/* The human summary's lines, escaped for XML text. */
static void junit_details(const hs_check_result *r, FILE *f) {
    char line[64];
    fputs("claim ", f);
    xesc(f, r->claim, 0);
    fputs(": ", f);
    xesc(f, r->title, 0);
    fputs("\nsection ", f);
    xesc(f, r->section, 0);
    if (r->input) {
        fputs("\ninput ", f);
        xesc(f, r->input, 0);
    }
    for (size_t i = 0; i < r->nvalues; i++) {
        const hs_check_value *v = &r->values[i];
        fputs("\n  ", f);
        xesc(f, v->name, 0);
        fputc(' ', f);
        switch (v->kind) {
        case HS_VALUE_NUM: snprintf(line, sizeof line, "%.6g", v->num); break;
        case HS_VALUE_INT: snprintf(line, sizeof line, "%" PRId64, v->i); break;
        case HS_VALUE_BOOL: snprintf(line, sizeof line, "%s", v->b ? "yes" : "no"); break;
        case HS_VALUE_STR:
            line[0] = 0;
            xesc(f, v->str, 0);
            break;
        }
        fputs(line, f);
        if (v->unit) {
            fputc(' ', f);
            xesc(f, v->unit, 0);
        }
    }
    if (r->bound) {
        fputs("\nbound ", f);
        xesc(f, r->bound, 0);
    }
    hs_verdict v = verdict_of(r);
    fprintf(f, "\nverdict %s (exit %d): ", verdict_words[v], hs_verdict_exit(v));
    xesc(f, r->reason ? r->reason : (r->verdict_set ? "" : "no verdict was set"), 0);
    fputc('\n', f);
}

void hs_check_junit(const hs_check_result *const *r, size_t n, const char *suite, FILE *f) {
    size_t fails = 0, errors = 0, skipped = 0;
    double total = 0;
    int timed = 0;
    for (size_t i = 0; i < n; i++) {
        hs_verdict v = verdict_of(r[i]);
        fails += v == HS_VERDICT_FAILS;
        errors += v == HS_VERDICT_BAD_INPUT;
        skipped += v == HS_VERDICT_ASSUMPTIONS_NOT_MET;
        if (isfinite(r[i]->seconds)) {
            total += r[i]->seconds;
            timed = 1;
        }
    }
    fputs("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuite name=\"", f);
    xesc(f, suite ? suite : "hiersah check", 1);
    fprintf(f, "\" tests=\"%zu\" failures=\"%zu\" errors=\"%zu\" skipped=\"%zu\"", n, fails, errors,
            skipped);
    if (timed) fprintf(f, " time=\"%.3f\"", total);
    fputs(">\n", f);
    for (size_t i = 0; i < n; i++) {
        const hs_check_result *x = r[i];
        hs_verdict v = verdict_of(x);
        fputs("  <testcase classname=\"hiersah.check\" name=\"", f);
        xesc(f, x->claim ? x->claim : "?", 1);
        fputc('"', f);
        if (isfinite(x->seconds)) fprintf(f, " time=\"%.3f\"", x->seconds);
        fputs(">\n", f);
        const char *reason = x->reason ? x->reason : (x->verdict_set ? "" : "no verdict was set");
        if (v == HS_VERDICT_FAILS || v == HS_VERDICT_BAD_INPUT) {
            fprintf(f, "    <%s type=\"%s\" message=\"",
                    v == HS_VERDICT_FAILS ? "failure" : "error", hs_verdict_key(v));
            xesc(f, reason, 1);
            fputs("\">", f);
            junit_details(x, f);
            fprintf(f, "</%s>\n", v == HS_VERDICT_FAILS ? "failure" : "error");
        } else if (v == HS_VERDICT_ASSUMPTIONS_NOT_MET) {
            fputs("    <skipped message=\"assumptions not met, claim not tested: ", f);
            xesc(f, reason, 1);
            fputs("\"/>\n", f);
        }
        fputs("    <system-out>", f);
        junit_details(x, f);
        fputs("</system-out>\n  </testcase>\n", f);
    }
    fputs("</testsuite>\n", f);
}

hs_status hs_check_junit_write(const hs_check_result *const *r, size_t n, const char *suite,
                               const char *path, hs_err *err) {
    FILE *f = fopen(path, "wb");
    if (!f) return hs_fail(err, HS_ERR_IO, "%s: cannot write the JUnit report", path);
    hs_check_junit(r, n, suite, f);
    int bad = ferror(f);
    if (fclose(f) != 0 || bad) {
        remove(path);
        return hs_fail(err, HS_ERR_IO, "%s: error while writing the JUnit report", path);
    }
    return HS_OK;
}
