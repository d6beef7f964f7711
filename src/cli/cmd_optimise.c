/*
 * cmd_optimise.c -- `sidetrack optimise`: NLopt over the [design] variables, journaled.
 */
#define _POSIX_C_SOURCE 200809L
#include "cli.h"

#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

static sidetrack_opt g_opt; /* for the SIGINT handler */

static void on_sigint(int sig) {
  (void)sig;
  sidetrack_opt_stop(g_opt);
}

static void print_opt_summary(FILE *f, const sidetrack_problem pb, const sidetrack_opt_result *r,
                              const char *algorithm, const char *journal) {
  const sidetrack_objective *ob = sidetrack_problem_objective(pb, 0);
  int oi = sidetrack_problem_metric_index(pb, ob->metric);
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

int cmd_optimise(int argc, char **argv) {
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
        return cli_fail(EXIT_USAGE, msg);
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
          return cli_fail(EXIT_USAGE, msg);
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
      return cli_fail(EXIT_USAGE, msg);
    } else if (!problem) {
      problem = a;
    } else {
      snprintf(msg, sizeof msg, "%s: unexpected argument, PROBLEM is already %s", a, problem);
      return cli_fail(EXIT_USAGE, msg);
    }
  }
  if (!problem) return cli_fail(EXIT_USAGE, "optimise: missing PROBLEM file (see sidetrack --help)");
  sidetrack_problem pb = sidetrack_problem_create();
  sidetrack_opt opt = NULL;
  int code = load_problem(pb, problem, argc, argv, 1);
  if (code) goto done;
  if (sidetrack_problem_ndesign(pb) == 0 || sidetrack_problem_nobjectives(pb) == 0) {
    snprintf(msg, sizeof msg, "%s: no [design] variables or no [objective]: nothing to optimise", problem);
    code = cli_fail(EXIT_USAGE, msg);
    goto done;
  }
  char jpath[4096];
  if (journal)
    snprintf(jpath, sizeof jpath, "%s", journal);
  else
    default_journal(problem, json, jpath, sizeof jpath);
  if (json && probe_file(json, msg, sizeof msg) != 0) {
    code = cli_fail(EXIT_USAGE, msg);
    goto done;
  }
  opt = sidetrack_opt_create(pb);
  if (!opt) {
    code = cli_fail(EXIT_FAIL, "cannot create the optimiser");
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
    code = cli_fail(EXIT_USAGE, msg);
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
    code = cli_fail(st == SIDETRACK_EINVAL || st == SIDETRACK_EIO ? EXIT_USAGE : EXIT_FAIL, msg);
    goto done;
  }
  int json_stdout = json && strcmp(json, "-") == 0;
  if (st == SIDETRACK_OK && !res.stopped && json &&
      sidetrack_write_opt_json(json, pb, opt, &res, msg, sizeof msg) != SIDETRACK_OK) {
    code = cli_fail(EXIT_USAGE, msg);
    goto done;
  }
  if (!json_stdout || st != SIDETRACK_OK || res.stopped)
    print_opt_summary(json_stdout ? stderr : stdout, pb, &res, algorithm ? algorithm : oo->algorithm, jpath);
  if (st != SIDETRACK_OK) {
    snprintf(msg, sizeof msg, "%s: %s", problem, sidetrack_opt_errmsg(opt));
    code = cli_fail(EXIT_FAIL, msg);
  } else if (res.stopped) {
    code = cli_fail(130, "interrupted: the journal keeps every finished evaluation; rerun with --resume");
  } else if (!res.feasible) {
    code = cli_fail(EXIT_FAIL, "no feasible design found");
  } else if (verify) {
    sidetrack_verify_report rep;
    memset(&rep, 0, sizeof rep);
    if (sidetrack_verify_design(pb, res.best_design, res.best_metrics, 0, NULL, NULL, &rep, msg,
                                sizeof msg) != SIDETRACK_OK) {
      code = cli_fail(EXIT_FAIL, msg);
    } else {
      print_verify(json_stdout ? stderr : stdout, &rep);
      if (!rep.verified) code = cli_fail(EXIT_FAIL, "the best design did not verify");
    }
    sidetrack_verify_report_free(&rep);
  }
done:
  g_opt = NULL;
  sidetrack_opt_destroy(opt);
  sidetrack_problem_destroy(pb);
  return code;
}
