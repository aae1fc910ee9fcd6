/* scenes/outfile.c: safe output files and the temporary-path registry
 * (outfile.h). */
#define _XOPEN_SOURCE 700
#include "outfile.h"

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <signal.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

/* ==== registry ========================================================= */

/* Slot states. A slot's path, pid and dir flag are written while it is
 * CLAIMED and read by the handler only when it is LIVE. */
enum { SLOT_FREE = 0, SLOT_CLAIMED = 1, SLOT_LIVE = 2 };

static atomic_int g_state[HS_TEMPREG_SLOTS];
static char g_path[HS_TEMPREG_SLOTS][HS_TEMPREG_PATH_MAX];
static pid_t g_pid[HS_TEMPREG_SLOTS];
static int g_isdir[HS_TEMPREG_SLOTS];
static atomic_flag g_lock = ATOMIC_FLAG_INIT; /* guards claiming and install */
static int g_installed;

static const int k_signals[3] = {SIGINT, SIGTERM, SIGHUP};
static struct sigaction g_old[3];
static int g_hooked[3];

static void lock(void) {
    while (atomic_flag_test_and_set_explicit(&g_lock, memory_order_acquire)) {
    }
}
static void unlock(void) { atomic_flag_clear_explicit(&g_lock, memory_order_release); }

/* Async-signal-safe: reads atomics and preallocated buffers, calls only
 * getpid, unlink, rmdir, sigaction and raise. */
static void on_signal(int sig) {
    int saved = errno;
    pid_t me = getpid();
    for (int pass = 0; pass < 2; pass++)
        for (int i = 0; i < HS_TEMPREG_SLOTS; i++) {
            if (atomic_load(&g_state[i]) != SLOT_LIVE || g_pid[i] != me || g_isdir[i] != pass)
                continue;
            if (pass == 0)
                unlink(g_path[i]);
            else
                rmdir(g_path[i]);
        }
    for (int k = 0; k < 3; k++)
        if (k_signals[k] == sig && g_hooked[k]) sigaction(sig, &g_old[k], NULL);
    /* Blocked while this handler runs (sa_mask); delivered with the old
     * disposition when it returns. */
    raise(sig);
    errno = saved;
}

static void install_locked(void) {
    if (g_installed) return;
    g_installed = 1;
    for (int k = 0; k < 3; k++) {
        struct sigaction old;
        if (sigaction(k_signals[k], NULL, &old) != 0) continue;
        if (!(old.sa_flags & SA_SIGINFO) && old.sa_handler == SIG_IGN) continue;
        struct sigaction sa;
        memset(&sa, 0, sizeof sa);
        sa.sa_handler = on_signal;
        sigfillset(&sa.sa_mask);
        sa.sa_flags = SA_RESTART;
        g_old[k] = old;
        g_hooked[k] = 1;
        if (sigaction(k_signals[k], &sa, NULL) != 0) g_hooked[k] = 0;
    }
}

hs_status hs_tempreg_add(const char *path, int is_dir, int *slot, hs_err *err) {
    *slot = -1;
    size_t n = path ? strlen(path) : 0;
    if (!n || n >= HS_TEMPREG_PATH_MAX)
        return hs_fail(err, HS_ERR_INPUT, "temporary path empty or longer than %d bytes",
                       HS_TEMPREG_PATH_MAX - 1);
    lock();
    install_locked();
    int got = -1;
    for (int i = 0; i < HS_TEMPREG_SLOTS && got < 0; i++)
        if (atomic_load(&g_state[i]) == SLOT_FREE) {
            atomic_store(&g_state[i], SLOT_CLAIMED);
            got = i;
        }
    unlock();
    if (got < 0)
        return hs_fail(err, HS_ERR_LIMIT, "more than %d temporary files open at once",
                       HS_TEMPREG_SLOTS);
    memcpy(g_path[got], path, n + 1);
    g_pid[got] = getpid();
    g_isdir[got] = is_dir ? 1 : 0;
    atomic_store(&g_state[got], SLOT_LIVE);
    *slot = got;
    return HS_OK;
}

void hs_tempreg_forget(int slot) {
    if (slot < 0 || slot >= HS_TEMPREG_SLOTS) return;
    atomic_store(&g_state[slot], SLOT_FREE);
}

int hs_tempreg_live(void) {
    int n = 0;
    for (int i = 0; i < HS_TEMPREG_SLOTS; i++) n += atomic_load(&g_state[i]) == SLOT_LIVE;
    return n;
}

/* ==== classification =================================================== */

static const char *type_name(mode_t m) {
    if (S_ISDIR(m)) return "a directory";
    if (S_ISBLK(m)) return "a block device";
    if (S_ISSOCK(m)) return "a socket";
    if (S_ISLNK(m)) return "a symbolic link";
    return "not a regular file, character device or FIFO";
}

/* Resolves path to (kind, target) without creating anything. *target is
 * malloc'ed (the realpath for links, else a copy of path); NULL for "-". */
