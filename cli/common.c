/* cli/common.c: argument parsing and scene input shared by the verbs. */
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "scenes/gen.h"
#include "scenes/gltf.h"
#include "scenes/progress.h"

void cli_die(const cli_args *a, int code, const char *fmt, ...) {
    cli_steps_end();
    fprintf(stderr, "hiersah %s: ", a && a->verb ? a->verb : "");
    va_list ap;
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fputc('\n', stderr);
    exit(code);
}

int cli_code(int st) {
    switch (st) {
    case HS_OK: return CLI_OK;
    case HS_ERR_INPUT:
    case HS_ERR_IO:
    case HS_ERR_LIMIT: return CLI_USAGE;
    default: return CLI_INTERNAL;
    }
}

const char cli_quiet_help[] =
    "  --quiet            no progress on stderr (it is shown only when stderr is a\n"
    "                     terminal, never on stdout)\n";

int cli_quiet_opt(cli_args *a, int *quiet) {
    if (!cli_flag(a, "--quiet")) return 0;
    if (quiet) *quiet = 1;
    hs_prog_quiet_all(1);
    return 1;
}

static hs_prog steps_meter;
static int steps_on;
static char steps_phase[160];

void cli_steps_begin(const char *what, unsigned steps) {
    cli_steps_end();
    hs_prog_init_steps(&steps_meter, what, steps, 0);
    steps_on = 1;
}

void cli_phase(const char *fmt, ...) {
    if (!steps_on) return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(steps_phase, sizeof steps_phase, fmt, ap);
    va_end(ap);
    hs_prog_phase(&steps_meter, steps_phase);
}

void cli_steps_more(unsigned k) { steps_meter.total += k; }

void cli_steps_clear(void) {
    if (steps_on) hs_prog_clear(&steps_meter);
}

void cli_steps_end(void) {
    if (steps_on) hs_prog_end(&steps_meter);
    steps_on = 0;
}

int cli_opt(cli_args *a, const char *name, const char **val) {
    const char *s = a->argv[a->i];
    size_t n = strlen(name);
    if (strncmp(s, name, n) != 0) return 0;
    if (s[n] == '=') {
        *val = s + n + 1;
        a->i++;
        return 1;
    }
    if (s[n] != '\0') return 0;
    if (a->i + 1 >= a->argc) cli_die(a, CLI_USAGE, "option %s needs a value", name);
    *val = a->argv[a->i + 1];
    a->i += 2;
    return 1;
}

int cli_flag(cli_args *a, const char *name) {
    if (strcmp(a->argv[a->i], name) != 0) return 0;
    a->i++;
    return 1;
}

/* Whole numbers: decimal digits with an optional fraction and exponent
 * ("1.5e6", "2.5k") and a k/M/G suffix (10^3, 10^6, 10^9); the value must be
 * whole and is computed exactly in integers, never through a double (so
 * 18446744073709551615 is exact and 1e20 is "out of range", not rounded).
 * Hexadecimal ("0x10") and octal-looking forms ("010") are refused rather
 * than read in another base; so are signs, spaces, "inf" and "nan". */
static void uint_bad(const char *opt, const char *s, const char *why) {
    fprintf(stderr, "hiersah: %s: '%s' is not a whole number%s\n", opt, s, why);
    exit(CLI_USAGE);
}
static void uint_range(const char *opt, const char *s, unsigned long long lo,
                       unsigned long long hi) {
    fprintf(stderr, "hiersah: %s: '%s' is out of range [%llu, %llu]\n", opt, s, lo, hi);
    exit(CLI_USAGE);
}

