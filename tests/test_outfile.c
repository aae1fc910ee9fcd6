/* tests/test_outfile.c: scenes/outfile.h, the safe output path. Each output
 * kind (regular file, absent, character device, FIFO, "-", symlink,
 * directory and other refused kinds), the umask mode, no temporary file
 * left by a failure or a SIGTERM, and the CLI on /dev/null and a FIFO. */
#define _XOPEN_SOURCE 700
#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <dirent.h>
#include <time.h>
#include <unistd.h>

#include "check.h"
#include "scenes/outfile.h"

static char g_dir[256];

static void cleanup(void) {
    char cmd[600];
    if (g_dir[0]) {
        snprintf(cmd, sizeof cmd, "rm -rf '%s'", g_dir);
        if (system(cmd) != 0) fprintf(stderr, "could not remove %s\n", g_dir);
    }
}

/* A fresh private folder per case, removed at exit. */
static const char *dir(void) {
    if (!g_dir[0]) {
        snprintf(g_dir, sizeof g_dir, "/tmp/hs_outfile_%ld_XXXXXX", (long)getpid());
        if (!mkdtemp(g_dir)) {
            perror("mkdtemp");
            exit(1);
        }
        atexit(cleanup);
    }
    return g_dir;
}
static const char *tp(const char *name) {
    static char b[4][512];
    static int k;
    k = (k + 1) % 4;
    snprintf(b[k], sizeof b[k], "%s/%s", dir(), name);
    return b[k];
}

/* Number of entries in the test folder whose name contains ".tmp.". */
static int leftovers(void) {
    DIR *d = opendir(dir());
    if (!d) return -1;
    int n = 0;
    struct dirent *e;
    while ((e = readdir(d)))
        if (strstr(e->d_name, ".tmp.")) n++;
    closedir(d);
    return n;
}

static int read_all(const char *path, char *buf, size_t cap) {
    FILE *f = fopen(path, "rb");
    if (!f) return -1;
    size_t n = fread(buf, 1, cap - 1, f);
    buf[n] = 0;
    fclose(f);
    return (int)n;
}

static int write_all(const char *path, const char *s) {
    FILE *f = fopen(path, "wb");
    if (!f) return 0;
    fputs(s, f);
    return fclose(f) == 0;
}

static hs_status put(const char *path, const char *text, hs_err *err) {
    hs_outfile o;
    hs_status st = hs_outfile_open(&o, path, err);
    if (st != HS_OK) return st;
    fputs(text, o.fp);
    return hs_outfile_commit(&o, err);
}

/* ==== regular files ==================================================== */

static void regular_replaced(void) {
    hs_err err;
    const char *p = tp("a.txt");
    CHECK(write_all(p, "old contents\n"));
    CHECK(chmod(p, 0600) == 0);
    struct stat before;
    CHECK(stat(p, &before) == 0);
    mode_t old = umask(022);
    hs_outfile o;
    CHECK_OK(hs_outfile_open(&o, p, &err), &err);
    CHECK(o.kind == HS_OUTFILE_REGULAR && o.tmp && strstr(o.tmp, ".tmp."));
    fputs("new", o.fp);
    /* Until commit the old file is intact and the temporary file exists. */
    char buf[256];
    CHECK(read_all(p, buf, sizeof buf) > 0 && strcmp(buf, "old contents\n") == 0);
    CHECK(leftovers() == 1);
    CHECK(hs_tempreg_live() == 1);
    CHECK_OK(hs_outfile_commit(&o, &err), &err);
    CHECK(read_all(p, buf, sizeof buf) == 3 && strcmp(buf, "new") == 0);
    struct stat after;
    CHECK(stat(p, &after) == 0 && S_ISREG(after.st_mode));
    /* Replaced (a new inode) with the umask's mode, not the old 0600. */
    CHECK_MSG((after.st_mode & 07777) == 0644, "mode %o", (unsigned)(after.st_mode & 07777));
    CHECK(after.st_ino != before.st_ino);
    CHECK(leftovers() == 0 && hs_tempreg_live() == 0);
    /* Another umask, a new name. */
    umask(077);
    CHECK_OK(put(tp("b.txt"), "x", &err), &err);
    CHECK(stat(tp("b.txt"), &after) == 0 && (after.st_mode & 07777) == 0600);
    umask(0);
    CHECK_OK(put(tp("c.txt"), "x", &err), &err);
    CHECK(stat(tp("c.txt"), &after) == 0 && (after.st_mode & 07777) == 0666);
    umask(old);
}

