/* scenes/outfile.h: opening an output file by path, safely, for every
 * writer (glTF, PNG, JSON dumps, plots, sweep records).
 *
 * What a path names decides how it is written (docs/threat-model.md):
 *  - a regular file, or nothing yet: a new file "<name>.tmp.<pid>.<k>" in
 *    the same folder is written, flushed, fsync'ed and renamed over the
 *    name on commit, so readers see the old file or the whole new one,
 *    never a partial one. The new file gets the mode a newly created file
 *    gets (0666 & ~umask); the old file's mode, owner and hard links are
 *    not carried over (it is replaced, as by mv). An existing file that the
 *    caller may not write (access W_OK) is refused, as the shell's '>' does.
 *  - a character device (/dev/null, /dev/full, a tty) or a FIFO: opened
 *    O_WRONLY and written through, with no temporary file and no rename,
 *    so the device or pipe stays what it is. Opening a FIFO blocks until a
 *    reader opens it. Output that fails part-way has already gone through.
 *  - "-": standard output, written through and flushed (not closed).
 *  - a symbolic link: followed. The link's final target (realpath) is
 *    treated by the rules above, so a link to a regular file keeps being a
 *    link and its target is replaced (the temporary file is made in the
 *    target's folder); a link to /dev/null writes through. A dangling link
 *    (or a loop) is refused.
 *  - a directory, block device, socket or anything else: refused with
 *    HS_ERR_IO and a message naming the path and what it is.
 * The type is looked up at open and checked again on the opened descriptor
 * (fstat), so a FIFO swapped for something else in between is refused.
 *
 * Temporary files are removed on failure (hs_outfile_abort, or a failed
 * commit) and when the process gets SIGINT, SIGTERM or SIGHUP: every live
 * temporary path is kept in a fixed registry (HS_TEMPREG_SLOTS entries),
 * and a handler installed on first use unlinks those this process made
 * (async-signal-safe: unlink/rmdir on preallocated buffers), restores the
 * previous disposition and re-raises the signal, so the exit status still
 * says "killed by SIGTERM". Signals that were ignored when the registry was
 * first used stay ignored. SIGKILL cannot be caught: a kill -9 can leave a
 * "*.tmp.<pid>.<k>" file behind.
 *
 * Ownership: hs_outfile is caller-owned (usually on the stack); open fills
 * it, and exactly one of commit or abort must follow, which release all it
 * holds. Write through o->fp only; do not fclose it.
 * Thread-safety: different hs_outfile objects may be used from different
 * threads; the registry is guarded by a mutex (the signal handler takes no
 * lock). Complexity: O(1) system calls per open/commit (realpath for
 * links); commit adds one fsync of the file and one of its folder. */
#ifndef HS_OUTFILE_H
#define HS_OUTFILE_H

#include <stdio.h>

#include "base.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum hs_outfile_kind {
    HS_OUTFILE_REGULAR = 0, /* temporary file + rename (also: absent) */
    HS_OUTFILE_STREAM = 1,  /* character device or FIFO: written through */
    HS_OUTFILE_STDOUT = 2   /* "-" */
} hs_outfile_kind;

typedef struct hs_outfile {
    FILE *fp; /* write here; NULL when not open */
    hs_outfile_kind kind;
    char *path;   /* the path as given (for messages) */
    char *target; /* REGULAR: the name the temporary file replaces
                             (the link target for a symlink) */
    char *tmp;    /* REGULAR: the temporary file's path */
    int slot;     /* temporary registry slot, -1 if none */
} hs_outfile;

/* Classifies path without opening or creating anything (to refuse a bad
 * output before expensive work). Errors as for hs_outfile_open. */
hs_status hs_outfile_probe(const char *path, hs_outfile_kind *kind, hs_err *err);

/* Opens path for writing as described above; on failure o->fp is NULL, o
 * holds nothing and err names the path ("PATH: is a directory").
 * Errors: HS_ERR_INPUT (NULL or empty path), HS_ERR_IO (refused type,
 * dangling link, no permission, cannot create the temporary file),
 * HS_ERR_LIMIT (more than HS_TEMPREG_SLOTS live temporary files),
 * HS_ERR_NOMEM. */
hs_status hs_outfile_open(hs_outfile *o, const char *path, hs_err *err);

/* Finishes the output: checks ferror, flushes; REGULAR: fsync, close,
 * rename over the target, fsync the folder (best effort); STREAM: close;
 * STDOUT: flush only. On any failure the temporary file is removed and
 * HS_ERR_IO names the path and the system error. Always releases o. */
hs_status hs_outfile_commit(hs_outfile *o, hs_err *err);

/* Discards the output: closes it and removes the temporary file (a stream
 * keeps what was already written). Safe on a zeroed or released o. */
void hs_outfile_abort(hs_outfile *o);

/* ==== temporary-path registry ========================================== */

#define HS_TEMPREG_SLOTS 64
#define HS_TEMPREG_PATH_MAX 4096

/* Registers path (a file, or with is_dir a folder removed by rmdir after
 * the files) for removal on SIGINT/SIGTERM/SIGHUP; installs the handler on
 * first use. *slot receives the handle for hs_tempreg_forget.
 * Errors: HS_ERR_LIMIT (registry full), HS_ERR_INPUT (path too long). */
hs_status hs_tempreg_add(const char *path, int is_dir, int *slot, hs_err *err);
/* Forgets a slot (the path was renamed or removed); no-op for slot < 0. */
void hs_tempreg_forget(int slot);
/* Number of live registry entries (tests). */
int hs_tempreg_live(void);

#ifdef __cplusplus
}
#endif
#endif
