/*
 * main.c -- the `sidetrack` command line: a pure client of sidetrack.h.
 *
 * Exit status: 0 success, 1 the simulation failed (solver, step budget),
 * 2 bad input (usage, problem file, values, output paths). Every error is
 * one line on stderr: "sidetrack: MESSAGE". Output files are written only
 * after a successful run, each through a temporary file and a rename.
 */
#define _POSIX_C_SOURCE 200809L
#include "sidetrack.h"

#include <errno.h>
#include <math.h>
#include <signal.h>
#include <time.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#ifdef SIDETRACK_HAVE_MPI
#include <mpi.h>
#endif

enum { EXIT_FAIL = 1, EXIT_USAGE = 2 };

static int fail(int code, const char *msg) {
  fprintf(stderr, "sidetrack: %s\n", msg);
  return code;
}

static void usage(FILE *f) {
  fprintf(f,
          "usage: sidetrack simulate PROBLEM [--set KEY=VALUE]... [--json PATH|-] [--csv DIR]\n"
          "                          [--plot DIR]\n"
          "       sidetrack optimise PROBLEM [--algorithm A] [--max-evaluations N] [--seed S]\n"
          "                          [--starts N] [--jobs N] [--journal FILE] [--resume]\n"
          "                          [--json PATH|-] [--set KEY=VALUE]... [--quiet]\n"
          "                          [--verify]\n"
          "       sidetrack pareto PROBLEM [--points N] [--method epsilon|weighted] [--jobs N]\n"
          "                          [--journal FILE] [--resume] [--json PATH|-] [--plot PATH]\n"
          "                          [--csv PATH] [--algorithm A] [--max-evaluations N]\n"
          "                          [--set KEY=VALUE]... [--quiet]\n"
          "       sidetrack verify RESULT.json [--point I] [--json PATH|-]\n"
          "       sidetrack journal FILE [--csv PATH|-]\n"
          "       sidetrack keys            list every problem-file key, its SI unit and source\n"
          "       sidetrack --version | --help\n"
          "\n"
          "simulate  runs the three milling stages of PROBLEM (an INI problem file), the\n"
          "          stage-3 beam-column and the window model of Eq. 59, and prints a summary.\n"
          "  --set KEY=VALUE  override a key, e.g. --set \"tool.L2=250 mm\" (bare number = SI)\n"
          "  --json PATH|-    write the result as JSON (\"-\": JSON is all of standard output)\n"
          "  --csv DIR        write stage1.csv, stage2.csv, stage3.csv time series\n"
          "  --plot DIR       draw the paper's figures (PNG and SVG)\n"
          "\n"
          "optimise  searches the [design] variables of PROBLEM for the best [objective]\n"
          "          under its [constraints] with NLopt; every evaluation goes to an SQLite\n"
          "          journal (default NAME.journal.sqlite next to --json or in the working\n"
          "          directory); --resume answers evaluations already journaled from it.\n"
          "  --algorithm A    cobyla (default), neldermead, sbplx, bobyqa, direct, crs2, isres,\n"
          "                   mlsl\n"
          "  --starts N       N local searches from seeded start points, run on --jobs threads\n"
          "                   (default: one per core)\n"
          "  --seed S         seed of the stochastic algorithms and of the start points\n"
          "  --verify         re-simulate the best design at the end (see verify)\n"
          "pareto    traces the front of PROBLEM's two objectives: the anchors (each\n"
          "          objective alone), then --points - 2 sub-problems (epsilon bounds or\n"
          "          weights between them) on --jobs threads; under mpirun the\n"
          "          sub-problems are spread over the ranks and rank 0 merges\n"
          "verify    re-simulates an optimum (optimise JSON) or a front point (pareto\n"
          "          JSON, --point I): same settings, tighter tolerances, the other\n"
          "          integrator, twice the duration, +-1 %% of each range;\n"
          "          exit 0 verified, 1 not\n"
          "journal   lists a journal, or exports it as CSV\n"
          "exit status: 0 ok, 1 simulation failed or no feasible design, 2 bad input,\n"
          "             130 interrupted (Ctrl-C; the journal is kept, --resume continues)\n");
}

/* Fail early, before computing, when an output file cannot be created. */
static int probe_file(const char *path, char *msg, size_t n) {
  if (strcmp(path, "-") == 0) return 0;
  struct stat sb;
  if (stat(path, &sb) == 0 && S_ISDIR(sb.st_mode)) {
    snprintf(msg, n, "%s: is a directory, not a file", path);
    return -1;
  }
  char tmp[4200];
  snprintf(tmp, sizeof tmp, "%s.tmp.%ld", path, (long)getpid());
  FILE *f = fopen(tmp, "w");
  if (!f) {
    snprintf(msg, n, "%s: cannot write: %s", path, strerror(errno));
    return -1;
  }
  fclose(f);
  remove(tmp);
  return 0;
}

/* A directory that exists and is writable, or can be made (mkdir -p): its
 * nearest existing ancestor must be a writable directory. */
static int probe_dir(const char *dir, char *msg, size_t n) {
  char path[4096];
  snprintf(path, sizeof path, "%s", dir);
  for (;;) {
    struct stat sb;
    if (stat(path, &sb) == 0) {
      if (!S_ISDIR(sb.st_mode)) {
        snprintf(msg, n, "%.400s: %.400s is not a directory", dir, path);
        return -1;
      }
      if (access(path, W_OK) != 0) {
        snprintf(msg, n, "%.400s: cannot write in %.400s: %.100s", dir, path, strerror(errno));
        return -1;
      }
      return 0;
    }
    char *slash = strrchr(path, '/');
    while (slash && slash > path && slash[1] == '\0') { /* trailing slashes */
      *slash = '\0';
      slash = strrchr(path, '/');
    }
    if (!slash)
      snprintf(path, sizeof path, ".");
    else if (slash == path)
      path[1] = '\0';
    else
      *slash = '\0';
  }
}

