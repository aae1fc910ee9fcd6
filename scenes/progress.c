/* scenes/progress.c: the progress meter (progress.h). */
#define _POSIX_C_SOURCE 200809L
#include "progress.h"

#include <string.h>
#include <unistd.h>

#include "base.h"

static int quiet_all;

void hs_prog_quiet_all(int quiet) { quiet_all = quiet != 0; }

int hs_prog_would_draw(int quiet) { return !quiet && !quiet_all && isatty(fileno(stderr)); }

void hs_prog_init(hs_prog *p, const char *what, uint64_t total, int quiet) {
    memset(p, 0, sizeof *p);
    p->what = what;
    p->total = total;
    p->f = stderr;
    p->on = hs_prog_would_draw(quiet);
    p->t0 = hs_now();
    p->last = -1;
}

void hs_prog_init_steps(hs_prog *p, const char *what, unsigned steps, int quiet) {
    hs_prog_init(p, what, steps, quiet);
    p->steps = 1;
}

/* "12s", "3m05s", "2h10m". */
static void fmt_secs(double s, char *buf, size_t cap) {
    if (!(s >= 0) || s > 1e7) {
        snprintf(buf, cap, "?");
        return;
    }
    unsigned long t = (unsigned long)(s + 0.5);
    if (t < 60)
        snprintf(buf, cap, "%lus", t);
    else if (t < 3600)
        snprintf(buf, cap, "%lum%02lus", t / 60, t % 60);
    else
        snprintf(buf, cap, "%luh%02lum", t / 3600, (t / 60) % 60);
}

char *hs_prog_format(const hs_prog *p, uint64_t done, double seconds, char *buf, size_t cap) {
    double rate = seconds > 0 ? (double)done / seconds : 0;
    char eta[32] = "?", el[32];
    const char *what = p->what ? p->what : "";
    fmt_secs(seconds, el, sizeof el);
    if (p->steps)
        snprintf(buf, cap, "%s: %llu/%llu %s, %s elapsed", what, (unsigned long long)done,
                 (unsigned long long)p->total, p->phase ? p->phase : "", el);
    else if (p->total) {
        if (rate > 0) fmt_secs((double)(p->total - done) / rate, eta, sizeof eta);
        snprintf(buf, cap, "%s: %llu/%llu, %.3g/s, %s elapsed, ETA %s", what,
                 (unsigned long long)done, (unsigned long long)p->total, rate, el, eta);
    } else
        snprintf(buf, cap, "%s: %llu, %.3g/s, %s elapsed", what, (unsigned long long)done, rate,
                 el);
    return buf;
}

static void draw(hs_prog *p, int force) {
    if (!p->on) return;
    double now = hs_now();
    if (!force && p->last >= 0 && now - p->last < 0.2 && p->done != p->total) return;
    p->last = now;
    char buf[256];
    hs_prog_format(p, p->done, now - p->t0, buf, sizeof buf);
    fprintf(p->f, "\r\033[K%s", buf);
    fflush(p->f);
    p->shown = 1;
}

void hs_prog_set(hs_prog *p, uint64_t done) {
    if (p->total && done > p->total) done = p->total;
    p->done = done;
    draw(p, 0);
}

void hs_prog_step(hs_prog *p) { hs_prog_set(p, p->done + 1); }

void hs_prog_phase(hs_prog *p, const char *phase) {
    p->phase = phase;
    if (!p->total || p->done < p->total) p->done++;
    draw(p, 1);
}

void hs_prog_clear(hs_prog *p) {
    if (p->shown) {
        fprintf(p->f, "\r\033[K");
        fflush(p->f);
    }
    p->shown = 0;
}

void hs_prog_end(hs_prog *p) {
    hs_prog_clear(p);
    p->on = 0;
}
