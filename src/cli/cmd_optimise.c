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
#include <time.h>
#include <unistd.h>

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
  fprintf(f, "  %-30s %22s %22s  %s\n", "design variable (SI)", "start", "best", "best (engineering units)");
  for (size_t i = 0; i < r->ndesign; i++) {
    const char *key = sidetrack_problem_design(pb, i)->key;
    const sidetrack_param_info *info = sidetrack_param_find(key);
    char eng[64];
    fprintf(f, "  %-30s %22.10g %22.10g  %s\n", key, r->start_design[i], r->best_design[i],
            cli_eng(eng, sizeof eng, info ? info->dim : SIDETRACK_DIM_SI, r->best_design[i]));
  }
  if (r->start_ok)
    fprintf(f, "  %-30s %22.10g %22.10g\n", ob->metric, r->start_metrics[oi], r->best_objective);
  else
    fprintf(f, "  %-30s %22s %22.10g\n", ob->metric, "(failed)", r->best_objective);
  fprintf(f, "\n  %-30s %4s %12s %16s %14s  %s\n", "constraint", "", "bound", "best value", "margin", "ok");
  for (size_t i = 0; i < sidetrack_problem_nconstraints(pb); i++) {
    const sidetrack_constraint *c = sidetrack_problem_constraint(pb, i);
    double v = r->best_constraints[i];
    double margin = c->op == SIDETRACK_LE ? c->bound - v : v - c->bound;
    fprintf(f, "  %-30s %4s %12.6g %16.10g %14.6g  %s\n", c->metric, sidetrack_op_name(c->op), c->bound, v,
            margin, margin >= 0 ? "yes" : "NO");
  }
  fprintf(f, "\n  status %s; %ld evaluations (%ld from the journal, %ld failed), %.2f s; %s\n", r->status,
          r->evaluations, r->cached_evaluations, r->failed_evaluations, r->wall_s,
          r->feasible ? "best design is feasible" : "NO FEASIBLE DESIGN FOUND (least violating shown)");
  fprintf(f, "  journal %s\n", journal);
}

/* ---- MPI ranks (see sidetrack_opt_set_ranks)
 *
 * Under mpirun every rank runs this command. A robust problem runs in
 * lockstep (each design's simulations dealt over the ranks), a
 * deterministic one deals its --starts (start k on rank k % R). Rank 0
 * probes the outputs, prints and writes the JSON; rank r journals to
 * FILE.rankr (cli_rank_journal) and rank 0 merges those files into FILE
 * after the run -- also after an interrupt, so that a serial or an MPI
 * --resume finds every finished evaluation in FILE. With --resume, ranks
 * r > 0 first import FILE into their own file, so that their part of the
 * retraced path is answered from the journal too. */

/* An error message of this rank: rank 0 says everything; another rank only
 * its own failures (a "ranks: ..." message repeats another rank's). */
static int rank_fail(int rank, int own, int code, const char *msg) {
  if (rank == 0) return cli_fail(code, msg);
  if (!own || strncmp(msg, "ranks: ", 7) == 0) return code;
  char m[1200];
  snprintf(m, sizeof m, "rank %d: %s", rank, msg);
  return cli_fail(code, m);
}

extern const cli_command cli_cmd_optimise;

enum { OPT_ALGORITHM = CLI_OPT_COMMAND, OPT_MAXEVAL, OPT_STARTS, OPT_VERIFY };

static const cli_option options[] = {
    {"algorithm", 0, OPT_ALGORITHM, "A",
     "cobyla, neldermead, sbplx, bobyqa, direct, crs2, isres, mlsl (default: [optimiser] algorithm, cobyla)"},
    {"max-evaluations", 0, OPT_MAXEVAL, "N", "evaluation budget (default: [optimiser] max_evaluations, 200)"},
    {"starts", 0, OPT_STARTS, "N",
     "N local searches from seeded start points, run on --jobs threads (default: "
     "[optimiser] starts, 1)"},
    CLI_OPTION_JOBS,
    CLI_OPTION_MAX_MEMORY,
    CLI_OPTION_SEED,
    CLI_OPTION_JOURNAL,
    CLI_OPTION_RESUME,
    CLI_OPTION_JSON,
    CLI_OPTION_SET,
    {"verify", 0, OPT_VERIFY, NULL, "re-simulate the best design at the end (see sidetrack help verify)"},
    CLI_OPTION_QUIET,
    CLI_OPTION_HELP,
    {0},
};

