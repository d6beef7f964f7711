/*
 * cmd_simulate.c -- `sidetrack simulate`: the three stages, Eq. 59 and the metrics of one design.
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

int cmd_simulate(int argc, char **argv) {
  const char *problem = NULL, *json = NULL, *csv = NULL, *plot = NULL;
  char msg[1024];
  sidetrack_problem pb = sidetrack_problem_create();
  if (!pb) return cli_fail(EXIT_FAIL, "out of memory");
  /* first pass: options; --set needs the problem loaded first */
  for (int i = 0; i < argc; i++) {
    const char *a = argv[i];
    if (strcmp(a, "--set") == 0 || strcmp(a, "--json") == 0 || strcmp(a, "--csv") == 0 ||
        strcmp(a, "--plot") == 0) {
      if (i + 1 >= argc) {
        snprintf(msg, sizeof msg, "%s: missing argument (see sidetrack --help)", a);
        sidetrack_problem_destroy(pb);
        return cli_fail(EXIT_USAGE, msg);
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
      return cli_fail(EXIT_USAGE, msg);
    } else if (!problem) {
      problem = a;
    } else {
      snprintf(msg, sizeof msg, "%s: unexpected argument, PROBLEM is already %s", a, problem);
      sidetrack_problem_destroy(pb);
      return cli_fail(EXIT_USAGE, msg);
    }
  }
  if (!problem) {
    sidetrack_problem_destroy(pb);
    return cli_fail(EXIT_USAGE, "simulate: missing PROBLEM file (see sidetrack --help)");
  }
  int code = 0;
  sidetrack_sim sim = NULL;
  if ((code = load_problem(pb, problem, argc, argv, 0)) != 0) goto done;
  if ((json && probe_file(json, msg, sizeof msg) != 0) || (csv && probe_dir(csv, msg, sizeof msg) != 0) ||
      (plot && probe_dir(plot, msg, sizeof msg) != 0)) {
    code = cli_fail(EXIT_USAGE, msg);
    goto done;
  }
  const sidetrack_params *p = sidetrack_problem_params(pb);
  sim = sidetrack_sim_create();
  if (!sim) {
    code = cli_fail(EXIT_FAIL, "cannot create the simulator");
    goto done;
  }
  sidetrack_sim_set_record(sim, csv || plot);
  sidetrack_result res;
  sidetrack_status st = sidetrack_sim_run(sim, p, &res);
  if (st != SIDETRACK_OK) {
    snprintf(msg, sizeof msg, "%s: %s", problem, sidetrack_sim_errmsg(sim));
    code = cli_fail(cli_status_code(st), msg);
    goto done;
  }
  int json_stdout = json && strcmp(json, "-") == 0;
  if (json && sidetrack_write_json(json, p, &res, msg, sizeof msg) != SIDETRACK_OK) {
    code = cli_fail(EXIT_USAGE, msg);
    goto done;
  }
  /* a later output that fails takes the earlier ones with it */
  if (csv && sidetrack_write_csv(csv, sim, msg, sizeof msg) != SIDETRACK_OK) {
    if (json && !json_stdout) remove(json);
    code = cli_fail(cli_interrupted() ? cli_interrupt_code() : EXIT_USAGE, msg);
    goto done;
  }
  if (plot && sidetrack_write_plots(plot, sim, p, &res, msg, sizeof msg) != SIDETRACK_OK) {
    if (json && !json_stdout) remove(json);
    for (int s3 = 1; csv && s3 <= SIDETRACK_NSTAGES; s3++) {
      char f[4200];
      snprintf(f, sizeof f, "%s/stage%d.csv", csv, s3);
      remove(f);
    }
    code = cli_fail(cli_interrupted() ? cli_interrupt_code() : EXIT_USAGE, msg);
    goto done;
  }
  if (!json_stdout) print_summary(stdout, problem, p, &res);
done:
  sidetrack_sim_destroy(sim);
  sidetrack_problem_destroy(pb);
  return code;
}