static void print_summary(FILE *f, const char *path, const sidetrack_params *p, const sidetrack_result *r) {
  const sidetrack_metrics *m = &r->metrics;
  fprintf(f, "sidetrack %s: %s (method %s, rtol %g, %g s per stage)\n\n", SIDETRACK_VERSION, path,
          p->method == SIDETRACK_CVODE ? "cvode" : "erk", p->rtol, p->duration);
  fprintf(f, "  %-28s %14s\n", "metric", "value");
  fprintf(f, "  %-28s %14.6f mm\n", "overcut (w1 + w2 + w3)", m->overcut * 1e3);
  fprintf(f, "  %-28s %14.6f mm\n", "w1 (stage 1, window mill)", m->w1 * 1e3);
  fprintf(f, "  %-28s %14.6f mm\n", "w2 (stage 2, pilot mill)", m->w2 * 1e3);
  fprintf(f, "  %-28s %14.6e mm\n", "w3 (stage 3, watermelon)", m->w3 * 1e3);
  fprintf(f, "  %-28s %14.4f mm\n", "ideal width (Eq. 59 max)", m->ideal_width * 1e3);
  fprintf(f, "  %-28s %14.4f mm\n", "final width", m->final_width * 1e3);
  fprintf(f, "  %-28s %14.4f mm%s\n", "clearance", m->clearance * 1e3,
          m->clearance < 0 ? "  (casing contact)" : "");
  fprintf(f, "  %-28s %14.4f m/h\n", "ROP (Eq. 57)", m->rop * 3600.0);
  fprintf(f, "  %-28s %14.4f m\n", "window length", m->window_length);
  fprintf(f, "  %-28s %14.4f h\n", "milling time", m->milling_time / 3600.0);
  fprintf(f, "  %-28s %14.3f N*m\n", "peak bit torque", m->peak_bit_torque);
  fprintf(f, "  %-28s %14.3f\n", "stick-slip", m->stick_slip);
  fprintf(f, "\n  %-5s %-4s %11s %11s %10s %10s %10s %8s %9s %7s\n", "stage", "node", "max|x| mm",
          "max rho mm", "min w", "max w", "mean WOB", "max|Tb|", "steps", "wall s");
  for (int s = 0; s < SIDETRACK_NSTAGES; s++) {
    const sidetrack_stage_result *st = &r->stage[s];
    char node[8] = "-";
    double mx = 0, mr = 0;
    for (int i = 0; i <= st->nfree; i++) {
      if (st->nfree > 0 && i == st->nfree) break;
      if (st->nfree > 0) {
        snprintf(node, sizeof node, "%c", st->nodes[i].name);
        mx = st->nodes[i].max_abs_x * 1e3;
        mr = st->nodes[i].max_radius * 1e3;
      }
      if (i == 0)
        fprintf(f, "  %-5d %-4s %11.6f %11.6f %10.2f %10.2f %10.1f %8.2f %9ld %7.3f\n", st->stage, node, mx,
                mr, st->tip_min_speed, st->tip_max_speed, st->mean_wob, st->max_abs_bit_torque, st->steps,
                st->wall_s);
      else
        fprintf(f, "  %-5s %-4s %11.6f %11.6f\n", "", node, mx, mr);
      if (st->nfree == 0) break;
    }
  }
  const sidetrack_static_result *b = &r->stage3_static;
  fprintf(f,
          "\n  stage-3 beam-column: P %.1f N, T %.3f N*m, F_lat %.1f N -> x(A) %.4e mm, "
          "y(A) %.4f mm, y(tip) %.4f mm\n",
          b->P, b->T, b->F_lat, b->x_at_A * 1e3, b->y_at_A * 1e3, b->y_tip * 1e3);
}

/* Load PROBLEM and apply every "--set KEY=VALUE" of argv; then validate. */
static int load_problem(sidetrack_problem pb, const char *problem, int argc, char **argv, int study) {
  if (sidetrack_problem_load(pb, problem) != SIDETRACK_OK)
    return fail(EXIT_USAGE, sidetrack_problem_errmsg(pb));
  for (int i = 0; i + 1 < argc; i++)
    if (strcmp(argv[i], "--set") == 0 && sidetrack_problem_set(pb, argv[++i]) != SIDETRACK_OK)
      return fail(EXIT_USAGE, sidetrack_problem_errmsg(pb));
  sidetrack_status st = study ? sidetrack_problem_validate(pb) : sidetrack_problem_validate_model(pb);
  if (st != SIDETRACK_OK) return fail(EXIT_USAGE, sidetrack_problem_errmsg(pb));
  return 0;
}

static int cmd_keys(void) {
  for (size_t i = 0; i < sidetrack_param_count(); i++) {
    const sidetrack_param_info *k = sidetrack_param_at(i);
    sidetrack_params p;
    char v[64];
    double x;
    sidetrack_params_preset(&p, "paper");
    if (sidetrack_params_get(&p, k->key, &x) == SIDETRACK_OK)
      snprintf(v, sizeof v, "%.10g", x);
    else
      sidetrack_params_format(&p, k->key, v, sizeof v);
    printf("%-30s %-22s %-12s %s\n", k->key, v, k->choices ? k->choices : k->si_unit, k->help);
  }
  return 0;
}