static void abort_removes_temp(void) {
    hs_err err;
    const char *p = tp("keep.txt");
    CHECK(write_all(p, "keep"));
    hs_outfile o;
    CHECK_OK(hs_outfile_open(&o, p, &err), &err);
    fputs("partial", o.fp);
    CHECK(leftovers() == 1);
    hs_outfile_abort(&o);
    CHECK(leftovers() == 0 && hs_tempreg_live() == 0);
    char buf[64];
    CHECK(read_all(p, buf, sizeof buf) == 4 && strcmp(buf, "keep") == 0);
    /* A second abort and an abort of a zeroed object are harmless. */
    hs_outfile_abort(&o);
    hs_outfile z;
    memset(&z, 0, sizeof z);
    hs_outfile_abort(&z);
    /* Absent name: nothing appears after an abort. */
    CHECK_OK(hs_outfile_open(&o, tp("never.txt"), &err), &err);
    hs_outfile_abort(&o);
    struct stat st;
    CHECK(stat(tp("never.txt"), &st) != 0 && errno == ENOENT);
    /* Missing folder: a clear error, nothing registered. */
    CHECK(hs_outfile_open(&o, tp("no/such/dir/x"), &err) == HS_ERR_IO);
    CHECK_MSG(strstr(err.msg, "no/such/dir/x") && strstr(err.msg, "cannot create"), "%s", err.msg);
    CHECK(hs_tempreg_live() == 0 && o.fp == NULL);
}

static void readonly_refused(void) {
    if (geteuid() == 0) {
        printf("  running as root: access(W_OK) always succeeds; case not meaningful\n");
        exit(77);
    }
    hs_err err;
    const char *p = tp("ro.txt");
    CHECK(write_all(p, "ro"));
    CHECK(chmod(p, 0444) == 0);
    CHECK(put(p, "x", &err) == HS_ERR_IO);
    CHECK_MSG(strstr(err.msg, "ro.txt") && strstr(err.msg, "cannot replace"), "%s", err.msg);
    char buf[16];
    CHECK(read_all(p, buf, sizeof buf) == 2);
    CHECK(leftovers() == 0);
}

/* ==== write-through kinds ============================================== */

static void devnull_written_through(void) {
    hs_err err;
    hs_outfile o;
    CHECK_OK(hs_outfile_open(&o, "/dev/null", &err), &err);
    CHECK(o.kind == HS_OUTFILE_STREAM && o.tmp == NULL && o.slot == -1);
    for (int i = 0; i < 10000; i++) fputs("0123456789abcdef", o.fp);
    CHECK_OK(hs_outfile_commit(&o, &err), &err);
    struct stat st;
    CHECK(stat("/dev/null", &st) == 0 && S_ISCHR(st.st_mode));
    /* No temporary file was made in /dev. */
    DIR *d = opendir("/dev");
    CHECK(d);
    struct dirent *e;
    char mine[64];
    snprintf(mine, sizeof mine, "null.tmp.%ld.", (long)getpid());
    int found = 0;
    while ((e = readdir(d)))
        if (strncmp(e->d_name, mine, strlen(mine)) == 0) found = 1;
    closedir(d);
    CHECK(!found);
}

static void devfull_reports_error(void) {
    struct stat st;
    if (stat("/dev/full", &st) != 0 || !S_ISCHR(st.st_mode)) {
        printf("  no /dev/full here\n");
        exit(77);
    }
    hs_err err;
    hs_outfile o;
    CHECK_OK(hs_outfile_open(&o, "/dev/full", &err), &err);
    for (int i = 0; i < 1000; i++) fputs("0123456789abcdef", o.fp);
    CHECK(hs_outfile_commit(&o, &err) == HS_ERR_IO);
    CHECK_MSG(strstr(err.msg, "/dev/full") && strstr(err.msg, "No space"), "%s", err.msg);
    CHECK(stat("/dev/full", &st) == 0 && S_ISCHR(st.st_mode));
}

