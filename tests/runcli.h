/* tests/runcli.h: running the built hiersah (HS_HIERSAH_EXE) from a test:
 * captured stdout and stderr, exit status; private temporary folders;
 * reading files. For the tests of the grid verbs (sweep grid, merge,
 * pareto, report). */
#ifndef HS_TEST_RUNCLI_H
#define HS_TEST_RUNCLI_H

#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

static char rc_out[1 << 21], rc_err[1 << 16];

/* Runs the shell fragment cmd (with $H standing for hiersah's path, set
 * in the environment), capturing stdout and stderr; returns the exit
 * status, or -1. */
static inline int rc_sh(const char *cmd) {
    char full[8192], ef[128];
    snprintf(ef, sizeof ef, "/tmp/hs_rc_err_%ld", (long)getpid());
    snprintf(full, sizeof full, "H='%s'; export H; ( %s ) 2>%s", HS_HIERSAH_EXE, cmd, ef);
    FILE *p = popen(full, "r");
    if (!p) return -1;
    size_t n = fread(rc_out, 1, sizeof rc_out - 1, p);
    rc_out[n] = 0;
    int st = pclose(p);
    FILE *e = fopen(ef, "r");
    n = e ? fread(rc_err, 1, sizeof rc_err - 1, e) : 0;
    rc_err[n] = 0;
    if (e) fclose(e);
    remove(ef);
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

/* A fresh private folder under /tmp (removed by rc_rmdir). */
static inline const char *rc_tmpdir(const char *tag) {
    static char b[4][256];
    static int k;
    k = (k + 1) % 4;
    snprintf(b[k], sizeof b[k], "/tmp/hs_%s_XXXXXX", tag);
    if (!mkdtemp(b[k])) {
        perror("mkdtemp");
        exit(3);
    }
    return b[k];
}

static inline void rc_rmdir(const char *d) {
    char cmd[600];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", d);
    if (system(cmd) != 0) fprintf(stderr, "could not remove %s\n", d);
}

/* The whole file (NUL-terminated, malloc'd) or NULL. */
static inline char *rc_slurp(const char *path) {
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    size_t cap = 1 << 16, n = 0, k;
    char *b = malloc(cap);
    while (b && (k = fread(b + n, 1, cap - n - 1, f)) > 0) {
        n += k;
        if (n + 1 >= cap) b = realloc(b, cap *= 2);
    }
    fclose(f);
    if (b) b[n] = 0;
    return b;
}

static inline int rc_exists(const char *p) {
    struct stat st;
    return stat(p, &st) == 0;
}

static inline int rc_lines(const char *s) {
    int n = 0;
    for (; s && *s; s++) n += *s == '\n';
    return n;
}

#endif