static int cmd_simulate(int argc, char **argv) {
  const char *problem = NULL, *json = NULL, *csv = NULL, *plot = NULL;
  char msg[1024];
  sidetrack_problem pb = sidetrack_problem_create();
  if (!pb) return fail(EXIT_FAIL, "out of memory");
  /* first pass: options; --set needs the problem loaded first */
  for (int i = 0; i < argc; i++) {
    const char *a = argv[i];
    if (strcmp(a, "--set") == 0 || strcmp(a, "--json") == 0 || strcmp(a, "--csv") == 0 ||
        strcmp(a, "--plot") == 0) {
      if (i + 1 >= argc) {
        snprintf(msg, sizeof msg, "%s: missing argument (see sidetrack --help)", a);
        sidetrack_problem_destroy(pb);
        return fail(EXIT_USAGE, msg);
      }
      const char *v = argv[++i];
      if (strcmp(a, "--json") == 0)
        json = v;
      else if (strcmp(a, "--csv") == 0)
        csv = v;
      else if (strcmp(a, "--plot") == 0)
        plot = v;
    } else if (a[0] == '-' && a[1] != '\0') {
      snprintf(msg, sizeof msg, "%s: unknown option (see sidetrack --help)", a);
      sidetrack_problem_destroy(pb);
      return fail(EXIT_USAGE, msg);
    } else if (!problem) {
      problem = a;
    } else {
      snprintf(msg, sizeof msg, "%s: unexpected argument, PROBLEM is already %s", a, problem);
      sidetrack_problem_destroy(pb);
      return fail(EXIT_USAGE, msg);
    }
  }
  if (!problem) {
    sidetrack_problem_destroy(pb);
    return fail(EXIT_USAGE, "simulate: missing PROBLEM file (see sidetrack --help)");
  }
  int code = 0;
  sidetrack_sim sim = NULL;
  if ((code = load_problem(pb, problem, argc, argv, 0)) != 0) goto done;
  if ((json && probe_file(json, msg, sizeof msg) != 0) || (csv && probe_dir(csv, msg, sizeof msg) != 0) ||
      (plot && probe_dir(plot, msg, sizeof msg) != 0)) {
    code = fail(EXIT_USAGE, msg);
    goto done;
  }
  const sidetrack_params *p = sidetrack_problem_params(pb);
  sim = sidetrack_sim_create();
  if (!sim) {
    code = fail(EXIT_FAIL, "cannot create the simulator");
    goto done;
  }
  sidetrack_sim_set_record(sim, csv || plot);
  sidetrack_result res;
  sidetrack_status st = sidetrack_sim_run(sim, p, &res);
  if (st != SIDETRACK_OK) {
    snprintf(msg, sizeof msg, "%s: %s", problem, sidetrack_sim_errmsg(sim));
    code = fail(st == SIDETRACK_EINVAL || st == SIDETRACK_EGEOMETRY ? EXIT_USAGE : EXIT_FAIL, msg);
    goto done;
  }
  int json_stdout = json && strcmp(json, "-") == 0;
  if (json && sidetrack_write_json(json, p, &res, msg, sizeof msg) != SIDETRACK_OK) {
    code = fail(EXIT_USAGE, msg);
    goto done;
  }
  /* a later output that fails takes the earlier ones with it */
  if (csv && sidetrack_write_csv(csv, sim, msg, sizeof msg) != SIDETRACK_OK) {
    if (json && !json_stdout) remove(json);
    code = fail(EXIT_USAGE, msg);
    goto done;
  }
  if (plot && sidetrack_write_plots(plot, sim, p, &res, msg, sizeof msg) != SIDETRACK_OK) {
    if (json && !json_stdout) remove(json);
    for (int s3 = 1; csv && s3 <= SIDETRACK_NSTAGES; s3++) {
      char f[4200];
      snprintf(f, sizeof f, "%s/stage%d.csv", csv, s3);
      remove(f);
    }
    code = fail(EXIT_USAGE, msg);
    goto done;
  }
  if (!json_stdout) print_summary(stdout, problem, p, &res);
done:
  sidetrack_sim_destroy(sim);
  sidetrack_problem_destroy(pb);
  return code;
}

/* ------------------------------------------------------------------ verify */

static void print_verify(FILE *f, const sidetrack_verify_report *rep) {
  fprintf(f, "\n  %-17s %-50s %16s %16s %11s %10s  %s\n", "check", "quantity", "reference", "value",
          "difference", "tolerance", "result");
  for (size_t i = 0; i < rep->nchecks; i++) {
    const sidetrack_verify_check *c = &rep->checks[i];
    fprintf(f, "  %-17s %-50s %16.10g %16.10g %11.3e %10.3e  %s\n", c->check, c->quantity, c->reference,
            c->value, c->diff, c->tolerance, c->pass ? "pass" : "FAIL");
  }
  fprintf(f, "\n  active constraints: %s\n  verified: %s (tolerance %.3g relative)\n",
          rep->active[0] ? rep->active : "none", rep->verified ? "yes" : "NO", rep->tolerance);
}

/* ---------------------------------------------------------------- optimise */

static sidetrack_opt g_opt; /* for the SIGINT handler */

static void on_sigint(int sig) {
  (void)sig;
  sidetrack_opt_stop(g_opt);
}

typedef struct {
  int live;
  struct timespec t0;
  const char *unit;
} progress_state;

static double elapsed(const struct timespec *t0) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)(t.tv_sec - t0->tv_sec) + 1e-9 * (double)(t.tv_nsec - t0->tv_nsec);
}

static void on_progress(void *ud, const sidetrack_evaluation *ev, long done, long limit, double best,
                        int feasible) {
  progress_state *ps = ud;
  (void)ev;
  if (!ps->live) return;
  double e = elapsed(&ps->t0);
  fprintf(stderr, "\r  evaluation %ld/%ld  best %.6g%s  %.1f eval/s  %02d:%02d   ", done, limit, best,
          isnan(best) ? ""
          : feasible  ? " (feasible)"
                      : " (infeasible)",
          e > 0 ? (double)done / e : 0.0, (int)(e / 60), (int)e % 60);
  fflush(stderr);
}

