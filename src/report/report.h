/*
 * report.h -- the report layer's internals (src/report/): JSON documents
 * and the PLplot renderer. Not API. Uses only the layers below it.
 */
#ifndef SIDETRACK_REPORT_H
#define SIDETRACK_REPORT_H

#include "study/study.h"

/* Write a JSON document (consumed) atomically, "-": standard output. */
struct json_t;
sidetrack_status st_write_json_doc(const char *path, struct json_t *root, char *msg, size_t msglen);
/* "overrides", "problem_files" [{"path", "sha256"}] and, with [uncertain],
 * "distributions" [{"key", "distribution", its parameters (SI)}] of pb into
 * a JSON object (output.c): 0, or -1 out of memory. */
int st_json_source(struct json_t *root, const sidetrack_problem pb);
/* v as the shortest of %.15g/%.16g/%.17g that reads back to the same double
 * (CSV outputs, output.c); returns buf. */
const char *st_fmt_real(char *buf, size_t n, double v);

/* plot.c: the one PLplot renderer. st_plot_begin takes the plot lock,
 * routes PLplot's fatal errors back to the caller (never exit) and checks
 * the cairo drivers; between it and st_plot_end, st_plot_emit writes
 * DIR/NAME.png and .svg through the output layer (temporaries registered,
 * inputs never replaced, devices written directly): a stream of page->width
 * x height pixels, cmap0 from page (ncolours = 0: plot.c's), cmap1 the maps'
 * continuous scale when page->continuous, pladv(0) done, then draw(ud). */
typedef struct {
  int width, height;
  const int *r, *g, *b;
  int ncolours; /* at most 16 */
  int continuous;
} st_plot_page;
typedef void (*st_plot_draw_fn)(const void *ud);
sidetrack_status st_plot_begin(char *msg, size_t msglen);
void st_plot_end(void);
sidetrack_status st_plot_emit(const char *dir, const char *name, const st_plot_page *page,
                              st_plot_draw_fn draw, const void *ud, char *msg, size_t msglen);
/* plot.c: a generic figure (DIR/NAME.png and .svg) of one or two panels of
 * up to 6 lines and 3 dashed vertical marks, for plot_uq.c. */
typedef struct {
  const double *x, *y;
  size_t n;
  const char *label;
  int markers_only, dashed;
} st_plot_line;
typedef struct {
  const char *title, *xlabel, *ylabel, *note;
  int legend_pos; /* 0 top right, 1 bottom centre, 2 bottom right, 3 bottom left, 4 top left */
  int equal;
  st_plot_line lines[6];
  int nlines;
  double marks[3];
  const char *mark_labels[3];
  int nmarks;
  int pad_x;     /* pad the x range by 4 % each side: no bound or point on the frame */
  int no_legend; /* the title says what the one curve is */
} st_plot_panel;
/* (takes the lock itself: not between st_plot_begin and st_plot_end) */
sidetrack_status st_plot_write(const char *dir, const char *name, int width, int height,
                               const st_plot_panel *panels, int npanels, char *msg, size_t msglen);

#endif