static hs_status classify(const char *path, hs_outfile_kind *kind, char **target, hs_err *err) {
    *target = NULL;
    if (!path || !*path) return hs_fail(err, HS_ERR_INPUT, "no output path given");
    if (strcmp(path, "-") == 0) {
        *kind = HS_OUTFILE_STDOUT;
        return HS_OK;
    }
    size_t n = strlen(path);
    if (n >= HS_TEMPREG_PATH_MAX - 40)
        return hs_fail(err, HS_ERR_INPUT, "%.200s...: output path longer than %d bytes", path,
                       HS_TEMPREG_PATH_MAX - 41);
    if (path[n - 1] == '/')
        return hs_fail(err, HS_ERR_IO, "%s: names a directory; give a file name", path);
    struct stat st;
    char *t = NULL;
    if (lstat(path, &st) != 0) {
        if (errno != ENOENT) return hs_fail(err, HS_ERR_IO, "%s: %s", path, strerror(errno));
        *kind = HS_OUTFILE_REGULAR;
        t = hs_strdup(path);
        if (!t) return hs_fail(err, HS_ERR_NOMEM, "%s: out of memory", path);
        *target = t;
        return HS_OK;
    }
    if (S_ISLNK(st.st_mode)) {
        t = realpath(path, NULL);
        if (!t) {
            int e = errno;
            if (e == ENOENT)
                return hs_fail(err, HS_ERR_IO,
                               "%s: is a symbolic link to a missing file (links are followed; "
                               "a dangling one is refused)",
                               path);
            return hs_fail(err, HS_ERR_IO, "%s: cannot follow the symbolic link: %s", path,
                           strerror(e));
        }
        if (strlen(t) >= HS_TEMPREG_PATH_MAX - 40 || lstat(t, &st) != 0) {
            int e = errno;
            free(t);
            return hs_fail(err, HS_ERR_IO, "%s: cannot use the link's target: %s", path,
                           strerror(e));
        }
    } else {
        t = hs_strdup(path);
        if (!t) return hs_fail(err, HS_ERR_NOMEM, "%s: out of memory", path);
    }
    if (S_ISREG(st.st_mode)) {
        if (access(t, W_OK) != 0) {
            int e = errno;
            free(t);
            return hs_fail(err, HS_ERR_IO, "%s: cannot replace it: %s", path, strerror(e));
        }
        *kind = HS_OUTFILE_REGULAR;
    } else if (S_ISCHR(st.st_mode) || S_ISFIFO(st.st_mode)) {
        *kind = HS_OUTFILE_STREAM;
    } else {
        free(t);
        return hs_fail(err, HS_ERR_IO, "%s: is %s; not written", path, type_name(st.st_mode));
    }
    *target = t;
    return HS_OK;
}

hs_status hs_outfile_probe(const char *path, hs_outfile_kind *kind, hs_err *err) {
    char *t = NULL;
    hs_status st = classify(path, kind, &t, err);
    free(t);
    return st;
}

/* ==== open / commit / abort ============================================ */

static void release(hs_outfile *o) {
    free(o->path);
    free(o->target);
    free(o->tmp);
    memset(o, 0, sizeof *o);
    o->slot = -1;
}

/* Creates "<target>.tmp.<pid>.<k>" (the base name cut to 200 bytes) with
 * O_EXCL and mode 0666, which the kernel masks with the umask. */
static hs_status make_temp(hs_outfile *o, int *fd_out, hs_err *err) {
    static atomic_uint counter;
    const char *t = o->target;
    const char *slash = strrchr(t, '/');
    size_t dirlen = slash ? (size_t)(slash - t) + 1 : 0;
    size_t blen = strlen(t + dirlen);
    if (blen > 200) blen = 200;
    size_t cap = dirlen + blen + 48;
    o->tmp = malloc(cap);
    if (!o->tmp) return hs_fail(err, HS_ERR_NOMEM, "%s: out of memory", o->path);
    for (int attempt = 0; attempt < 100; attempt++) {
        snprintf(o->tmp, cap, "%.*s%.*s.tmp.%ld.%u", (int)dirlen, t, (int)blen, t + dirlen,
                 (long)getpid(), atomic_fetch_add(&counter, 1u));
        /* Registered before it exists, so no signal finds it unlisted. */
        hs_status st = hs_tempreg_add(o->tmp, 0, &o->slot, err);
        if (st != HS_OK) return st;
        int fd = open(o->tmp, O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC | O_NOFOLLOW, 0666);
        if (fd >= 0) {
            *fd_out = fd;
            return HS_OK;
        }
        int e = errno;
        hs_tempreg_forget(o->slot);
        o->slot = -1;
        if (e != EEXIST)
            return hs_fail(err, HS_ERR_IO, "%s: cannot create a temporary file in its folder: %s",
                           o->path, strerror(e));
    }
    return hs_fail(err, HS_ERR_IO, "%s: cannot create a temporary file: every name is taken",
                   o->path);
}