/* Default journal: next to the JSON output, else next to the problem file's
 * name in the working directory: NAME.journal.sqlite. */
static void default_journal(const char *problem, const char *json, char *out, size_t n) {
  int beside_json = json && strcmp(json, "-") != 0;
  const char *path = beside_json ? json : problem;
  const char *slash = strrchr(path, '/');
  const char *name = slash ? slash + 1 : path;
  const char *dot = strrchr(name, '.');
  size_t stem = dot && dot != name ? (size_t)(dot - name) : strlen(name);
  size_t dir = beside_json ? (size_t)(name - path) : 0; /* keep the JSON's directory */
  snprintf(out, n, "%.*s%.*s.journal.sqlite", (int)dir, path, (int)stem, name);
}

static void print_opt_summary(FILE *f, const sidetrack_problem pb, const sidetrack_opt_result *r,
                              const char *algorithm, const char *journal) {
  const sidetrack_objective *ob = sidetrack_problem_objective(pb, 0);
  int oi = sidetrack_metric_index(ob->metric);
  fprintf(f, "\nsidetrack optimise %s: %s, %s %s\n", sidetrack_problem_path(pb), algorithm,
          ob->sense == SIDETRACK_MAXIMIZE ? "maximise" : "minimise", ob->metric);
  if (r->best_id == 0) {
    fprintf(f, "  no evaluation succeeded: there is no best design (see the journal's reasons)\n");
    fprintf(f, "  status %s; %ld evaluations (%ld failed)\n  journal %s\n", r->status, r->evaluations,
            r->failed_evaluations, journal);
    return;
  }
  fprintf(f, "  %-30s %22s %22s\n", "design variable (SI)", "start", "best");
  for (size_t i = 0; i < r->ndesign; i++)
    fprintf(f, "  %-30s %22.10g %22.10g\n", sidetrack_problem_design(pb, i)->key, r->start_design[i],
            r->best_design[i]);
  if (r->start_ok)
    fprintf(f, "  %-30s %22.10g %22.10g\n", ob->metric, r->start_metrics[oi], r->best_objective);
  else
    fprintf(f, "  %-30s %22s %22.10g\n", ob->metric, "(failed)", r->best_objective);
  fprintf(f, "\n  %-30s %4s %12s %16s %14s  %s\n", "constraint", "", "bound", "best value", "margin", "ok");
  for (size_t i = 0; i < sidetrack_problem_nconstraints(pb); i++) {
    const sidetrack_constraint *c = sidetrack_problem_constraint(pb, i);
    double v = r->best_constraints[i];
    double margin = c->op == SIDETRACK_LE ? c->bound - v : v - c->bound;
    fprintf(f, "  %-30s %4s %12.6g %16.10g %14.6g  %s\n", c->metric,
            c->op == SIDETRACK_LE ? "<=" : ">=", c->bound, v, margin, margin >= 0 ? "yes" : "NO");
  }
  fprintf(f, "\n  status %s; %ld evaluations (%ld from the journal, %ld failed), %.2f s; %s\n", r->status,
          r->evaluations, r->cached_evaluations, r->failed_evaluations, r->wall_s,
          r->feasible ? "best design is feasible" : "NO FEASIBLE DESIGN FOUND (least violating shown)");
  fprintf(f, "  journal %s\n", journal);
}

