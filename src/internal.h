/*
 * internal.h -- declarations shared between the library's modules; not API.
 */
#ifndef SIDETRACK_INTERNAL_H
#define SIDETRACK_INTERNAL_H

#include "sidetrack.h"

#include <stdarg.h>
#include <stdio.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

#if defined(__GNUC__)
#define ST_PRINTF(a, b) __attribute__((format(printf, a, b)))
#else
#define ST_PRINTF(a, b)
#endif

/* snprintf into an optional message buffer. */
void st_msg(char *msg, size_t len, const char *fmt, ...) ST_PRINTF(3, 4);
const char *st_dim_name(sidetrack_dim d);
/* Key i of the table is a key of the milling model only (docs/model.md
 * section 9.1): a baseline problem need not have its section, and the
 * digest of a baseline problem leaves it out (older journals stay valid). */
int st_param_milling_only(size_t i);

/* Monotonic wall clock [s]. */
double st_now(void);

/* The output layer (util.c; policy at the top of util.c): write a file
 * atomically: "path.tmp.PID" beside it, the caller writes, then
 * st_atomic_commit() renames it over path (or st_atomic_abort() removes it).
 * "-" is standard output and a character device is written directly; an
 * input of the process, a directory, FIFO, socket or block device is refused. */
typedef struct {
  FILE *f;
  char tmp[4096];
  char path[4096];  /* where the data goes (a symbolic link resolved) */
  char shown[4096]; /* the path as given, for messages */
  int is_stdout, direct;
  int slot; /* in the table of temporaries, -1 if none */
} st_atomic_file;
sidetrack_status st_atomic_open(st_atomic_file *af, const char *path, char *msg, size_t msglen);
sidetrack_status st_atomic_commit(st_atomic_file *af, char *msg, size_t msglen);
void st_atomic_abort(st_atomic_file *af);
/* A failed write: message with errno, abort; returns SIDETRACK_EIO. */
sidetrack_status st_atomic_write_error(st_atomic_file *af, char *msg, size_t msglen);
/* Check an output path (not "-"): resolved gets the file to write (a link
 * followed), direct = 1 for a character device. */
sidetrack_status st_output_check(const char *path, char *resolved, size_t rn, int *direct, char *msg,
                                 size_t msglen);
/* A temporary file of another writer (plot.c), removed by
 * sidetrack_remove_temporaries(); returns a slot (or -1) for release. */
int st_temp_register(const char *path);
void st_temp_release(int slot);

/* Inputs: open a file for reading with O_NONBLOCK (a FIFO never blocks),
 * refuse what is not a regular file ("cannot open: ...", "cannot read: is a
 * FIFO, not a regular file"), note it as an input of the process (outputs
 * may not replace it). */
struct stat;
sidetrack_status st_open_input(const char *path, int *fd, struct stat *sb, char *why, size_t whylen);
void st_input_note(const char *path, const struct stat *sb);
const char *st_file_kind(unsigned mode);

/* Interrupt and wall-clock guard of the simulation running on this thread:
 * st_guard_begin at the start of a simulation (simulate.c), st_guard_check
 * once per integrator step (integrate.c): SIDETRACK_EINTERRUPTED after
 * sidetrack_interrupt(), SIDETRACK_ESTEPS past simulation.max_wall_time. */
void st_guard_begin(double max_wall_time);
sidetrack_status st_guard_check(int stage, double t, double T, char *msg, size_t msglen);

/* Write text and a newline to path atomically ("-": standard output). */
sidetrack_status st_write_text(const char *path, const char *text, char *msg, size_t msglen);

/* mkdir -p; EIO with the reason in msg. */
sidetrack_status st_mkdirs(const char *dir, char *msg, size_t msglen);

/* Number of online cores (>= 1). */
unsigned st_ncores(void);

/* The journal digest of parameters p with nkeys keys varied (problem.c):
 * FNV-1a 64 over "KEY=VALUE\n" of every other key of the table, then
 * "design:KEY\n" per varied key; sidetrack_problem_digest() is this with
 * the [design] keys. */