hs_status hs_outfile_open(hs_outfile *o, const char *path, hs_err *err) {
    memset(o, 0, sizeof *o);
    o->slot = -1;
    hs_outfile_kind kind;
    char *target = NULL;
    hs_status st = classify(path, &kind, &target, err);
    if (st != HS_OK) return st;
    o->kind = kind;
    o->target = target;
    o->path = hs_strdup(path);
    if (!o->path) {
        release(o);
        return hs_fail(err, HS_ERR_NOMEM, "%s: out of memory", path);
    }
    if (kind == HS_OUTFILE_STDOUT) {
        o->fp = stdout;
        return HS_OK;
    }
    int fd = -1;
    if (kind == HS_OUTFILE_REGULAR) {
        st = make_temp(o, &fd, err);
        if (st != HS_OK) {
            release(o);
            return st;
        }
    } else {
        fd = open(o->target, O_WRONLY | O_NOCTTY | O_CLOEXEC);
        if (fd < 0) {
            int e = errno;
            release(o);
            return hs_fail(err, HS_ERR_IO, "%s: cannot open: %s", path, strerror(e));
        }
        struct stat sb;
        if (fstat(fd, &sb) != 0 || !(S_ISCHR(sb.st_mode) || S_ISFIFO(sb.st_mode))) {
            close(fd);
            release(o);
            return hs_fail(err, HS_ERR_IO, "%s: changed while being opened; not written", path);
        }
    }
    o->fp = fdopen(fd, "w");
    if (!o->fp) {
        int e = errno;
        close(fd);
        hs_outfile_abort(o);
        return hs_fail(err, HS_ERR_IO, "%s: %s", path, strerror(e));
    }
    return HS_OK;
}

void hs_outfile_abort(hs_outfile *o) {
    if (!o) return;
    if (o->fp && o->kind != HS_OUTFILE_STDOUT) fclose(o->fp);
    if (o->fp && o->kind == HS_OUTFILE_STDOUT) fflush(o->fp);
    o->fp = NULL;
    if (o->tmp && o->slot >= 0) {
        unlink(o->tmp);
        hs_tempreg_forget(o->slot);
    }
    release(o);
}

/* Flushes and reports the first error: 0 or an errno value. */
static int flush_err(FILE *f) {
    int e = 0;
    if (fflush(f) != 0) e = errno ? errno : EIO;
    if (!e && ferror(f)) e = EIO;
    return e;
}

static void sync_folder(const char *target) {
    const char *slash = strrchr(target, '/');
    char dir[HS_TEMPREG_PATH_MAX];
    if (!slash)
        strcpy(dir, ".");
    else if (slash == target)
        strcpy(dir, "/");
    else
        snprintf(dir, sizeof dir, "%.*s", (int)(slash - target), target);
    int fd = open(dir, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd < 0) return;
    (void)fsync(fd); /* best effort: some file systems refuse it */
    close(fd);
}

hs_status hs_outfile_commit(hs_outfile *o, hs_err *err) {
    if (!o || !o->fp) {
        if (o) release(o);
        return hs_fail(err, HS_ERR_INTERNAL, "output committed twice or never opened");
    }
    int e = flush_err(o->fp);
    if (o->kind == HS_OUTFILE_STDOUT) {
        o->fp = NULL;
        release(o);
        if (e) return hs_fail(err, HS_ERR_IO, "-: write error on standard output: %s", strerror(e));
        return HS_OK;
    }
    if (!e && o->kind == HS_OUTFILE_REGULAR && fsync(fileno(o->fp)) != 0) e = errno;
    if (fclose(o->fp) != 0 && !e) e = errno ? errno : EIO;
    o->fp = NULL;
    if (e) {
        char path[600];
        snprintf(path, sizeof path, "%s", o->path);
        hs_outfile_abort(o);
        return hs_fail(err, HS_ERR_IO, "%s: write error: %s", path, strerror(e));
    }
    if (o->kind == HS_OUTFILE_REGULAR) {
        /* The target may have been swapped for a device or FIFO while we
         * wrote; rename would replace it. */
        struct stat sb;
        if (lstat(o->target, &sb) == 0 && !S_ISREG(sb.st_mode)) {
            char path[600];
            snprintf(path, sizeof path, "%s", o->path);
            const char *what = type_name(sb.st_mode);
            if (S_ISCHR(sb.st_mode)) what = "a character device";
            if (S_ISFIFO(sb.st_mode)) what = "a FIFO";
            hs_outfile_abort(o);
            return hs_fail(err, HS_ERR_IO, "%s: became %s while being written; not replaced", path,
                           what);
        }
        if (rename(o->tmp, o->target) != 0) {
            int re = errno;
            char path[600];
            snprintf(path, sizeof path, "%s", o->path);
            hs_outfile_abort(o);
            return hs_fail(err, HS_ERR_IO, "%s: cannot rename the temporary file into place: %s",
                           path, strerror(re));
        }
        hs_tempreg_forget(o->slot);
        o->slot = -1;
        sync_folder(o->target);
    }
    release(o);
    return HS_OK;
}