static int cmd_optimise(int argc, char **argv) {
  const char *problem = NULL, *json = NULL, *journal = NULL, *algorithm = NULL;
  long maxeval = 0, starts = 0, jobs = 0;
  unsigned long seed = 0;
  int have_seed = 0, resume = 0, quiet = 0, verify = 0;
  char msg[1024];
  for (int i = 0; i < argc; i++) {
    const char *a = argv[i];
    int takes = strcmp(a, "--set") == 0 || strcmp(a, "--json") == 0 || strcmp(a, "--journal") == 0 ||
                strcmp(a, "--algorithm") == 0 || strcmp(a, "--max-evaluations") == 0 ||
                strcmp(a, "--seed") == 0 || strcmp(a, "--starts") == 0 || strcmp(a, "--jobs") == 0;
    if (takes) {
      if (i + 1 >= argc) {
        snprintf(msg, sizeof msg, "%s: missing argument (see sidetrack --help)", a);
        return fail(EXIT_USAGE, msg);
      }
      const char *v = argv[++i];
      char *end = NULL;
      if (strcmp(a, "--json") == 0)
        json = v;
      else if (strcmp(a, "--journal") == 0)
        journal = v;
      else if (strcmp(a, "--algorithm") == 0)
        algorithm = v;
      else if (strcmp(a, "--set") != 0) {
        errno = 0;
        unsigned long long n = strtoull(v, &end, 10);
        if (!*v || *end || errno || v[0] == '-' || (strcmp(a, "--seed") != 0 && n == 0) ||
            (strcmp(a, "--seed") != 0 && n > 100000000ULL)) {
          snprintf(msg, sizeof msg, "%s %s: expected a %s integer", a, v,
                   strcmp(a, "--seed") == 0 ? "non-negative" : "positive");
          return fail(EXIT_USAGE, msg);
        }
        if (strcmp(a, "--seed") == 0)
          seed = (unsigned long)n, have_seed = 1;
        else if (strcmp(a, "--max-evaluations") == 0)
          maxeval = (long)n;
        else if (strcmp(a, "--starts") == 0)
          starts = (long)n;
        else
          jobs = (long)n;
      }
    } else if (strcmp(a, "--resume") == 0) {
      resume = 1;
    } else if (strcmp(a, "--quiet") == 0) {
      quiet = 1;
    } else if (strcmp(a, "--verify") == 0) {
      verify = 1;
    } else if (a[0] == '-' && a[1] != '\0') {
      snprintf(msg, sizeof msg, "%s: unknown option (see sidetrack --help)", a);
      return fail(EXIT_USAGE, msg);
    } else if (!problem) {
      problem = a;
    } else {
      snprintf(msg, sizeof msg, "%s: unexpected argument, PROBLEM is already %s", a, problem);
      return fail(EXIT_USAGE, msg);
    }
  }
  if (!problem) return fail(EXIT_USAGE, "optimise: missing PROBLEM file (see sidetrack --help)");
  sidetrack_problem pb = sidetrack_problem_create();
  sidetrack_opt opt = NULL;
  int code = load_problem(pb, problem, argc, argv, 1);
  if (code) goto done;
  if (sidetrack_problem_ndesign(pb) == 0 || sidetrack_problem_nobjectives(pb) == 0) {
    snprintf(msg, sizeof msg, "%s: no [design] variables or no [objective]: nothing to optimise", problem);
    code = fail(EXIT_USAGE, msg);
    goto done;
  }
  char jpath[4096];
  if (journal)
    snprintf(jpath, sizeof jpath, "%s", journal);
  else
    default_journal(problem, json, jpath, sizeof jpath);
  if (json && probe_file(json, msg, sizeof msg) != 0) {
    code = fail(EXIT_USAGE, msg);
    goto done;
  }
  opt = sidetrack_opt_create(pb);
  if (!opt) {
    code = fail(EXIT_FAIL, "cannot create the optimiser");
    goto done;
  }
  const sidetrack_optimiser_options *oo = sidetrack_problem_optimiser(pb);
  long nstarts = starts ? starts : oo->starts;
  long ncores = sysconf(_SC_NPROCESSORS_ONLN);
  if ((algorithm && sidetrack_opt_set_algorithm(opt, algorithm) != SIDETRACK_OK) ||
      (maxeval && sidetrack_opt_set_max_evaluations(opt, maxeval) != SIDETRACK_OK) ||
      (have_seed && sidetrack_opt_set_seed(opt, seed) != SIDETRACK_OK) ||
      sidetrack_opt_set_starts(opt, (int)nstarts, (int)(jobs ? jobs : (ncores > 0 ? ncores : 1))) !=
          SIDETRACK_OK) {
    snprintf(msg, sizeof msg, "%s: %s", problem, sidetrack_opt_errmsg(opt));
    code = fail(EXIT_USAGE, msg);
    goto done;
  }
  sidetrack_opt_set_journal(opt, jpath, resume);
  progress_state ps = {isatty(2) && !quiet, {0, 0}, ""};
  clock_gettime(CLOCK_MONOTONIC, &ps.t0);
  sidetrack_opt_set_progress(opt, on_progress, &ps);
  g_opt = opt;
  struct sigaction sa, old;
  memset(&sa, 0, sizeof sa);
  sa.sa_handler = on_sigint;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, &old);
  sidetrack_opt_result res;
  sidetrack_status st = sidetrack_opt_run(opt, &res);
  sigaction(SIGINT, &old, NULL);
  if (ps.live) fputc('\n', stderr);
  if (st != SIDETRACK_OK && res.evaluations == 0) {
    snprintf(msg, sizeof msg, "%s", sidetrack_opt_errmsg(opt));
    code = fail(st == SIDETRACK_EINVAL || st == SIDETRACK_EIO ? EXIT_USAGE : EXIT_FAIL, msg);
    goto done;
  }
  int json_stdout = json && strcmp(json, "-") == 0;
  if (st == SIDETRACK_OK && !res.stopped && json &&
      sidetrack_write_opt_json(json, pb, opt, &res, msg, sizeof msg) != SIDETRACK_OK) {
    code = fail(EXIT_USAGE, msg);
    goto done;
  }
  if (!json_stdout || st != SIDETRACK_OK || res.stopped)
    print_opt_summary(json_stdout ? stderr : stdout, pb, &res, algorithm ? algorithm : oo->algorithm, jpath);
  if (st != SIDETRACK_OK) {
    snprintf(msg, sizeof msg, "%s: %s", problem, sidetrack_opt_errmsg(opt));
    code = fail(EXIT_FAIL, msg);
  } else if (res.stopped) {
    code = fail(130, "interrupted: the journal keeps every finished evaluation; rerun with --resume");
  } else if (!res.feasible) {
    code = fail(EXIT_FAIL, "no feasible design found");
  } else if (verify) {
    sidetrack_verify_report rep;
    memset(&rep, 0, sizeof rep);
    if (sidetrack_verify_design(pb, res.best_design, res.best_metrics, 0, NULL, NULL, &rep, msg,
                                sizeof msg) != SIDETRACK_OK) {
      code = fail(EXIT_FAIL, msg);
    } else {
      print_verify(json_stdout ? stderr : stdout, &rep);
      if (!rep.verified) code = fail(EXIT_FAIL, "the best design did not verify");
    }
    sidetrack_verify_report_free(&rep);
  }
done:
  g_opt = NULL;
  sidetrack_opt_destroy(opt);
  sidetrack_problem_destroy(pb);
  return code;
}