void st_digest_params(const sidetrack_params *p, size_t nkeys, const char *const *keys, char out[17]);

/* One evaluation of validated parameters (optimise.c): fn(ud_or_sim, ...)
 * when fn is set, else the full simulation on the simulator ud_or_sim;
 * a non-finite metric is a failure (ENONFINITE) naming the metric. */
sidetrack_status st_evaluate(sidetrack_evaluator_fn fn, void *ud_or_sim, const sidetrack_params *p,
                             double *metrics, long *steps, long *rhs, char *reason, size_t n);
/* journal.c: the objective and constraint definitions a journal's
 * objective/feasible columns were computed with ("minimize overcut_mm;
 * clearance_mm >= 10"): recorded on first use; a journal holding rows
 * computed for other definitions is refused (EINVAL, message in msg). */
sidetrack_status st_journal_definitions(sidetrack_journal j, const char *defs, char *msg, size_t msglen);

/* A journal meta row (journal.c); the run's --set assignments and problem
 * files with their SHA-256, as one JSON line (problem.c). */
sidetrack_status st_journal_set_meta(sidetrack_journal j, const char *key, const char *value);
void st_problem_source(const sidetrack_problem pb, char *buf, size_t n);

/* Read access to an optimiser's definition (optimise.c), for output.c. */
size_t st_opt_nconstraints(const sidetrack_opt opt);
const sidetrack_constraint *st_opt_constraint(const sidetrack_opt opt, size_t i);
const sidetrack_design_var *st_opt_design(const sidetrack_opt opt, size_t i);
const sidetrack_objective *st_opt_objective(const sidetrack_opt opt);
const char *st_opt_algorithm(const sidetrack_opt opt);
unsigned long st_opt_seed(const sidetrack_opt opt);
const char *st_opt_journal(const sidetrack_opt opt);
void st_opt_definitions(const sidetrack_opt opt, char *buf, size_t n);

/* Hooks of optimise.c for pareto.c: a weighted objective (f = sum w_k
 * m_k / scale_k, minimised; signs in w), an extra (epsilon) constraint, a
 * warm start design, a journal shared by several optimisers. */
sidetrack_status st_opt_set_terms(sidetrack_opt opt, int n, const int *metric, const double *w,
                                  const double *scale);
sidetrack_status st_opt_set_objective(sidetrack_opt opt, const sidetrack_objective *o);
sidetrack_status st_opt_add_constraint(sidetrack_opt opt, const sidetrack_constraint *c);
void st_opt_set_start_design(sidetrack_opt opt, const double *x);
void st_opt_share_journal(sidetrack_opt opt, sidetrack_journal j, int start_offset);
/* A robust problem's uq shared by several optimisers (pareto), borrowed:
 * its journal and evaluator are the owner's. */
void st_opt_share_robust(sidetrack_opt opt, sidetrack_uq uq);

/* verify.c: the reading half of sidetrack_verify_file. Reads RESULT.json of
 * `optimise` (best) or `pareto` (front[point]), loads and validates the
 * problem it names (as written, else next to the JSON) and checks the
 * objective names and design keys against it; never simulates. On success
 * *out owns the problem and the design (free with st_verify_input_free);
 * on failure *out is empty and msg holds the one-line reason. */
/* base metrics plus the statistics a robust problem names (ST_MAX_PMETRICS) */
#define ST_VERIFY_MAXM 96
typedef struct {
  sidetrack_problem pb;           /* loaded and validated */
  double *design;                 /* SI values in the problem's design order (ndesign, >= 1 allocated) */
  double metrics[ST_VERIFY_MAXM]; /* the reported metrics, sidetrack_problem_metric_count() of them */
  int front_point;                /* 1: a pareto front point, 0: an optimise best */
} st_verify_input;
sidetrack_status st_verify_read(const char *path, long point, st_verify_input *out, char *msg, size_t msglen);
void st_verify_input_free(st_verify_input *in);

