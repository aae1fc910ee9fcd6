/* tests/check.h: a tiny test harness. Each test program is a table of named
 * cases; ctest runs one case per add_test (argv[1] is the case name).
 * CHECK* macros print file, line and the operands, then fail the case. */
#ifndef HS_TEST_CHECK_H
#define HS_TEST_CHECK_H

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int hs_test_failures;

#define CHECK(cond)                                                                  \
    do {                                                                             \
        if (!(cond)) {                                                               \
            fprintf(stderr, "%s:%d: CHECK failed: %s\n", __FILE__, __LINE__, #cond); \
            hs_test_failures++;                                                      \
            return;                                                                  \
        }                                                                            \
    } while (0)

#define CHECK_MSG(cond, ...)                                                         \
    do {                                                                             \
        if (!(cond)) {                                                               \
            fprintf(stderr, "%s:%d: CHECK failed: %s: ", __FILE__, __LINE__, #cond); \
            fprintf(stderr, __VA_ARGS__);                                            \
            fputc('\n', stderr);                                                     \
            hs_test_failures++;                                                      \
            return;                                                                  \
        }                                                                            \
    } while (0)

#define CHECK_EQ_U(a, b)                                                                   \
    do {                                                                                   \
        unsigned long long va_ = (unsigned long long)(a), vb_ = (unsigned long long)(b);   \
        if (va_ != vb_) {                                                                  \
            fprintf(stderr, "%s:%d: CHECK_EQ failed: %s == %s (%llu vs %llu)\n", __FILE__, \
                    __LINE__, #a, #b, va_, vb_);                                           \
            hs_test_failures++;                                                            \
            return;                                                                        \
        }                                                                                  \
    } while (0)

#define CHECK_OK(expr, errp)                                                                   \
    do {                                                                                       \
        hs_status st_ = (expr);                                                                \
        if (st_ != HS_OK) {                                                                    \
            fprintf(stderr, "%s:%d: %s failed: %s\n", __FILE__, __LINE__, #expr, (errp)->msg); \
            hs_test_failures++;                                                                \
            return;                                                                            \
        }                                                                                      \
    } while (0)

typedef struct hs_test_case {
    const char *name;
    void (*fn)(void);
} hs_test_case;

/* Runs the case named argv[1] (or all cases when none is named). A case that
 * calls HS_SKIP exits 77, which ctest reports as skipped where the add_test
 * sets SKIP_RETURN_CODE; otherwise it prints why and passes. */
static int hs_test_main(int argc, char **argv, const hs_test_case *cases, size_t ncases) {
    int ran = 0;
    for (size_t i = 0; i < ncases; i++) {
        if (argc > 1 && strcmp(argv[1], cases[i].name) != 0) continue;
        ran++;
        int before = hs_test_failures;
        cases[i].fn();
        printf("%s %s\n", hs_test_failures == before ? "ok  " : "FAIL", cases[i].name);
    }
    if (!ran) {
        fprintf(stderr, "no test case named '%s'\n", argc > 1 ? argv[1] : "");
        return 2;
    }
    return hs_test_failures ? 1 : 0;
}

#define HS_TEST_MAIN(...)                                                          \
    int main(int argc, char **argv) {                                              \
        static const hs_test_case cases_[] = {__VA_ARGS__};                        \
        return hs_test_main(argc, argv, cases_, sizeof cases_ / sizeof cases_[0]); \
    }
#define HS_CASE(fn) \
    { #fn, fn }

#endif