static int cmd_journal(int argc, char **argv) {
  const char *path = NULL, *csv = NULL;
  char msg[1024];
  for (int i = 0; i < argc; i++) {
    if (strcmp(argv[i], "--csv") == 0) {
      if (i + 1 >= argc) return fail(EXIT_USAGE, "--csv: missing argument (PATH or -)");
      csv = argv[++i];
    } else if (argv[i][0] == '-' && argv[i][1]) {
      snprintf(msg, sizeof msg, "%s: unknown option (see sidetrack --help)", argv[i]);
      return fail(EXIT_USAGE, msg);
    } else if (!path) {
      path = argv[i];
    } else {
      return fail(EXIT_USAGE, "journal: one FILE only");
    }
  }
  if (!path) return fail(EXIT_USAGE, "journal: missing FILE (see sidetrack --help)");
  sidetrack_journal j = NULL;
  if (sidetrack_journal_open_read(&j, path, msg, sizeof msg) != SIDETRACK_OK) return fail(EXIT_USAGE, msg);
  int code = 0;
  if (csv && strcmp(csv, "-") != 0) {
    char tmp[4200];
    snprintf(tmp, sizeof tmp, "%s.tmp.%ld", csv, (long)getpid());
    FILE *f = fopen(tmp, "w");
    if (!f) {
      snprintf(msg, sizeof msg, "%s: cannot write: %s", csv, strerror(errno));
      code = fail(EXIT_USAGE, msg);
    } else if (sidetrack_journal_export(j, f, 1, msg, sizeof msg) != SIDETRACK_OK) {
      fclose(f);
      remove(tmp);
      code = fail(EXIT_FAIL, msg);
    } else if (fclose(f) != 0 || rename(tmp, csv) != 0) {
      remove(tmp);
      snprintf(msg, sizeof msg, "%s: cannot write: %s", csv, strerror(errno));
      code = fail(EXIT_USAGE, msg);
    }
  } else if (sidetrack_journal_export(j, stdout, csv != NULL, msg, sizeof msg) != SIDETRACK_OK) {
    code = fail(EXIT_FAIL, msg);
  }
  sidetrack_journal_close(j);
  return code;
}

static int cmd_verify(int argc, char **argv) {
  const char *path = NULL, *json = NULL;
  long point = -1;
  char msg[1024];
  for (int i = 0; i < argc; i++) {
    const char *a = argv[i];
    if (strcmp(a, "--json") == 0 || strcmp(a, "--point") == 0) {
      if (i + 1 >= argc) {
        snprintf(msg, sizeof msg, "%s: missing argument (see sidetrack --help)", a);
        return fail(EXIT_USAGE, msg);
      }
      const char *v = argv[++i];
      if (strcmp(a, "--json") == 0) {
        json = v;
      } else {
        char *end = NULL;
        errno = 0;
        point = strtol(v, &end, 10);
        if (!*v || *end || errno || point < 0) {
          snprintf(msg, sizeof msg, "--point %s: expected a front index 0, 1, ...", v);
          return fail(EXIT_USAGE, msg);
        }
      }
    } else if (a[0] == '-' && a[1] != '\0') {
      snprintf(msg, sizeof msg, "%s: unknown option (see sidetrack --help)", a);
      return fail(EXIT_USAGE, msg);
    } else if (!path) {
      path = a;
    } else {
      return fail(EXIT_USAGE, "verify: one RESULT.json only");
    }
  }
  if (!path) return fail(EXIT_USAGE, "verify: missing RESULT.json (see sidetrack --help)");
  if (json && probe_file(json, msg, sizeof msg) != 0) return fail(EXIT_USAGE, msg);
  sidetrack_verify_report rep;
  memset(&rep, 0, sizeof rep);
  sidetrack_status st = sidetrack_verify_file(path, point, &rep, msg, sizeof msg);
  if (st != SIDETRACK_OK) {
    sidetrack_verify_report_free(&rep);
    return fail(st == SIDETRACK_ESOLVER || st == SIDETRACK_ESTEPS ? EXIT_FAIL : EXIT_USAGE, msg);
  }
  int code = rep.verified ? 0 : EXIT_FAIL;
  if (json && sidetrack_write_verify_json(json, &rep, msg, sizeof msg) != SIDETRACK_OK)
    code = fail(EXIT_USAGE, msg);
  if (!json || strcmp(json, "-") != 0) {
    if (point >= 0)
      printf("sidetrack verify %s --point %ld\n", path, point);
    else
      printf("sidetrack verify %s\n", path);
    print_verify(stdout, &rep);
  }
  if (code == EXIT_FAIL) {
    size_t nfail = 0;
    for (size_t i = 0; i < rep.nchecks; i++) nfail += !rep.checks[i].pass;
    snprintf(msg, sizeof msg, "%s: not verified: %zu of %zu checks failed", path, nfail, rep.nchecks);
    fail(EXIT_FAIL, msg);
  }
  sidetrack_verify_report_free(&rep);
  return code;
}

/* ------------------------------------------------------------------ pareto */

#ifdef SIDETRACK_HAVE_MPI
static int mpi_share(void *ud, double *buf, size_t n, int root) {
  (void)ud;
  return MPI_Bcast(buf, (int)n, MPI_DOUBLE, root, MPI_COMM_WORLD) == MPI_SUCCESS ? 0 : -1;
}
#endif

static int cmd_pareto(int argc, char **argv) {
  const char *problem = NULL, *json = NULL, *journal = NULL, *plot = NULL, *csv = NULL, *algorithm = NULL;
  long points = 8, jobs = 0, maxeval = 0;
  int resume = 0, quiet = 0;
  sidetrack_pareto_method method = SIDETRACK_PARETO_EPSILON;
  char msg[1024];
  int rank = 0, nranks = 1;
#ifdef SIDETRACK_HAVE_MPI
  /* only under a launcher: a plain run stays free of MPI start-up */
  int use_mpi = getenv("OMPI_COMM_WORLD_SIZE") || getenv("PMI_SIZE") || getenv("PMIX_RANK");
  if (use_mpi) {
    MPI_Init(NULL, NULL);
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &nranks);
  }