static int cmd_optimise(int argc, char **argv) {
  const char *algorithm = NULL;
  long maxeval = 0, starts = 0;
  int verify = 0;
  char msg[1024];
  cli_parser cp;
  cli_begin(&cp, &cli_cmd_optimise, argc, argv);
  const char *arg;
  for (int o; (o = cli_next(&cp, &arg)) != CLI_END;) {
    if (o == OPT_ALGORITHM && cli_algorithm_arg("--algorithm", arg))
      cp.stop = EXIT_USAGE;
    else if (o == OPT_ALGORITHM)
      algorithm = arg;
    else if (o == OPT_MAXEVAL && cli_long_arg("--max-evaluations", arg, 1, 100000000, &maxeval))
      cp.stop = EXIT_USAGE;
    else if (o == OPT_STARTS && cli_long_arg("--starts", arg, 1, 100000000, &starts))
      cp.stop = EXIT_USAGE;
    else if (o == OPT_VERIFY)
      verify = 1;
  }
  if (cli_finish(&cp, 1, 1)) return cli_end(&cp);
  const char *problem = cp.pos[0], *json = cp.common.json, *journal = cp.common.journal;
  long jobs = cp.common.jobs;
  int resume = cp.common.resume, quiet = cp.common.quiet, have_seed = cp.common.have_seed;
  unsigned long seed = cp.common.seed;
  sidetrack_problem pb = sidetrack_problem_create();
  sidetrack_opt opt = NULL;
  int rank = 0, nranks = 1, ran = 0;
  cli_journal_id jid;
  char jpath[4096] = "", myjournal[4200] = "";
  int code = load_problem(pb, problem, &cp.common, 1);
  if (code) goto done;
  if (sidetrack_problem_ndesign(pb) == 0 || sidetrack_problem_nobjectives(pb) == 0) {
    snprintf(msg, sizeof msg, "%s: no [design] variables or no [objective]: nothing to optimise", problem);
    code = cli_fail(EXIT_USAGE, msg);
    goto done;
  }
  if (journal)
    snprintf(jpath, sizeof jpath, "%s", journal);
  else
    default_journal(problem, json, jpath, sizeof jpath);
  cli_mpi_begin(&rank, &nranks);
  cli_rank_journal(jpath, rank, myjournal, sizeof myjournal);
  /* the outputs are rank 0's: only it probes them (a probe writes a
   * temporary file), every rank learns the verdict */
  int bad = rank == 0 &&
            ((json && probe_file(json, msg, sizeof msg) != 0) ||
             probe_journal(journal, msg, sizeof msg) != 0 || probe_journal_path(jpath, msg, sizeof msg) != 0);
  if (cli_mpi_any(bad)) {
    code = rank_fail(rank, bad, EXIT_USAGE, msg);
    goto done;
  }
  opt = sidetrack_opt_create(pb);
  if (cli_mpi_any(!opt)) {
    code = rank_fail(rank, !opt, EXIT_FAIL, "cannot create the optimiser");
    goto done;
  }
  const sidetrack_optimiser_options *oo = sidetrack_problem_optimiser(pb);
  long nstarts = starts ? starts : oo->starts;
  /* each start holds its state and the optimiser's (NLopt's simplex or
   * population: about 10 (n + 1) points of n + 1 values) and one evaluation
   * under way; the same verdict on every rank */
  double nd1 = (double)sidetrack_problem_ndesign(pb) + 1;
  if (cli_check_memory((double)nstarts, 1024 + 80 * nd1 * nd1 + cli_evaluation_bytes(pb), 0, "starts",
                       "--starts", msg, sizeof msg) != 0) {
    code = rank_fail(rank, 0, EXIT_USAGE, msg);
    goto done;
  }
  long ncores = sysconf(_SC_NPROCESSORS_ONLN);
  /* without --jobs under mpirun: the cores shared by the ranks of this node
   * (OpenMPI's local size), not all of them for each rank */
  const char *local = getenv("OMPI_COMM_WORLD_LOCAL_SIZE");
  long nlocal = nranks > 1 && local ? strtol(local, NULL, 10) : 1;
  if (nlocal > 1 && ncores > 0) ncores = ncores / nlocal > 0 ? ncores / nlocal : 1;
  if ((algorithm && sidetrack_opt_set_algorithm(opt, algorithm) != SIDETRACK_OK) ||
      (maxeval && sidetrack_opt_set_max_evaluations(opt, maxeval) != SIDETRACK_OK) ||
      (have_seed && sidetrack_opt_set_seed(opt, seed) != SIDETRACK_OK) ||
      sidetrack_opt_set_starts(opt, (int)nstarts, (int)(jobs ? jobs : (ncores > 0 ? ncores : 1))) !=
          SIDETRACK_OK) {
    /* the same options on every rank: the same verdict */
    snprintf(msg, sizeof msg, "%s: %s", problem, sidetrack_opt_errmsg(opt));
    code = rank_fail(rank, 0, EXIT_USAGE, msg);
    goto done;
  }
  int robust = sidetrack_problem_nuncertain(pb) > 0;
  if (nranks > 1) {
    bad = cli_problem_journal_id(pb, &jid) != 0;
    if (bad)
      snprintf(msg, sizeof msg, "%s: cannot create the uq study", problem);
    else if (resume && rank > 0)
      bad = cli_seed_rank_journal(jpath, myjournal, &jid, msg, sizeof msg) != 0;
    if (cli_mpi_any(bad)) {
      code = rank_fail(rank, bad, EXIT_USAGE, bad ? msg : "another rank could not prepare its journal");
      goto done;
    }
    sidetrack_opt_set_ranks(opt, rank, nranks, cli_mpi_allgather, NULL);
    if (rank == 0 && !robust && nstarts < nranks)
      fprintf(stderr,
              "sidetrack: note: %ld start(s) dealt over %d ranks (start k on rank k %% %d): %ld rank(s) "
              "idle; use --starts %d or more\n",
              nstarts, nranks, nranks, (long)nranks - nstarts, nranks);
  }
  sidetrack_opt_set_journal(opt, myjournal, resume);
  progress_state ps;
  progress_begin(&ps, quiet, rank);
  ps.budget = 1; /* --max-evaluations: the optimiser may stop sooner */
  if (rank == 0) sidetrack_opt_set_progress(opt, on_progress, &ps);
  sidetrack_opt_result res; /* Ctrl-C: cli_install_signals (main.c) */
  sidetrack_status st = sidetrack_opt_run(opt, &res);
  ran = nranks > 1;
  progress_end(&ps);
  /* on ranks: an interrupt that landed on any rank, even after the last
   * agreement, ends every rank with 130 and no JSON */
  int stopped = nranks > 1 ? cli_mpi_any(res.stopped || cli_interrupted()) : res.stopped;
  if (st != SIDETRACK_OK && res.evaluations == 0) {
    snprintf(msg, sizeof msg, "%s", sidetrack_opt_errmsg(opt));
    code = rank_fail(rank, 1, cli_status_code(st), msg);
    goto done;
  }
  if (rank > 0) { /* rank 0 reports; the others exit as it does */
    code = st != SIDETRACK_OK ? EXIT_FAIL : stopped ? cli_interrupt_code() : !res.feasible ? EXIT_FAIL : 0;
    goto done;
  }
  int json_stdout = json && strcmp(json, "-") == 0;
  if (st == SIDETRACK_OK && !stopped && json &&
      sidetrack_write_opt_json(json, pb, opt, &res, msg, sizeof msg) != SIDETRACK_OK) {
    code = cli_fail(EXIT_USAGE, msg);
    goto done;
  }
  if (!json_stdout || st != SIDETRACK_OK || stopped)
    print_opt_summary(json_stdout ? stderr : stdout, pb, &res, algorithm ? algorithm : oo->algorithm, jpath);
  if (st != SIDETRACK_OK) {
    snprintf(msg, sizeof msg, "%s: %s", problem, sidetrack_opt_errmsg(opt));
    code = cli_fail(EXIT_FAIL, msg);
  } else if (stopped) {
    code =
        cli_fail(cli_interrupt_code(), nranks > 1 ? "interrupted: the ranks' journals are merged into the "
                                                    "journal, which keeps every finished evaluation; rerun "
                                                    "with --resume"
                                                  : "interrupted: the journal keeps every finished "
                                                    "evaluation; rerun with --resume");
  } else if (!res.feasible) {
    code = cli_fail(EXIT_FAIL, "no feasible design found");
  } else if (verify) {
    sidetrack_verify_report rep;
    memset(&rep, 0, sizeof rep);
    /* a robust optimum's checks run their sample batches on --jobs threads
     * (rank 0 alone, the others wait) */
    sidetrack_verify_options vo;
    sidetrack_verify_options_preset(&vo);
    vo.jobs = (int)jobs;
    if (sidetrack_verify_design_opts(pb, res.best_design, res.best_metrics, 0, NULL, NULL, &vo, &rep, msg,
                                     sizeof msg) != SIDETRACK_OK) {
      code = cli_fail(EXIT_FAIL, msg);
    } else {
      print_verify(json_stdout ? stderr : stdout, &rep);
      if (!rep.verified) code = cli_fail(EXIT_FAIL, "the best design did not verify");
    }
    sidetrack_verify_report_free(&rep);
  }
done:
  sidetrack_opt_destroy(opt); /* closes this rank's journal */
  opt = NULL;
  if (ran && cli_merge_after_run(jpath, rank, nranks, &jid, msg, sizeof msg) != 0) {
    char m[1300];
    snprintf(m, sizeof m, "merging the ranks' journals: %.600s (the files %.600s.rankN are kept)", msg,
             jpath);
    int c = cli_fail(EXIT_USAGE, m);
    if (code == 0) code = c;
  }
  sidetrack_problem_destroy(pb);
  cli_mpi_end();
  cli_end(&cp);
  return code;
}

