/* scenes/progress.c: the progress meter (progress.h). */
#define _POSIX_C_SOURCE 200809L
#include "progress.h"

#include <pthread.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "base.h"

static int quiet_all;

/* The ticker: one thread that redraws the drawing step meter every
 * TICK_S, so that its elapsed time moves during a long phase (a load, a
 * build) that makes no call. All drawing takes `lock`. A meter drawn by
 * anyone else (an inner item meter) pauses the ticker for PAUSE_S, so
 * the two do not take turns on the line. */
#define TICK_S 0.5
#define PAUSE_S 1.0
static pthread_mutex_t lock = PTHREAD_MUTEX_INITIALIZER;
static pthread_cond_t wake = PTHREAD_COND_INITIALIZER;
static hs_prog *ticked;    /* the step meter the ticker redraws, or NULL */
static int ticker_running; /* 1 while the thread lives */
static double other_drawn; /* hs_now() of the last draw by another meter */
static pthread_t ticker_thread;
static void tick_start(hs_prog *p);
static void tick_stop(hs_prog *p);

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
    if (p->on) tick_start(p);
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
                 (unsigned long long)p->total, p->phase, el);
    else if (p->total) {
        if (rate > 0) fmt_secs((double)(p->total - done) / rate, eta, sizeof eta);
        snprintf(buf, cap, "%s: %llu/%llu, %.3g/s, %s elapsed, ETA %s", what,
                 (unsigned long long)done, (unsigned long long)p->total, rate, el, eta);
    } else
        snprintf(buf, cap, "%s: %llu, %.3g/s, %s elapsed", what, (unsigned long long)done, rate,
                 el);
    return buf;
}

/* Draws p (lock held). */
static void draw_locked(hs_prog *p, double now) {
    p->last = now;
    if (p != ticked) other_drawn = now;
    char buf[256];
    hs_prog_format(p, p->done, now - p->t0, buf, sizeof buf);
    fprintf(p->f, "\r\033[K%s", buf);
    fflush(p->f);
    p->shown = 1;
}

static void *ticker(void *arg) {
    (void)arg;
    pthread_mutex_lock(&lock);
    while (ticked) {
        struct timespec ts;
        clock_gettime(CLOCK_REALTIME, &ts);
        ts.tv_nsec += (long)(TICK_S * 1e9);
        if (ts.tv_nsec >= 1000000000L) {
            ts.tv_sec++;
            ts.tv_nsec -= 1000000000L;
        }
        pthread_cond_timedwait(&wake, &lock, &ts);
        double now = hs_now();
        /* redrawn only while on screen (hs_prog_clear hides it until the
         * next phase) and when no other meter drew lately */
        if (ticked && ticked->shown && now - other_drawn >= PAUSE_S &&
            now - ticked->last >= TICK_S * 0.9)
            draw_locked(ticked, now);
    }
    pthread_mutex_unlock(&lock);
    return NULL;
}

/* Hands p to the ticker (p on) unless it serves another step meter (an
 * inner one then draws at its phases only). */
static void tick_start(hs_prog *p) {
    pthread_mutex_lock(&lock);
    if (ticked) {
        pthread_mutex_unlock(&lock);
        return;
    }
    int start = !ticker_running;
    ticked = p;
    if (start) ticker_running = pthread_create(&ticker_thread, NULL, ticker, NULL) == 0;
    if (!ticker_running) ticked = NULL; /* no thread: the meter still draws at each phase */
    pthread_mutex_unlock(&lock);
}

/* Takes p back from the ticker and ends the thread. */
static void tick_stop(hs_prog *p) {
    pthread_mutex_lock(&lock);
    int join = ticked == p && ticker_running;
    if (ticked == p) ticked = NULL;
    pthread_cond_broadcast(&wake);
    pthread_mutex_unlock(&lock);
    if (join) {
        pthread_join(ticker_thread, NULL);
        pthread_mutex_lock(&lock);
        ticker_running = 0;
        pthread_mutex_unlock(&lock);
    }
}

void hs_prog_set(hs_prog *p, uint64_t done) {
    if (p->total && done > p->total) done = p->total;
    if (!p->on) {
        p->done = done;
        return;
    }
    double now = hs_now();
    pthread_mutex_lock(&lock);
    p->done = done;
    if (p->last < 0 || now - p->last >= 0.2 || done == p->total) draw_locked(p, now);
    pthread_mutex_unlock(&lock);
}

void hs_prog_step(hs_prog *p) { hs_prog_set(p, p->done + 1); }

void hs_prog_phase(hs_prog *p, const char *phase) {
    if (p->on) pthread_mutex_lock(&lock);
    snprintf(p->phase, sizeof p->phase, "%s", phase ? phase : "");
    if (!p->total || p->done < p->total) p->done++;
    if (p->on) {
        draw_locked(p, hs_now());
        pthread_mutex_unlock(&lock);
    }
}

void hs_prog_clear(hs_prog *p) {
    if (!p->on) return;
    pthread_mutex_lock(&lock);
    if (p->shown) {
        fprintf(p->f, "\r\033[K");
        fflush(p->f);
    }
    p->shown = 0;
    pthread_mutex_unlock(&lock);
}

void hs_prog_end(hs_prog *p) {
    if (!p->on) return;
    tick_stop(p);
    hs_prog_clear(p);
    p->on = 0;
}