static void fifo_written_through(void) {
    const char *p = tp("pipe");
    CHECK(mkfifo(p, 0600) == 0);
    /* A child reads the FIFO to the end and reports the byte count and a
     * checksum through its exit status. */
    pid_t pid = fork();
    CHECK(pid >= 0);
    if (pid == 0) {
        int fd = open(p, O_RDONLY);
        if (fd < 0) _exit(101);
        unsigned long sum = 0, n = 0;
        unsigned char buf[4096];
        ssize_t r;
        while ((r = read(fd, buf, sizeof buf)) > 0)
            for (ssize_t i = 0; i < r; i++) sum += buf[i], n++;
        close(fd);
        _exit(n == 200000 && sum == 200000ul * 'z' ? 0 : 102);
    }
    hs_err err;
    hs_outfile o;
    CHECK_OK(hs_outfile_open(&o, p, &err), &err);
    CHECK(o.kind == HS_OUTFILE_STREAM && o.tmp == NULL);
    for (int i = 0; i < 200000; i++) fputc('z', o.fp);
    CHECK_OK(hs_outfile_commit(&o, &err), &err);
    int st = 0;
    CHECK(waitpid(pid, &st, 0) == pid);
    CHECK_MSG(WIFEXITED(st) && WEXITSTATUS(st) == 0, "reader status %d", st);
    struct stat sb;
    CHECK(lstat(p, &sb) == 0 && S_ISFIFO(sb.st_mode));
    CHECK(leftovers() == 0);
}

static void dash_is_stdout(void) {
    /* Redirect stdout to a file for the duration of the write. */
    const char *p = tp("stdout.txt");
    fflush(stdout);
    int saved = dup(1);
    int fd = open(p, O_WRONLY | O_CREAT | O_TRUNC, 0600);
    CHECK(saved >= 0 && fd >= 0);
    dup2(fd, 1);
    close(fd);
    hs_err err;
    hs_outfile o;
    hs_status st = hs_outfile_open(&o, "-", &err);
    int kind_ok = st == HS_OK && o.kind == HS_OUTFILE_STDOUT && o.fp == stdout && !o.tmp;
    if (st == HS_OK) {
        fputs("to stdout\n", o.fp);
        st = hs_outfile_commit(&o, &err);
    }
    fflush(stdout);
    dup2(saved, 1);
    close(saved);
    CHECK_MSG(st == HS_OK && kind_ok, "%s", err.msg);
    char buf[64];
    CHECK(read_all(p, buf, sizeof buf) == 10 && strcmp(buf, "to stdout\n") == 0);
    /* stdout stays usable. */
    CHECK(fputs("", stdout) >= 0 && !ferror(stdout));
}

/* ==== symlinks and refused kinds ======================================= */

static void symlink_followed(void) {
    hs_err err;
    CHECK(mkdir(tp("real"), 0700) == 0);
    const char *target = tp("real/t.txt");
    CHECK(write_all(target, "old"));
    CHECK(symlink("real/t.txt", tp("link.txt")) == 0);
    CHECK_OK(put(tp("link.txt"), "through the link", &err), &err);
    struct stat st;
    CHECK(lstat(tp("link.txt"), &st) == 0 && S_ISLNK(st.st_mode));
    char buf[64];
    CHECK(read_all(target, buf, sizeof buf) > 0 && strcmp(buf, "through the link") == 0);
    CHECK(lstat(target, &st) == 0 && S_ISREG(st.st_mode));
    CHECK(leftovers() == 0);
    /* A link to /dev/null writes through; the link and the device stay. */
    CHECK(symlink("/dev/null", tp("null-link")) == 0);
    hs_outfile o;
    CHECK_OK(hs_outfile_open(&o, tp("null-link"), &err), &err);
    CHECK(o.kind == HS_OUTFILE_STREAM);
    fputs("gone", o.fp);
    CHECK_OK(hs_outfile_commit(&o, &err), &err);
    CHECK(lstat(tp("null-link"), &st) == 0 && S_ISLNK(st.st_mode));
    CHECK(stat("/dev/null", &st) == 0 && S_ISCHR(st.st_mode));
    /* Dangling and looping links are refused, naming the path. */
    CHECK(symlink("nowhere/x", tp("dangling")) == 0);
    CHECK(put(tp("dangling"), "x", &err) == HS_ERR_IO);
    CHECK_MSG(strstr(err.msg, "dangling") && strstr(err.msg, "missing file"), "%s", err.msg);
    CHECK(lstat(tp("dangling"), &st) == 0 && S_ISLNK(st.st_mode));
    CHECK(symlink("loop", tp("loop")) == 0);
    CHECK(put(tp("loop"), "x", &err) == HS_ERR_IO && strstr(err.msg, "loop"));
    /* A link to a directory is refused like the directory. */
    CHECK(symlink("real", tp("dirlink")) == 0);
    CHECK(put(tp("dirlink"), "x", &err) == HS_ERR_IO && strstr(err.msg, "a directory"));
    CHECK(leftovers() == 0 && hs_tempreg_live() == 0);
}

