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
          "journal   lists a journal, or exports it as CSV\n"
          "exit status: 0 ok, 1 simulation failed or no feasible design, 2 bad input,\n"
          "             130 interrupted (Ctrl-C; the journal is kept, --resume continues)\n");
}

/* Fail early, before computing, when an output file cannot be created. */
static int probe_file(const char *path, char *msg, size_t n) {
  if (strcmp(path, "-") == 0) return 0;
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

static int probe_dir(const char *dir, char *msg, size_t n) {
  struct stat sb;
  if (stat(dir, &sb) == 0) {
    if (!S_ISDIR(sb.st_mode)) {
      snprintf(msg, n, "%s: exists and is not a directory", dir);
      return -1;
    }
    if (access(dir, W_OK) != 0) {
      snprintf(msg, n, "%s: cannot write: %s", dir, strerror(errno));
      return -1;
    }
    return 0;
  }
  /* the parent must be writable for the directory to be made */
  char parent[4096];
  snprintf(parent, sizeof parent, "%s", dir);
  char *slash = strrchr(parent, '/');
  if (slash == parent) slash[1] = '\0';
  else if (slash) *slash = '\0';
  else snprintf(parent, sizeof parent, ".");
  if (access(parent, W_OK) != 0) {
    snprintf(msg, n, "%s: cannot create: %s", dir, strerror(errno));
    return -1;
  }
  return 0;
}

static void print_summary(FILE *f, const char *path, const sidetrack_params *p,
                          const sidetrack_result *r) {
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
        fprintf(f, "  %-5d %-4s %11.6f %11.6f %10.2f %10.2f %10.1f %8.2f %9ld %7.3f\n", st->stage,
                node, mx, mr, st->tip_min_speed, st->tip_max_speed, st->mean_wob,
                st->max_abs_bit_torque, st->steps, st->wall_s);
      else
        fprintf(f, "  %-5s %-4s %11.6f %11.6f\n", "", node, mx, mr);
      if (st->nfree == 0) break;
    }
  }
  const sidetrack_static_result *b = &r->stage3_static;
  fprintf(f, "\n  stage-3 beam-column: P %.1f N, T %.3f N*m, F_lat %.1f N -> x(A) %.4e mm, "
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
    sidetrack_params_preset(&p, "paper");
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
      if (strcmp(a, "--json") == 0) json = v;
      else if (strcmp(a, "--csv") == 0) csv = v;
      else if (strcmp(a, "--plot") == 0) plot = v;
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
  if ((json && probe_file(json, msg, sizeof msg) != 0) ||
      (csv && probe_dir(csv, msg, sizeof msg) != 0) ||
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
  if (csv && sidetrack_write_csv(csv, sim, msg, sizeof msg) != SIDETRACK_OK) {
    code = fail(EXIT_USAGE, msg);
    goto done;
  }
  if (plot && sidetrack_write_plots(plot, sim, p, &res, msg, sizeof msg) != SIDETRACK_OK) {
    code = fail(EXIT_USAGE, msg);
    goto done;
  }
  if (!json_stdout) print_summary(stdout, problem, p, &res);
done:
  sidetrack_sim_destroy(sim);
  sidetrack_problem_destroy(pb);
  return code;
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
          isnan(best) ? "" : feasible ? " (feasible)" : " (infeasible)", e > 0 ? (double)done / e : 0.0,
          (int)(e / 60), (int)e % 60);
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
  fprintf(f, "  %-30s %22s %22s\n", "design variable (SI)", "start", "best");
  for (size_t i = 0; i < r->ndesign; i++)
    fprintf(f, "  %-30s %22.10g %22.10g\n", sidetrack_problem_design(pb, i)->key, r->start_design[i],
            r->best_design[i]);
  if (r->start_ok)
    fprintf(f, "  %-30s %22.10g %22.10g\n", ob->metric, r->start_metrics[oi], r->best_objective);
  else
    fprintf(f, "  %-30s %22s %22.10g\n", ob->metric, "(failed)", r->best_objective);
  fprintf(f, "\n  %-30s %4s %12s %16s %14s  %s\n", "constraint", "", "bound", "best value", "margin",
          "ok");
  for (size_t i = 0; i < sidetrack_problem_nconstraints(pb); i++) {
    const sidetrack_constraint *c = sidetrack_problem_constraint(pb, i);
    double v = r->best_constraints[i];
    double margin = c->op == SIDETRACK_LE ? c->bound - v : v - c->bound;
    fprintf(f, "  %-30s %4s %12.6g %16.10g %14.6g  %s\n", c->metric, c->op == SIDETRACK_LE ? "<=" : ">=",
            c->bound, v, margin, margin >= 0 ? "yes" : "NO");
  }
  fprintf(f, "\n  status %s; %ld evaluations (%ld from the journal, %ld failed), %.2f s; %s\n",
          r->status, r->evaluations, r->cached_evaluations, r->failed_evaluations, r->wall_s,
          r->feasible ? "best design is feasible" : "NO FEASIBLE DESIGN FOUND (least violating shown)");
  fprintf(f, "  journal %s\n", journal);
}

