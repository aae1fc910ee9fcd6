/* cli/main.c: the `hiersah` command: dispatch to verbs. */
#include <stdio.h>
#include <string.h>

#include "builders/accel.h"
#include "cli.h"
#include "gridopts.h"

typedef struct verb {
    const char *name;
    int (*fn)(int argc, char **argv);
    const char *summary;
} verb;

static const verb verbs[] = {
    {"gen", cmd_gen, "generate a scene family and write it as glTF"},
    {"info", cmd_info, "print a scene's statistics and its input hierarchy"},
    {"build", cmd_build, "build a k-d tree or BVH: time, work counters, C_SAM, q"},
    {"trace", cmd_trace, "build and trace a view: rays/s, hits, cost per ray, v"},
    {"render", cmd_render, "write a shaded image or a traversal-cost heatmap"},
    {"table1", cmd_table1, "the paper's Table 1: lazy x scan x hier on near and far views"},
    {"sweep", cmd_sweep,
     "Figure 5 (sweep n), Figure 6 (sweep v), or a resumable grid of configurations"},
    {"pareto", cmd_pareto, "build time and work against C_SAM and ray-cost error; Pareto fronts"},
    {"merge", cmd_merge, "join sweep/pareto record files (JSON lines) by configuration key"},
    {"report", cmd_report, "one self-contained HTML page (and Markdown) of a results folder"},
    {"audit", cmd_audit, "the input scene graph's quality report and verdict (exit 1: bad)"},
    {"check", cmd_check,
     "check kd (exact leaf contents, first hits), linear (Obs. 2), lazy (Obs. 3)"},
    {"anim", cmd_anim, "an animation's frames: scratch, refit and temporal builds side by side"},
    {"bench", cmd_bench,
     "every builder side by side: lean build time, work, C_SAM, rays/s; Embree"},
    {"robust", cmd_robust, "the hard-case suite: every builder against the exact oracle"},
};

static void usage(FILE *f) {
    fprintf(f, "usage: hiersah VERB [options]   (hiersah VERB --help for a verb)\n"
               "\n"
               "hiersah builds SAH k-d trees and BVHs from scene hierarchies,\n"
               "eagerly and lazily, counts the work of every build, and checks the\n"
               "claims of Hunt, Mark & Fussell 2007 on real and generated\n"
               "scenes.\n\nverbs:\n");
    for (size_t i = 0; i < sizeof verbs / sizeof verbs[0]; i++)
        fprintf(f, "  %-10s %s\n", verbs[i].name, verbs[i].summary);
    static const char *const st[2][2] = {{"kd", "--kd M"}, {"bvh", "--bvh M"}};
    for (int k = 0; k < 2; k++) {
        fprintf(f, "\n%s builders (%s):\n", st[k][0], st[k][1]);
        for (size_t i = 0; i < hs_accel_builder_count(); i++) {
            const hs_accel_builder *b = hs_accel_builder_at(i);
            if (!strcmp(b->structure, st[k][0])) fprintf(f, "  %-12s %s\n", b->name, b->help);
        }
    }
    fprintf(f, "\n  --help     this text\n  --version  print the version\n"
               "\nexit status: 0 ok, 1 a checked claim failed, 2 bad input or "
               "usage, 3 internal error\n");
}

int main(int argc, char **argv) {
    if (argc < 2) {
        usage(stderr);
        return CLI_USAGE;
    }
    if (!strcmp(argv[1], "--help") || !strcmp(argv[1], "-h") || !strcmp(argv[1], "help")) {
        usage(stdout);
        return CLI_OK;
    }
    if (!strcmp(argv[1], "--version")) {
        printf("hiersah %s\n", HS_VERSION);
        return CLI_OK;
    }
    for (size_t i = 0; i < sizeof verbs / sizeof verbs[0]; i++)
        if (!strcmp(argv[1], verbs[i].name)) return verbs[i].fn(argc - 1, argv + 1);
    fprintf(stderr, "hiersah: unknown verb '%s'\n", argv[1]);
    usage(stderr);
    return CLI_USAGE;
}
