/* cli/lean.c: spawning hiersah-lean. */
#define _POSIX_C_SOURCE 200809L
#include "lean.h"

#include <spawn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "builders/counters.h"

extern char **environ;

const char *cli_lean_path(void) {
#if HS_ENABLE_COUNTERS
    static char path[4096];
    ssize_t n = readlink("/proc/self/exe", path, sizeof path - 16);
    if (n <= 0) return NULL;
    path[n] = 0;
    char *slash = strrchr(path, '/');
    if (!slash) return NULL;
    strcpy(slash + 1, "hiersah-lean");
    return access(path, X_OK) == 0 ? path : NULL;
#else
    return NULL;
#endif
}

char *cli_lean_run(char *const args[]) {
    const char *exe = cli_lean_path();
    if (!exe) return NULL;
    int nargs = 0;
    while (args[nargs]) nargs++;
    char **argv = calloc((size_t)nargs + 2, sizeof(char *));
    if (!argv) return NULL;
    argv[0] = (char *)exe;
    for (int i = 0; i < nargs; i++) argv[i + 1] = args[i];
    int fd[2];
    if (pipe(fd) != 0) { free(argv); return NULL; }
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_adddup2(&fa, fd[1], 1);
    posix_spawn_file_actions_addclose(&fa, fd[0]);
    pid_t pid;
    int rc = posix_spawn(&pid, exe, &fa, NULL, argv, environ);
    posix_spawn_file_actions_destroy(&fa);
    close(fd[1]);
    free(argv);
    if (rc != 0) { close(fd[0]); return NULL; }
    size_t cap = 1 << 16, len = 0;
    char *buf = malloc(cap);
    for (;;) {
        if (!buf) break;
        if (len + 4096 > cap) {
            char *nb = realloc(buf, cap *= 2);
            if (!nb) { free(buf); buf = NULL; break; }
            buf = nb;
        }
        ssize_t k = read(fd[0], buf + len, cap - len - 1);
        if (k <= 0) break;
        len += (size_t)k;
    }
    close(fd[0]);
    int status = 0;
    waitpid(pid, &status, 0);
    if (!buf || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
        fprintf(stderr, "hiersah: %s failed (status %d)\n", exe, status);
        free(buf);
        return NULL;
    }
    buf[len] = 0;
    return buf;
}