unsigned long long cli_uint(const char *opt, const char *s, unsigned long long lo,
                            unsigned long long hi) {
    const char *p = s;
    int neg = 0;
    if (*p == '-') {
        neg = 1;
        p++;
    }
    if (p[0] == '0' && (p[1] == 'x' || p[1] == 'X'))
        uint_bad(opt, s, " (hexadecimal is not accepted; write it in decimal)");
    if (p[0] == '0' && p[1] >= '0' && p[1] <= '9')
        uint_bad(opt, s, " (a leading zero: octal-looking forms are not accepted)");
    /* Significant digits (leading zeros dropped) and their decimal exponent. */
    char dig[64];
    size_t nd = 0, seen = 0;
    long exp10 = 0;
    for (; *p >= '0' && *p <= '9'; p++, seen++) {
        if (nd == 0 && *p == '0') continue;
        if (nd == sizeof dig) uint_bad(opt, s, " (too many digits)");
        dig[nd++] = *p;
    }
    if (*p == '.') {
        for (p++; *p >= '0' && *p <= '9'; p++, seen++) {
            exp10--;
            if (nd == 0 && *p == '0') continue;
            if (nd == sizeof dig) uint_bad(opt, s, " (too many digits)");
            dig[nd++] = *p;
        }
    }
    if (!seen) uint_bad(opt, s, "");
    if (*p == 'e' || *p == 'E') {
        p++;
        int eneg = 0;
        if (*p == '+' || *p == '-') eneg = *p++ == '-';
        if (!(*p >= '0' && *p <= '9')) uint_bad(opt, s, "");
        long e = 0;
        for (; *p >= '0' && *p <= '9'; p++)
            if (e < 100000) e = e * 10 + (*p - '0');
        exp10 += eneg ? -e : e;
    }
    if (*p == 'k' || *p == 'K') {
        exp10 += 3;
        p++;
    } else if (*p == 'M' || *p == 'm') {
        exp10 += 6;
        p++;
    } else if (*p == 'G' || *p == 'g') {
        exp10 += 9;
        p++;
    }
    if (*p) uint_bad(opt, s, "");
    /* Drop trailing zero digits into the exponent; a negative exponent
     * left over means a fraction. */
    while (nd && dig[nd - 1] == '0') {
        nd--;
        exp10++;
    }
    if (nd && exp10 < 0) uint_bad(opt, s, "");
    unsigned long long u = 0;
    if (nd) {
        if ((long)nd + exp10 > 20) uint_range(opt, s, lo, hi);
        for (size_t k = 0; k < nd; k++) {
            unsigned d = (unsigned)(dig[k] - '0');
            if (u > (ULLONG_MAX - d) / 10) uint_range(opt, s, lo, hi);
            u = u * 10 + d;
        }
        for (long k = 0; k < exp10; k++) {
            if (u > ULLONG_MAX / 10) uint_range(opt, s, lo, hi);
            u *= 10;
        }
    }
    if ((neg && u) || u < lo || u > hi) uint_range(opt, s, lo, hi);
    return u;
}

double cli_double(const char *opt, const char *s, double lo, double hi) {
    char *end;
    double v = strtod(s, &end);
    if (end == s || *end || !isfinite(v)) {
        fprintf(stderr, "hiersah: %s: '%s' is not a number\n", opt, s);
        exit(CLI_USAGE);
    }
    if (v < lo || v > hi) {
        fprintf(stderr, "hiersah: %s: %g is out of range [%g, %g]\n", opt, v, lo, hi);
        exit(CLI_USAGE);
    }
    return v;
}

const char cli_scene_help[] =
    "scene (a file, or a generated family):\n"
    "  FILE               a .gltf or .glb file\n"
    "  --family F         generate family F instead (see `hiersah gen --help`)\n"
    "  --n N              requested triangles (family default if omitted)\n"
    "  --seed S           generator seed (default 1)\n"
    "  --occluded M       add M triangles sealed out of every view\n"
    "  --ecef             city family: raw Earth-centred coordinates\n"
    "  --frame T          anim family: frame T (time T / 30 s; default 0)\n"
    "  --mesh-group K     group each mesh's triangles in index order into\n"
    "                     hierarchy nodes of at most K (default 0: off)\n"
    "  --allow-uri-outside  let FILE's buffer uris name files outside its folder\n"
    "                     (absolute, '..', symbolic links; default: refused)\n"
    "  --max-memory B     memory budget of a FILE's load and hierarchy, bytes\n"
    "                     (default 4294967296; k/M/G suffixes are 10^3/6/9)\n"
    "  --max-instances N  mesh instances a FILE's node graph may expand to\n"
    "                     (default 67108864)\n";

