/* analysis/leanrun.c: spawning hiersah-lean and reading its timing lines
 * (the protocol is in leanrun.h). */
#define _POSIX_C_SOURCE 200809L
#include "leanrun.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <spawn.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

extern char **environ;

static const char lean_name[] = "hiersah-lean";

const char *hs_lean_path(void) {
    static char path[4096];
    ssize_t n = readlink("/proc/self/exe", path, sizeof path - sizeof lean_name);
    if (n <= 0) return NULL;
    path[n] = 0;
    char *slash = strrchr(path, '/');
    if (!slash || !strcmp(slash + 1, lean_name)) return NULL;
    strcpy(slash + 1, lean_name);
    return access(path, X_OK) == 0 ? path : NULL;
}

/* Reads fd to its end into a malloc'd NUL-terminated string. */
static hs_status read_all(int fd, char **out, hs_err *err) {
    size_t cap = 1 << 16, len = 0;
    char *buf = malloc(cap);
    if (!buf) return hs_fail(err, HS_ERR_NOMEM, "out of memory reading the lean program's output");
    for (;;) {
        if (len + 4096 > cap) {
            char *nb = realloc(buf, cap *= 2);
            if (!nb) {
                free(buf);
                return hs_fail(err, HS_ERR_NOMEM,
                               "out of memory reading the lean program's output");
            }
            buf = nb;
        }
        ssize_t k = read(fd, buf + len, cap - len - 1);
        if (k < 0 && errno == EINTR) continue;
        if (k <= 0) break;
        len += (size_t)k;
    }
    buf[len] = 0;
    *out = buf;
    return HS_OK;
}

hs_status hs_lean_run(const char *exe, char *const args[], char **out, hs_err *err) {
    *out = NULL;
    int nargs = 0;
    while (args[nargs]) nargs++;
    char **argv = calloc((size_t)nargs + 2, sizeof(char *));
    if (!argv) return hs_fail(err, HS_ERR_NOMEM, "out of memory");
    argv[0] = (char *)exe;
    for (int i = 0; i < nargs; i++) argv[i + 1] = args[i];
    int fd[2];
    if (pipe(fd) != 0) {
        free(argv);
        return hs_fail(err, HS_ERR_INTERNAL, "%s: cannot make a pipe: %s", exe, strerror(errno));
    }
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_adddup2(&fa, fd[1], 1);
    posix_spawn_file_actions_addclose(&fa, fd[0]);
    pid_t pid;
    int rc = posix_spawn(&pid, exe, &fa, NULL, argv, environ);
    posix_spawn_file_actions_destroy(&fa);
    close(fd[1]);
    free(argv);
    if (rc != 0) {
        close(fd[0]);
        return hs_fail(err, HS_ERR_INTERNAL, "%s: cannot run: %s", exe, strerror(rc));
    }
    char *buf = NULL;
    hs_status st = read_all(fd[0], &buf, err);
    close(fd[0]);
    int status = 0;
    while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    if (st != HS_OK) return st;
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
        free(buf);
        if (WIFEXITED(status))
            return hs_fail(err, HS_ERR_INTERNAL, "%s failed (exit status %d)", exe,
                           WEXITSTATUS(status));
        return hs_fail(err, HS_ERR_INTERNAL, "%s failed (status %d)", exe, status);
    }
    *out = buf;
    return HS_OK;
}

void hs_lean_emit(FILE *f, unsigned i, double build_s, double trace_s) {
    fprintf(f, "T %u %.9f %.9f\n", i, build_s, trace_s);
}

/* Parses a time at *s (a finite decimal >= 0); advances *s. */
static int parse_time(const char **s, double *v) {
    if (!isdigit((unsigned char)**s)) return 0;
    char *end;
    *v = strtod(*s, &end);
    if (end == *s || !isfinite(*v) || *v < 0) return 0;
    *s = end;
    return 1;
}

/* Parses one line [s, e) into (i, b, t); 0 if it is not a timing line. */
static int parse_line(const char *s, const char *e, unsigned long *i, double *b, double *t) {
    char tmp[128];
    if (e - s >= (ptrdiff_t)sizeof tmp) return 0;
    memcpy(tmp, s, (size_t)(e - s));
    tmp[e - s] = 0;
    const char *p = tmp;
    if (p[0] != 'T' || p[1] != ' ' || !isdigit((unsigned char)p[2])) return 0;
    p += 2;
    char *end;
    errno = 0;
    *i = strtoul(p, &end, 10);
    if (errno || *end != ' ') return 0;
    p = end + 1;
    if (!parse_time(&p, b) || *p != ' ') return 0;
    p++;
    if (!parse_time(&p, t) || *p) return 0;
    return 1;
}

hs_status hs_lean_parse(const char *out, unsigned m, double *build_s, double *trace_s,
                        hs_err *err) {
    unsigned char *seen = calloc(m ? m : 1, 1);
    if (!seen) return hs_fail(err, HS_ERR_NOMEM, "out of memory");
    hs_status st = HS_OK;
    unsigned got = 0, line = 0;
    const char *s = out;
    while (*s && st == HS_OK) {
        line++;
        const char *e = strchr(s, '\n');
        unsigned long i;
        double b, t;
        if (!e)
            st = hs_fail(err, HS_ERR_INPUT, "lean timing output, line %u: no end of line", line);
        else if (!parse_line(s, e, &i, &b, &t))
            st = hs_fail(err, HS_ERR_INPUT,
                         "lean timing output, line %u: not 'T <i> <build_s> <trace_s>'", line);
        else if (i >= m)
            st = hs_fail(err, HS_ERR_INPUT,
                         "lean timing output, line %u: cell %lu out of range [0, %u)", line, i, m);
        else if (seen[i])
            st = hs_fail(err, HS_ERR_INPUT, "lean timing output, line %u: cell %lu given twice",
                         line, i);
        else {
            seen[i] = 1;
            build_s[i] = b;
            trace_s[i] = t;
            got++;
            s = e + 1;
        }
    }
    free(seen);
    if (st == HS_OK && got != m)
        st = hs_fail(err, HS_ERR_INPUT, "lean timing output: %u of %u cells", got, m);
    return st;
}

hs_status hs_lean_times(const char *exe, char *const args[], unsigned m, double *build_s,
                        double *trace_s, hs_err *err) {
    char *out;
    hs_status st = hs_lean_run(exe, args, &out, err);
    if (st != HS_OK) return st;
    st = hs_lean_parse(out, m, build_s, trace_s, err);
    free(out);
    if (st == HS_ERR_INPUT) {
        hs_err_prefix(err, exe);
        st = HS_ERR_INTERNAL;
    }
    return st;
}