#endif
  int code = 0;
  sidetrack_problem pb = sidetrack_problem_create();
  for (int i = 0; i < argc && !code; i++) {
    const char *a = argv[i];
    int takes = strcmp(a, "--set") == 0 || strcmp(a, "--json") == 0 || strcmp(a, "--journal") == 0 ||
                strcmp(a, "--plot") == 0 || strcmp(a, "--csv") == 0 || strcmp(a, "--points") == 0 ||
                strcmp(a, "--method") == 0 || strcmp(a, "--jobs") == 0 || strcmp(a, "--algorithm") == 0 ||
                strcmp(a, "--max-evaluations") == 0;
    if (takes) {
      if (i + 1 >= argc) {
        snprintf(msg, sizeof msg, "%s: missing argument (see sidetrack --help)", a);
        code = fail(EXIT_USAGE, msg);
        break;
      }
      const char *v = argv[++i];
      if (strcmp(a, "--json") == 0)
        json = v;
      else if (strcmp(a, "--journal") == 0)
        journal = v;
      else if (strcmp(a, "--plot") == 0)
        plot = v;
      else if (strcmp(a, "--csv") == 0)
        csv = v;
      else if (strcmp(a, "--algorithm") == 0)
        algorithm = v;
      else if (strcmp(a, "--method") == 0) {
        if (strcmp(v, "epsilon") == 0)
          method = SIDETRACK_PARETO_EPSILON;
        else if (strcmp(v, "weighted") == 0)
          method = SIDETRACK_PARETO_WEIGHTED;
        else {
          snprintf(msg, sizeof msg, "--method %s: expected epsilon or weighted", v);
          code = fail(EXIT_USAGE, msg);
        }
      } else if (strcmp(a, "--set") != 0) {
        char *end = NULL;
        errno = 0;
        long n = strtol(v, &end, 10);
        if (!*v || *end || errno || n < 1 || n > 100000000) {
          snprintf(msg, sizeof msg, "%s %s: expected a positive integer", a, v);
          code = fail(EXIT_USAGE, msg);
        } else if (strcmp(a, "--points") == 0)
          points = n;
        else if (strcmp(a, "--jobs") == 0)
          jobs = n;
        else
          maxeval = n;
      }
    } else if (strcmp(a, "--resume") == 0) {
      resume = 1;
    } else if (strcmp(a, "--quiet") == 0) {
      quiet = 1;
    } else if (a[0] == '-' && a[1] != '\0') {
      snprintf(msg, sizeof msg, "%s: unknown option (see sidetrack --help)", a);
      code = fail(EXIT_USAGE, msg);
    } else if (!problem) {
      problem = a;
    } else {
      snprintf(msg, sizeof msg, "%s: unexpected argument, PROBLEM is already %s", a, problem);
      code = fail(EXIT_USAGE, msg);
    }
  }
  if (!code && !problem) code = fail(EXIT_USAGE, "pareto: missing PROBLEM file (see sidetrack --help)");
  if (!code) code = load_problem(pb, problem, argc, argv, 1);
  if (!code && (sidetrack_problem_nobjectives(pb) != 2 || sidetrack_problem_ndesign(pb) == 0)) {
    snprintf(msg, sizeof msg, "%s: a Pareto problem needs [design] variables and two [objective] lines",
             problem);
    code = fail(EXIT_USAGE, msg);
  }
  if (!code && points < 2) code = fail(EXIT_USAGE, "--points: at least 2");
  sidetrack_optimiser_options *oo = code ? NULL : sidetrack_problem_optimiser_mut(pb);
  if (!code && algorithm) snprintf(oo->algorithm, sizeof oo->algorithm, "%s", algorithm);
  if (!code && maxeval) oo->max_evaluations = maxeval;
  if (!code && sidetrack_optimiser_options_validate(oo, msg, sizeof msg) != SIDETRACK_OK)
    code = fail(EXIT_USAGE, msg);
  char jpath[4096] = "";
  if (!code) {
    if (journal)
      snprintf(jpath, sizeof jpath, "%s", journal);
    else
      default_journal(problem, json, jpath, sizeof jpath);
  }
  if (!code && rank == 0 &&
      ((json && probe_file(json, msg, sizeof msg) != 0) || (csv && probe_file(csv, msg, sizeof msg) != 0) ||
       (plot && probe_file(plot, msg, sizeof msg) != 0)))
    code = fail(EXIT_USAGE, msg);
  sidetrack_pareto_options po = {method, (int)points, (int)jobs, rank, nranks, NULL, NULL};
#ifdef SIDETRACK_HAVE_MPI
  if (nranks > 1) po.share = mpi_share;
#endif
  sidetrack_pareto_result res;
  memset(&res, 0, sizeof res);
  sidetrack_status st = SIDETRACK_OK;
  if (!code) {
    if (!quiet && rank == 0 && isatty(2))
      fprintf(stderr, "  tracing %ld points (%s), %d rank(s) ...\n", points,
              method == SIDETRACK_PARETO_WEIGHTED ? "weighted sums" : "epsilon-constraint", nranks);
    st = sidetrack_pareto_run(pb, &po, jpath, resume, NULL, NULL, &res, msg, sizeof msg);
  }