int cli_scene_opt(cli_args *a, cli_scene_src *src) {
    const char *v;
    if (cli_opt(a, "--family", &v)) {
        src->family = v;
        return 1;
    }
    if (cli_opt(a, "--n", &v)) {
        src->n = cli_uint("--n", v, 1, HS_HIER_MAX_PRIMS);
        return 1;
    }
    if (cli_opt(a, "--seed", &v)) {
        src->seed = cli_uint("--seed", v, 0, UINT64_MAX);
        return 1;
    }
    if (cli_opt(a, "--occluded", &v)) {
        src->occluded = cli_uint("--occluded", v, 0, HS_HIER_MAX_PRIMS);
        return 1;
    }
    if (cli_flag(a, "--ecef")) {
        src->ecef = 1;
        return 1;
    }
    if (cli_opt(a, "--frame", &v)) {
        src->frame = (unsigned)cli_uint("--frame", v, 0, 1u << 30);
        return 1;
    }
    if (cli_flag(a, "--allow-uri-outside")) {
        src->allow_uri_outside = 1;
        return 1;
    }
    if (cli_opt(a, "--max-memory", &v)) {
        src->max_memory = cli_uint("--max-memory", v, 1, UINT64_MAX);
        return 1;
    }
    if (cli_opt(a, "--max-instances", &v)) {
        src->max_instances = cli_uint("--max-instances", v, 1, UINT64_MAX);
        return 1;
    }
    if (cli_opt(a, "--mesh-group", &v)) {
        src->mesh_group = (unsigned)cli_uint("--mesh-group", v, 0, 1u << 30);
        if (src->mesh_group == 1)
            cli_die(a, CLI_USAGE, "--mesh-group must be 0 (off) or at least 2");
        return 1;
    }
    return 0;
}

hs_scene *cli_scene_load(const cli_args *a, const cli_scene_src *src, hs_hier **h) {
    hs_err err = {{0}};
    hs_scene *s = NULL;
    hs_status st;
    const char *what;
    if (src->file && src->family) cli_die(a, CLI_USAGE, "give a FILE or --family, not both");
    if (src->file) {
        what = src->file;
        cli_phase("loading %s", src->file);
        hs_gltf_report rep;
        memset(&rep, 0, sizeof rep);
        hs_gltf_opts lo;
        hs_gltf_opts_default(&lo);
        lo.allow_uri_outside = src->allow_uri_outside;
        if (src->max_memory) lo.max_bytes = src->max_memory;
        if (src->max_instances) lo.max_instances = src->max_instances;
        st = hs_gltf_load_opts(src->file, &lo, &s, &rep, &err);
        if (st == HS_OK && (rep.skipped_primitives || rep.warnings)) cli_steps_clear();
        if (st == HS_OK && rep.skipped_primitives)
            fprintf(stderr,
                    "hiersah %s: %s: warning: skipped %u primitives that are not TRIANGLES\n",
                    a->verb, src->file, rep.skipped_primitives);
        if (st == HS_OK && rep.warnings)
            fprintf(stderr, "hiersah %s: %s: warning: %s%s\n", a->verb, src->file,
                    rep.first_warning, rep.warnings > 1 ? " (and more)" : "");
    } else if (src->family) {
        what = src->family;
        cli_phase("generating %s", src->family);
        hs_gen_params gp = {src->family, src->n, src->seed ? src->seed : 1, src->occluded,
                            src->ecef};
        st = hs_gen_frame(&gp, src->frame, &s, &err);
    } else {
        cli_die(a, CLI_USAGE, "no scene: give a FILE or --family F (see --help)");
    }
    if (st == HS_OK) st = hs_scene_validate(s, &err);
    if (st != HS_OK) {
        hs_scene_free(s);
        if (src->file) cli_die(a, cli_code(st), "%s: %s", what, err.msg);
        cli_die(a, cli_code(st), "%s", err.msg); /* gen messages name the family */
    }
    if (h) {
        cli_phase("hierarchy");
        hs_hier_opts ho = {src->mesh_group};
        st = hs_hier_from_scene(s, &ho, h, &err);
        if (st == HS_OK && (*h)->ntris == 0) {
            hs_hier_free(*h);
            st = hs_fail(&err, HS_ERR_INPUT, "the scene has no triangles");
        }
        if (st != HS_OK) {
            hs_scene_free(s);
            cli_die(a, cli_code(st), "%s: %s", what, err.msg);
        }
    }
    return s;
}