static void directory_refused(void) {
    hs_err err;
    CHECK(mkdir(tp("d"), 0700) == 0);
    CHECK(put(tp("d"), "x", &err) == HS_ERR_IO);
    CHECK_MSG(strstr(err.msg, tp("d")) && strstr(err.msg, "is a directory"), "%s", err.msg);
    CHECK(put(tp("d/"), "x", &err) == HS_ERR_IO && strstr(err.msg, "directory"));
    CHECK(put("", "x", &err) == HS_ERR_INPUT);
    hs_outfile_kind k;
    CHECK(hs_outfile_probe(tp("d"), &k, &err) == HS_ERR_IO);
    CHECK(hs_outfile_probe("/dev/null", &k, &err) == HS_OK && k == HS_OUTFILE_STREAM);
    CHECK(hs_outfile_probe(tp("fresh"), &k, &err) == HS_OK && k == HS_OUTFILE_REGULAR);
    CHECK(hs_outfile_probe("-", &k, &err) == HS_OK && k == HS_OUTFILE_STDOUT);
    struct stat st;
    CHECK(stat(tp("fresh"), &st) != 0);
    /* A socket is neither a file nor a stream we write through. */
    int s = socket(AF_UNIX, SOCK_STREAM, 0);
    CHECK(s >= 0);
    struct sockaddr_un a;
    memset(&a, 0, sizeof a);
    a.sun_family = AF_UNIX;
    snprintf(a.sun_path, sizeof a.sun_path, "%s", tp("sock"));
    CHECK(bind(s, (struct sockaddr *)&a, sizeof a) == 0);
    CHECK(put(tp("sock"), "x", &err) == HS_ERR_IO && strstr(err.msg, "a socket"));
    close(s);
    CHECK(lstat(tp("sock"), &st) == 0 && S_ISSOCK(st.st_mode));
    CHECK(leftovers() == 0 && hs_tempreg_live() == 0);
}

/* ==== signals ========================================================== */

/* A child opens an output, writes part of it, tells the parent and waits;
 * the parent sends SIGTERM (or SIGINT). The child must die of the signal
 * and leave neither the target nor a temporary file. */
static void killed_writer(int sig) {
    const char *p = tp(sig == SIGTERM ? "killed-term.glb" : "killed-int.glb");
    int fds[2];
    CHECK(pipe(fds) == 0);
    pid_t pid = fork();
    CHECK(pid >= 0);
    if (pid == 0) {
        close(fds[0]);
        hs_err err;
        hs_outfile o;
        if (hs_outfile_open(&o, p, &err) != HS_OK) _exit(100);
        for (int i = 0; i < 100000; i++) fputs("partial data ", o.fp);
        fflush(o.fp);
        if (write(fds[1], "r", 1) != 1) _exit(101);
        for (;;) pause();
    }
    close(fds[1]);
    char c;
    CHECK(read(fds[0], &c, 1) == 1);
    close(fds[0]);
    CHECK(leftovers() == 1);
    CHECK(kill(pid, sig) == 0);
    int st = 0;
    CHECK(waitpid(pid, &st, 0) == pid);
    CHECK_MSG(WIFSIGNALED(st) && WTERMSIG(st) == sig, "status %d", st);
    CHECK(leftovers() == 0);
    struct stat sb;
    CHECK(stat(p, &sb) != 0);
}
static void sigterm_removes_temp(void) { killed_writer(SIGTERM); }
static void sigint_removes_temp(void) { killed_writer(SIGINT); }