#ifdef SIDETRACK_HAVE_MPI
  if (nranks > 1) {
    /* every rank learns whether any failed, so nobody waits forever */
    int bad = code || st != SIDETRACK_OK, anybad = 0;
    MPI_Allreduce(&bad, &anybad, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
    if (anybad) {
      if (bad && !code) code = fail(EXIT_FAIL, msg);
      if (!code) code = EXIT_FAIL; /* another rank failed and said so */
    } else {
      long counts[2] = {res.evaluations, res.failed_evaluations}, sums[2] = {0, 0};
      MPI_Reduce(counts, sums, 2, MPI_LONG, MPI_SUM, 0, MPI_COMM_WORLD);
      int n = (int)(res.nrecords * res.reclen);
      int *ns = rank == 0 ? calloc((size_t)nranks, sizeof *ns) : NULL;
      MPI_Gather(&n, 1, MPI_INT, ns, 1, MPI_INT, 0, MPI_COMM_WORLD);
      int *displ = NULL, total = 0;
      double *all = NULL;
      if (rank == 0) {
        displ = calloc((size_t)nranks, sizeof *displ);
        for (int r = 0; r < nranks; r++) displ[r] = total, total += ns[r];
        all = malloc(((size_t)total + 1) * sizeof *all);
      }
      MPI_Gatherv(res.records, n, MPI_DOUBLE, all, ns, displ, MPI_DOUBLE, 0, MPI_COMM_WORLD);
      if (rank == 0) {
        size_t reclen = res.reclen;
        st = sidetrack_pareto_from_records(pb, all, (size_t)total / reclen, reclen, &res);
        res.evaluations = sums[0];
        res.failed_evaluations = sums[1];
        /* merge the ranks' journals into rank 0's */
        sidetrack_journal j = NULL;
        const char *keys[64];
        size_t nd = sidetrack_problem_ndesign(pb);
        for (size_t i = 0; i < nd && i < 64; i++) keys[i] = sidetrack_problem_design(pb, i)->key;
        if (st == SIDETRACK_OK &&
            sidetrack_journal_open(&j, jpath, sidetrack_problem_digest(pb), nd, keys,
                                   sidetrack_problem_nconstraints(pb), 1, msg, sizeof msg) == SIDETRACK_OK) {
          for (int r = 1; r < nranks; r++) {
            char other[4200];
            long imported = 0;
            snprintf(other, sizeof other, "%s.rank%d", jpath, r);
            if (sidetrack_journal_import(j, other, &imported, msg, sizeof msg) != SIDETRACK_OK) {
              fprintf(stderr, "sidetrack: warning: %s\n", msg);
            } else {
              remove(other);
              snprintf(other, sizeof other, "%s.rank%d-wal", jpath, r);
              remove(other);
              snprintf(other, sizeof other, "%s.rank%d-shm", jpath, r);
              remove(other);
            }
          }
          sidetrack_journal_close(j);
        }
      }
      free(ns), free(displ), free(all);
    }
  }
#endif
  if (!code && rank == 0) {
    if (st != SIDETRACK_OK) {
      code = fail(st == SIDETRACK_EINVAL || st == SIDETRACK_EIO ? EXIT_USAGE : EXIT_FAIL, msg);
    } else if ((json && sidetrack_write_pareto_json(json, pb, &po, &res, jpath, msg, sizeof msg)) ||
               (csv && sidetrack_write_pareto_csv(csv, pb, &res, msg, sizeof msg)) ||
               (plot && sidetrack_write_pareto_plot(plot, pb, &res, msg, sizeof msg))) {
      /* leave no partial set of outputs */
      if (json && strcmp(json, "-") != 0) remove(json);
      if (csv) remove(csv);
      code = fail(EXIT_USAGE, msg);
    } else if (!json || strcmp(json, "-") != 0) {
      const sidetrack_objective *o1 = sidetrack_problem_objective(pb, 0),
                                *o2 = sidetrack_problem_objective(pb, 1);
      int i1 = sidetrack_metric_index(o1->metric), i2 = sidetrack_metric_index(o2->metric);
      printf("sidetrack pareto %s: %s %s vs %s %s, %d points (%s), %d rank(s)\n", problem,
             o1->sense == SIDETRACK_MAXIMIZE ? "max" : "min", o1->metric,
             o2->sense == SIDETRACK_MAXIMIZE ? "max" : "min", o2->metric, po.points,
             method == SIDETRACK_PARETO_WEIGHTED ? "weighted" : "epsilon", nranks);
      printf("  %5s %22s %22s\n", "point", o1->metric, o2->metric);
      for (size_t i = 0; i < res.npoints; i++)
        printf("  %5zu %22.10g %22.10g%s\n", i, res.front[i].metrics[i1], res.front[i].metrics[i2],
               (long)i == res.knee ? "   <- knee" : "");
      printf(
          "  front of %zu points from %ld distinct feasible designs; %ld evaluations (%ld failed), "
          "%.2f s\n  journal %s\n",
          res.npoints, res.feasible_evaluations, res.evaluations, res.failed_evaluations, res.wall_s, jpath);
    }
  }
  sidetrack_pareto_result_free(&res);
  sidetrack_problem_destroy(pb);
#ifdef SIDETRACK_HAVE_MPI
  if (use_mpi) MPI_Finalize();
#endif
  return code;
}

int main(int argc, char **argv) {
  if (argc < 2) {
    usage(stderr);
    return EXIT_USAGE;
  }
  const char *cmd = argv[1];
  if (strcmp(cmd, "--help") == 0 || strcmp(cmd, "-h") == 0 || strcmp(cmd, "help") == 0) {
    usage(stdout);
    return 0;
  }
  if (strcmp(cmd, "--version") == 0) {
    printf("sidetrack %s\n", SIDETRACK_VERSION);
    return 0;
  }
  if (strcmp(cmd, "simulate") == 0) return cmd_simulate(argc - 2, argv + 2);
  if (strcmp(cmd, "keys") == 0) return cmd_keys();
  if (strcmp(cmd, "optimise") == 0 || strcmp(cmd, "optimize") == 0) return cmd_optimise(argc - 2, argv + 2);
  if (strcmp(cmd, "journal") == 0) return cmd_journal(argc - 2, argv + 2);
  if (strcmp(cmd, "pareto") == 0) return cmd_pareto(argc - 2, argv + 2);
  if (strcmp(cmd, "verify") == 0) return cmd_verify(argc - 2, argv + 2);
  char msg[256];
  snprintf(msg, sizeof msg,
           "%s: unknown command (simulate, optimise, pareto, verify, journal, keys; see sidetrack --help)",
           cmd);
  return fail(EXIT_USAGE, msg);
}