/* ---- uncertainty and calibration (uq.c, calibrate.c) */
#define ST_MAX_UNCERTAIN 16
#define ST_MAX_PMETRICS 64
/* The statistic metrics of a problem's metric list (the entries after the
 * base metrics): base metric index and statistic name of each. */
typedef struct {
  size_t n;
  int base[ST_MAX_PMETRICS];
  char stat[ST_MAX_PMETRICS][16];
} st_stat_list;
void st_stat_list_of(const sidetrack_problem pb, st_stat_list *out);
/* out[j] = statistic j of l over ns samples, every one successful: sm holds
 * ns rows of nm base metrics. ENOMEM, or EKEY for a bad statistic. */
sidetrack_status st_stat_list_eval(const st_stat_list *l, size_t ns, const double *sm, size_t nm,
                                   double *out);
/* One [uncertain] line: KEY = DIST(ARGS) in the key's unit syntax. */
sidetrack_status st_parse_uncertain(const char *key, const char *value, sidetrack_uncertain_var *u, char *why,
                                    size_t whylen);
/* One [uncertain] option (samples, sampling, seed). */
sidetrack_status st_uq_set_option(sidetrack_uq_options *o, const char *name, const char *value, char *why,
                                  size_t whylen);
/* The robust evaluation (optimise.c): the problem metrics of design x (the
 * nominal base metrics, then the statistics) from one batch over the
 * samples; *all_cached when every row came from the journal. */
sidetrack_status st_uq_eval_design(sidetrack_uq uq, const double *x, double *metrics, int *all_cached,
                                   char *reason, size_t reasonlen);
/* Design value k of the last run (fallback before any run), and the
 * failure reason of sample i of the last run. */
double st_uq_design_value(const sidetrack_uq uq, size_t k, double fallback);
const char *st_uq_reason(const sidetrack_uq uq, size_t i);
/* Open the uq batch's journal without evaluating (optimise.c on ranks). */
sidetrack_status st_uq_open_journal(sidetrack_uq uq, char *msg, size_t msglen);
/* Write a JSON document (consumed) atomically, "-": standard output. */
struct json_t;
sidetrack_status st_write_json_doc(const char *path, struct json_t *root, char *msg, size_t msglen);

/* verify_uq.c: the robust evaluation step of verify.c. A uq batch over the
 * problem's samples (no journal; jobs threads) whose every simulation runs
 * at settings' rtol, atol, method, duration and max_steps. st_vuq_eval:
 * the problem metrics of design x (sidetrack_problem_metric_count: the
 * nominal base metrics, then the statistics) and, when scale is not NULL,
 * per metric the magnitude a relative per-simulation error applies to
 * (|value| for a base metric; max over the samples of |base metric| for a
 * statistic, times sqrt(n / (n - 1)) for a std; derivation in
 * verify_uq.c). st_vuq_twice: the same on twice the samples (the handle
 * keeps them). */
typedef struct st_vuq st_vuq;
st_vuq *st_vuq_create(const sidetrack_problem pb, sidetrack_evaluator_fn eval, void *eval_ud, int jobs,
                      char *msg, size_t msglen);
void st_vuq_destroy(st_vuq *r);
long st_vuq_samples(const st_vuq *r);
sidetrack_status st_vuq_eval(st_vuq *r, const sidetrack_params *settings, const double *x, double *m,
                             double *scale, char *reason, size_t n);
sidetrack_status st_vuq_twice(st_vuq *r, const sidetrack_params *settings, const double *x, double *m,
                              long *nsamples, char *reason, size_t n);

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
} st_plot_panel;
/* (takes the lock itself: not between st_plot_begin and st_plot_end) */
sidetrack_status st_plot_write(const char *dir, const char *name, int width, int height,
                               const st_plot_panel *panels, int npanels, char *msg, size_t msglen);

#endif