/* An ignored SIGINT stays ignored (nohup-like callers). */
static void ignored_signal_kept(void) {
    const char *p = tp("ign.txt");
    pid_t pid = fork();
    CHECK(pid >= 0);
    if (pid == 0) {
        signal(SIGINT, SIG_IGN);
        hs_err err;
        hs_outfile o;
        if (hs_outfile_open(&o, p, &err) != HS_OK) _exit(100);
        raise(SIGINT);
        fputs("survived", o.fp);
        _exit(hs_outfile_commit(&o, &err) == HS_OK ? 0 : 101);
    }
    int st = 0;
    CHECK(waitpid(pid, &st, 0) == pid);
    CHECK_MSG(WIFEXITED(st) && WEXITSTATUS(st) == 0, "status %d", st);
    char buf[32];
    CHECK(read_all(p, buf, sizeof buf) == 8);
}

static void registry_limits(void) {
    hs_err err;
    int slots[HS_TEMPREG_SLOTS + 1];
    int n = 0;
    for (; n < HS_TEMPREG_SLOTS + 1; n++) {
        char name[64];
        snprintf(name, sizeof name, "reg%d", n);
        if (hs_tempreg_add(tp(name), 0, &slots[n], &err) != HS_OK) break;
    }
    CHECK_EQ_U(n, HS_TEMPREG_SLOTS);
    CHECK(strstr(err.msg, "temporary files"));
    CHECK(hs_tempreg_live() == HS_TEMPREG_SLOTS);
    hs_outfile o;
    CHECK(hs_outfile_open(&o, tp("full.txt"), &err) == HS_ERR_LIMIT);
    for (int i = 0; i < n; i++) hs_tempreg_forget(slots[i]);
    CHECK(hs_tempreg_live() == 0);
    CHECK(leftovers() == 0);
}

/* ==== the CLI ========================================================== */

