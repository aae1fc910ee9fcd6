/* analysis/report.h: `hiersah report DIR`: one self-contained HTML page
 * and a Markdown file of the records in a results folder (issue 13 item 4).
 *
 * Reads every .jsonl file of DIR (not of subfolders), one JSON object per line
 * (parsed with jansson, analysis/jsonl_in.h), and sorts the records by
 * schema:
 *   hiersah-sweep/1 (generic sweeps) and the Figure 5/6 records of
 *     `sweep n|v` ("sweep": "n"|"v"): grouped into series (every field of
 *     the configuration but n, v and the repeat); per series a table
 *     (x, work, work per x, time: the fastest repeat), the fits
 *     work = a + b x and time = a + b x (analysis/fit.h, with r^2), the
 *     complexity class of work (hs_fit_choose, 5 points or more), and
 *     plots of work and time against x with the fit and (3 points or
 *     more) of the relative residuals;
 *   hiersah-pareto/1: per scene, the table and the two fronts (build time
 *     and counted work against C_SAM error), the default configuration
 *     marked;
 *   hiersah-check/1: a table of the checks (claim, input, verdict,
 *     reason, seconds) and, where `check quality` records are present,
 *     q' against Q (with the line q' = Q);
 *   anything else: counted and named in the page, not drawn.
 * The .png files of DIR (renders, heatmaps) are embedded as data: URIs.
 * The page has no network reference: styles inline, plots inline SVG
 * (analysis/svgplot.h), images as data. The Markdown file holds the same
 * tables and fits (plots only in the HTML).
 * Ownership: all borrowed for the call. Thread-safety: reentrant.
 * Complexity: O(records + image bytes) plus O(m) per fit. */
#ifndef HS_REPORT_H
#define HS_REPORT_H

#include <stddef.h>

#include "scenes/base.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct hs_report_stats {
    size_t files, records;
    size_t sweep, pareto, check, other; /* records of each kind */
    size_t series, plots, images;
} hs_report_stats;

/* Writes html_path and md_path (scenes/outfile.h: by temporary file and
 * rename). HS_ERR_IO when DIR cannot be read or holds no .jsonl file,
 * HS_ERR_INPUT naming FILE:LINE for a malformed record (nothing is
 * written then), HS_ERR_NOMEM. stats may be NULL. */
hs_status hs_report_dir(const char *dir, const char *html_path, const char *md_path,
                        hs_report_stats *stats, hs_err *err);

#ifdef __cplusplus
}
#endif
#endif