static int cmd_optimise(int argc, char **argv) {
  const char *problem = NULL, *json = NULL, *journal = NULL, *algorithm = NULL;
  long maxeval = 0, starts = 0, jobs = 0;
  unsigned long seed = 0;
  int have_seed = 0, resume = 0, quiet = 0;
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
      if (strcmp(a, "--json") == 0) json = v;
      else if (strcmp(a, "--journal") == 0) journal = v;
      else if (strcmp(a, "--algorithm") == 0) algorithm = v;
      else if (strcmp(a, "--set") != 0) {
        errno = 0;
        unsigned long long n = strtoull(v, &end, 10);
        if (!*v || *end || errno || v[0] == '-' || (strcmp(a, "--seed") != 0 && n == 0) ||
            (strcmp(a, "--seed") != 0 && n > 100000000ULL)) {
          snprintf(msg, sizeof msg, "%s %s: expected a positive integer", a, v);
          return fail(EXIT_USAGE, msg);
        }
        if (strcmp(a, "--seed") == 0) seed = (unsigned long)n, have_seed = 1;
        else if (strcmp(a, "--max-evaluations") == 0) maxeval = (long)n;
        else if (strcmp(a, "--starts") == 0) starts = (long)n;
        else jobs = (long)n;
      }
    } else if (strcmp(a, "--resume") == 0) {
      resume = 1;
    } else if (strcmp(a, "--quiet") == 0) {
      quiet = 1;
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
  if (journal) snprintf(jpath, sizeof jpath, "%s", journal);
  else default_journal(problem, json, jpath, sizeof jpath);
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
  if (st == SIDETRACK_OK && json && sidetrack_write_opt_json(json, pb, opt, &res, msg, sizeof msg) != SIDETRACK_OK) {
    code = fail(EXIT_USAGE, msg);
    goto done;
  }
  if (!json_stdout || st != SIDETRACK_OK)
    print_opt_summary(json_stdout ? stderr : stdout, pb, &res, algorithm ? algorithm : oo->algorithm, jpath);
  if (st != SIDETRACK_OK) {
    snprintf(msg, sizeof msg, "%s: %s", problem, sidetrack_opt_errmsg(opt));
    code = fail(EXIT_FAIL, msg);
  } else if (res.stopped) {
    code = fail(130, "interrupted: the journal keeps every finished evaluation; rerun with --resume");
  } else if (!res.feasible) {
    code = fail(EXIT_FAIL, "no feasible design found");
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
  char msg[256];
  snprintf(msg, sizeof msg, "%s: unknown command (simulate, optimise, journal, keys; see sidetrack --help)", cmd);
  return fail(EXIT_USAGE, msg);
}