static int sh(const char *cmd) {
    int st = system(cmd);
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

static void cli_devnull(void) {
    char cmd[1024];
    snprintf(cmd, sizeof cmd, "%s gen soup --n 100 -o /dev/null >/dev/null", HS_HIERSAH_EXE);
    CHECK(sh(cmd) == 0);
    struct stat st;
    CHECK(stat("/dev/null", &st) == 0 && S_ISCHR(st.st_mode));
    /* --dump to /dev/null too. */
    snprintf(cmd, sizeof cmd,
             "%s build --family soup --n 200 --kd sort --dump /dev/null >/dev/null",
             HS_HIERSAH_EXE);
    CHECK(sh(cmd) == 0);
    CHECK(stat("/dev/null", &st) == 0 && S_ISCHR(st.st_mode));
    /* render -o /dev/null. */
    snprintf(cmd, sizeof cmd, "%s render --family soup --n 200 --res 16x16 -o /dev/null >/dev/null",
             HS_HIERSAH_EXE);
    CHECK(sh(cmd) == 0);
    CHECK(stat("/dev/null", &st) == 0 && S_ISCHR(st.st_mode));
}

/* `hiersah gen` killed by SIGTERM while it writes leaves neither the output
 * nor its temporary file (it used to leave a 54 MB FILE.tmp.PID). The test
 * polls for the temporary file, then kills; if the write is over before the
 * poll sees it, it retries with a larger scene. */
static void cli_sigterm(void) {
    const char *out = tp("big.glb");
    for (unsigned long long n = 2000000; n <= 32000000; n *= 4) {
        pid_t pid = fork();
        CHECK(pid >= 0);
        if (pid == 0) {
            char nb[32];
            snprintf(nb, sizeof nb, "%llu", n);
            int devnull = open("/dev/null", O_WRONLY);
            if (devnull >= 0) dup2(devnull, 1);
            execl(HS_HIERSAH_EXE, HS_HIERSAH_EXE, "gen", "soup", "--n", nb, "-o", out,
                  (char *)NULL);
            _exit(127);
        }
        int seen = 0, st = 0;
        pid_t done = 0;
        for (int k = 0; k < 600000 && !seen; k++) {
            if (leftovers() > 0)
                seen = 1;
            else if ((done = waitpid(pid, &st, WNOHANG)) == pid)
                break;
            else
                nanosleep(&(struct timespec){0, 50000}, NULL);
        }
        if (!seen) {
            CHECK(done == pid && WIFEXITED(st) && WEXITSTATUS(st) == 0);
            CHECK(unlink(out) == 0);
            continue;
        }
        CHECK(kill(pid, SIGTERM) == 0);
        CHECK(waitpid(pid, &st, 0) == pid);
        if (WIFEXITED(st) && WEXITSTATUS(st) == 0) { /* finished first */
            CHECK(unlink(out) == 0);
            CHECK(leftovers() == 0);
            continue;
        }
        CHECK_MSG(WIFSIGNALED(st) && WTERMSIG(st) == SIGTERM, "status %d", st);
        CHECK(leftovers() == 0);
        struct stat sb;
        CHECK(stat(out, &sb) != 0);
        printf("  killed gen --n %llu mid-write: no output, no temporary file\n", n);
        return;
    }
    printf("  the write was always over before it could be interrupted\n");
    exit(77);
}

static void cli_fifo(void) {
    const char *p = tp("gen.glb");
    CHECK(mkfifo(p, 0600) == 0);
    char cmd[2048];
    /* The reader copies the FIFO into a file, read back by info. */
    snprintf(cmd, sizeof cmd,
             "cat %s > %s & %s gen soup --n 300 -o %s >/dev/null && wait $! && %s info %s --json "
             ">/dev/null",
             p, tp("copy.glb"), HS_HIERSAH_EXE, p, HS_HIERSAH_EXE, tp("copy.glb"));
    CHECK(sh(cmd) == 0);
    struct stat st;
    CHECK(lstat(p, &st) == 0 && S_ISFIFO(st.st_mode));
    CHECK(leftovers() == 0);
}

static void cli_stdout(void) {
    char cmd[2048];
    snprintf(cmd, sizeof cmd, "%s gen soup --n 300 -o - > %s && %s info %s --json >/dev/null",
             HS_HIERSAH_EXE, tp("stdout.gltf"), HS_HIERSAH_EXE, tp("stdout.gltf"));
    CHECK(sh(cmd) == 0);
    char buf[64];
    CHECK(read_all(tp("stdout.gltf"), buf, sizeof buf) > 0 && buf[0] == '{');
}

static void cli_directory(void) {
    char cmd[2048];
    CHECK(mkdir(tp("outdir"), 0700) == 0);
    snprintf(cmd, sizeof cmd, "%s gen soup --n 100 -o %s 2>%s", HS_HIERSAH_EXE, tp("outdir"),
             tp("err.txt"));
    CHECK(sh(cmd) == 2);
    char buf[512];
    CHECK(read_all(tp("err.txt"), buf, sizeof buf) > 0);
    CHECK_MSG(strstr(buf, "outdir") && strstr(buf, "is a directory"), "%s", buf);
}

HS_TEST_MAIN(HS_CASE(regular_replaced), HS_CASE(abort_removes_temp), HS_CASE(readonly_refused),
             HS_CASE(devnull_written_through), HS_CASE(devfull_reports_error),
             HS_CASE(fifo_written_through), HS_CASE(dash_is_stdout), HS_CASE(symlink_followed),
             HS_CASE(directory_refused), HS_CASE(sigterm_removes_temp),
             HS_CASE(sigint_removes_temp), HS_CASE(ignored_signal_kept), HS_CASE(registry_limits),
             HS_CASE(cli_devnull), HS_CASE(cli_sigterm), HS_CASE(cli_fifo), HS_CASE(cli_stdout),
             HS_CASE(cli_directory))
