/* cli/lean.h: running the lean sibling program (hiersah-lean, counters
 * compiled out) for timings, so that one command reports counted work from
 * this build and times from the lean one (DESIGN.md "Counters"). */
#ifndef HS_CLI_LEAN_H
#define HS_CLI_LEAN_H

/* Path of hiersah-lean next to this executable, or NULL if there is none
 * or this program is itself the lean build. Static storage. */
const char *cli_lean_path(void);
/* Runs `lean args...` (args NULL-terminated, args[0] = verb) and returns
 * its stdout as a malloc'd string, or NULL (message on stderr) if it could
 * not run or exited non-zero. */
char *cli_lean_run(char *const args[]);

#endif