const cli_command cli_cmd_optimise = {
    "optimise",
    "optimize",
    "PROBLEM",
    "optimise the [design] variables of PROBLEM with NLopt, journaled",
    "Searches the [design] variables of PROBLEM for the best [objective] under its\n"
    "[constraints] with NLopt. Every evaluation goes to an SQLite journal; with\n"
    "--resume the evaluations already journaled are answered from it, so an\n"
    "interrupted run (Ctrl-C) continues where it stopped. Prints the start and best\n"
    "designs and the constraint margins (or, with --json -, only the JSON).\n"
    "Under mpirun a problem with [uncertain] runs in lockstep on every rank, each\n"
    "design's simulations spread over the ranks; any other problem spreads its\n"
    "--starts (start k on rank k % R). The result is the serial one; rank 0 prints\n"
    "and writes the JSON and merges the ranks' journals (FILE.rankN) into FILE.",
    options,
    "sidetrack optimise problems/min-overcut.ini --json min-overcut.json --verify\n"
    "sidetrack optimise problems/min-overcut.ini --starts 4 --jobs 2 --seed 7\n"
    "sidetrack optimise problems/min-overcut.ini --journal run.sqlite --resume\n"
    "mpirun -n 2 sidetrack optimise problems/robust-min-overcut.ini --jobs 1",
    "0 a feasible best design (and, with --verify, it verified)\n"
    "1 no feasible design, no evaluation succeeded, or --verify failed\n"
    "2 bad input (options, problem file, journal of another problem, output paths)\n"
    "130 interrupted: the journal keeps every finished evaluation (--resume)",
    cmd_optimise,
};
