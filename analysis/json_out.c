/* analysis/json_out.c: JSON numbers and strings (json_out.h). */
#include "json_out.h"

#include <math.h>
#include <stdlib.h>

void hs_json_num(FILE *f, double x) {
    if (!isfinite(x)) {
        fputs("null", f);
        return;
    }
    char b[40];
    snprintf(b, sizeof b, "%.15g", x);
    if (strtod(b, NULL) != x) snprintf(b, sizeof b, "%.17g", x);
    fputs(b, f);
}

void hs_json_str(FILE *f, const char *s) {
    fputc('"', f);
    for (const unsigned char *p = (const unsigned char *)s; p && *p; p++) {
        if (*p == '"' || *p == '\\')
            fprintf(f, "\\%c", *p);
        else if (*p == '\n')
            fputs("\\n", f);
        else if (*p == '\t')
            fputs("\\t", f);
        else if (*p < 0x20)
            fprintf(f, "\\u%04x", *p);
        else
            fputc(*p, f);
    }
    fputc('"', f);
}

void hs_json_str_or_null(FILE *f, const char *s) {
    if (!s)
        fputs("null", f);
    else
        hs_json_str(f, s);
}
