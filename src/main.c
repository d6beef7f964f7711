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
          "       sidetrack keys            list every problem-file key, its SI unit and source\n"
          "       sidetrack --version | --help\n"
          "\n"
          "simulate  runs the three milling stages of PROBLEM (an INI problem file), the\n"
          "          stage-3 beam-column and the window model of Eq. 59, and prints a summary.\n"
          "  --set KEY=VALUE  override a key, e.g. --set \"tool.L2=250 mm\" (bare number = SI)\n"
          "  --json PATH|-    write the result as JSON (\"-\": JSON is all of standard output)\n"
          "  --csv DIR        write stage1.csv, stage2.csv, stage3.csv time series\n"
          "  --plot DIR       draw the paper's figures (PNG and SVG)\n"
          "exit status: 0 ok, 1 simulation failed, 2 bad input\n");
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
  if (sidetrack_problem_load(pb, problem) != SIDETRACK_OK) {
    code = fail(EXIT_USAGE, sidetrack_problem_errmsg(pb));
    goto done;
  }
  for (int i = 0; i < argc; i++)
    if (strcmp(argv[i], "--set") == 0) {
      if (sidetrack_problem_set(pb, argv[++i]) != SIDETRACK_OK) {
        code = fail(EXIT_USAGE, sidetrack_problem_errmsg(pb));
        goto done;
      }
    } else if (strcmp(argv[i], "--json") == 0 || strcmp(argv[i], "--csv") == 0 ||
               strcmp(argv[i], "--plot") == 0) {
      i++;
    }
  if (sidetrack_problem_validate(pb) != SIDETRACK_OK) {
    code = fail(EXIT_USAGE, sidetrack_problem_errmsg(pb));
    goto done;
  }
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
  char msg[256];
  snprintf(msg, sizeof msg, "%s: unknown command (simulate, keys; see sidetrack --help)", cmd);
  return fail(EXIT_USAGE, msg);
}
