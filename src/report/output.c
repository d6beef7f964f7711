/*
 * output.c -- the JSON result of `simulate` and the per-stage CSV series.
 *
 * JSON: every number is written with 17 significant digits, so it reads back
 * to the same double; SI values except where a key names its unit (_mm, _h,
 * _m_per_h). jansson cannot represent NaN or infinity, so a non-finite value
 * anywhere is an error (SIDETRACK_ENONFINITE, naming the field) and nothing is
 * written. Both writers go through st_atomic_*: a temporary file renamed over
 * the target, so a failed write never leaves a partial file.
 */
#define _XOPEN_SOURCE 700 /* realpath */
#include "report.h"

#include <errno.h>
#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>

/* ------------------------------------------------------------------ JSON */

/* Builder state: the first failure wins (non-finite field or no memory). */
typedef struct {
  sidetrack_status status;
  char field[160];
} jb;

static void jb_fail(jb *b, sidetrack_status s, const char *prefix, const char *key) {
  if (b->status != SIDETRACK_OK) return;
  b->status = s;
  snprintf(b->field, sizeof b->field, "%s%s", prefix, key);
}

static json_t *jb_obj(jb *b, json_t *parent, const char *key, const char *prefix) {
  json_t *o = json_object();
  if (!o || json_object_set_new(parent, key, o) != 0) {
    jb_fail(b, SIDETRACK_ENOMEM, prefix, key);
    return NULL;
  }
  return o;
}

static void jb_real(jb *b, json_t *obj, const char *prefix, const char *key, double v) {
  if (!obj || b->status != SIDETRACK_OK) return;
  if (!isfinite(v)) {
    jb_fail(b, SIDETRACK_ENONFINITE, prefix, key);
    return;
  }
  if (json_object_set_new(obj, key, json_real(v)) != 0) jb_fail(b, SIDETRACK_ENOMEM, prefix, key);
}

/* A real that may be NaN or infinite: null in the JSON. */
static void jb_real_or_null(jb *b, json_t *obj, const char *prefix, const char *key, double v) {
  if (!obj || b->status != SIDETRACK_OK) return;
  if (json_object_set_new(obj, key, isfinite(v) ? json_real(v) : json_null()) != 0)
    jb_fail(b, SIDETRACK_ENOMEM, prefix, key);
}

static void jb_int(jb *b, json_t *obj, const char *prefix, const char *key, json_int_t v) {
  if (!obj || b->status != SIDETRACK_OK) return;
  if (json_object_set_new(obj, key, json_integer(v)) != 0) jb_fail(b, SIDETRACK_ENOMEM, prefix, key);
}

static void jb_str(jb *b, json_t *obj, const char *prefix, const char *key, const char *v) {
  if (!obj || b->status != SIDETRACK_OK) return;
  if (json_object_set_new(obj, key, json_string(v)) != 0) jb_fail(b, SIDETRACK_ENOMEM, prefix, key);
}

static void build_parameters(jb *b, json_t *root, const sidetrack_params *p) {
  json_t *o = jb_obj(b, root, "parameters", "");
  size_t n = sidetrack_param_count();
  for (size_t i = 0; i < n && b->status == SIDETRACK_OK; i++) {
    const sidetrack_param_info *info = sidetrack_param_at(i);
    /* the milling model's keys are inert in a baseline problem: not listed */
    if (p->model == SIDETRACK_MODEL_BASELINE && st_param_milling_only(i)) continue;
    double v;
    if (info->dim != SIDETRACK_DIM_CHOICE && sidetrack_params_get(p, info->key, &v) == SIDETRACK_OK) {
      jb_real(b, o, "parameters.", info->key, v);
    } else {
      char text[64];
      if (sidetrack_params_format(p, info->key, text, sizeof text) != SIDETRACK_OK) {
        jb_fail(b, SIDETRACK_EKEY, "parameters.", info->key);
        return;
      }
      jb_str(b, o, "parameters.", info->key, text);
    }
  }
}

/* All named metrics (metrics.c) from a vector in their named units; with a
 * problem, its metric list (the base metrics, then its statistics). */
static void build_problem_metric_values(jb *b, json_t *parent, const char *key, const double *v,
                                        const sidetrack_problem pb) {
  json_t *o = jb_obj(b, parent, key, "");
  char px[64];
  snprintf(px, sizeof px, "%s.", key);
  size_t n = pb ? sidetrack_problem_metric_count(pb) : sidetrack_metric_count();
  for (size_t i = 0; i < n; i++)
    jb_real(b, o, px, pb ? sidetrack_problem_metric_name(pb, i) : sidetrack_metric_name(i), v[i]);
}

static void build_metric_values(jb *b, json_t *parent, const char *key, const double *v) {
  build_problem_metric_values(b, parent, key, v, NULL);
}

static void build_metrics(jb *b, json_t *root, const sidetrack_result *r) {
  double v[SIDETRACK_MAX_METRICS];
  sidetrack_metrics_vector(r, v);
  build_metric_values(b, root, "metrics", v);
}

static void build_stage(jb *b, json_t *arr, int i, const sidetrack_stage_result *s, int milling) {
  char px[64];
  if (b->status != SIDETRACK_OK) return;
  json_t *o = json_object();
  if (!o || json_array_append_new(arr, o) != 0) {
    jb_fail(b, SIDETRACK_ENOMEM, "stages", "");
    return;
  }
  snprintf(px, sizeof px, "stages[%d].", i);
  jb_int(b, o, px, "stage", i + 1);
  jb_int(b, o, px, "dof", s->dof);

  json_t *nodes = jb_obj(b, o, "nodes", px);
  if (s->nfree < 0 || s->nfree > 2) {
    jb_fail(b, SIDETRACK_EINVAL, px, "nfree (not 0, 1 or 2)");
    return;
  }
  for (int j = 0; j < s->nfree && b->status == SIDETRACK_OK; j++) {
    char name[2] = {s->nodes[j].name, '\0'};
    char npx[96];
    if (name[0] != 'A' && name[0] != 'B') {
      jb_fail(b, SIDETRACK_EINVAL, px, "nodes (name is not A or B)");
      return;
    }
    snprintf(npx, sizeof npx, "%snodes.%s.", px, name);
    json_t *nd = jb_obj(b, nodes, name, px);
    jb_real(b, nd, npx, "max_abs_x_mm", s->nodes[j].max_abs_x * 1000.0);
    jb_real(b, nd, npx, "max_radius_mm", s->nodes[j].max_radius * 1000.0);
  }

  char tpx[96], spx[96];
  snprintf(tpx, sizeof tpx, "%stip.", px);
  snprintf(spx, sizeof spx, "%ssolver.", px);
  json_t *tip = jb_obj(b, o, "tip", px);
  jb_real(b, tip, tpx, "min_speed_rad_s", s->tip_min_speed);
  jb_real(b, tip, tpx, "max_speed_rad_s", s->tip_max_speed);
  jb_real(b, tip, tpx, "mean_wob_N", s->mean_wob);
  jb_real(b, tip, tpx, "max_abs_bit_torque_Nm", s->max_abs_bit_torque);
  jb_real(b, tip, tpx, "max_drive_torque_Nm", s->max_drive_torque);
  if (milling && i < 2) { /* the cutting mill's path along the face over [t_s, T] (docs/model.md 9.5) */
    jb_real(b, tip, tpx, "x_range_mm", s->tip_x_range * 1000.0);
    jb_real(b, tip, tpx, "mean_x_mm", s->tip_mean_x * 1000.0);
  }

  json_t *sol = jb_obj(b, o, "solver", px);
  jb_str(b, sol, spx, "method", sidetrack_method_name(s->method));
  jb_int(b, sol, spx, "steps", (json_int_t)s->steps);
  jb_int(b, sol, spx, "rhs_evals", (json_int_t)s->rhs_evals);
  jb_real(b, sol, spx, "wall_s", s->wall_s);
}

static void build_static(jb *b, json_t *root, const sidetrack_static_result *s) {
  json_t *o = jb_obj(b, root, "stage3_static", "");
  const char *px = "stage3_static.";
  jb_real(b, o, px, "P_N", s->P);
  jb_real(b, o, px, "T_Nm", s->T);
  jb_real(b, o, px, "F_lat_N", s->F_lat);
  jb_real(b, o, px, "x_at_A_mm", s->x_at_A * 1000.0);
  jb_real(b, o, px, "y_at_A_mm", s->y_at_A * 1000.0);
  jb_real(b, o, px, "y_tip_mm", s->y_tip * 1000.0);
}

/* Check the builder, serialise and write atomically (or to stdout). */
static sidetrack_status finish(jb *b, json_t *root, const char *path, char *msg, size_t msglen) {
  if (b->status != SIDETRACK_OK) {
    json_decref(root);
    if (b->status == SIDETRACK_ENONFINITE)
      st_msg(msg, msglen, "%s: %s is not finite; no JSON written", path, b->field);
    else if (b->status == SIDETRACK_ENOMEM)
      st_msg(msg, msglen, "%s: out of memory at %s", path, b->field);
    else
      st_msg(msg, msglen, "%s: invalid result field %s", path, b->field);
    return b->status;
  }
  return st_write_json_doc(path, root, msg, msglen);
}

/* The one serialisation of every JSON output: 17 significant digits (a
 * value reads back to the same double), keys in insertion order (jansson
 * >= 2.8 always keeps it), written atomically or to standard output. */
sidetrack_status st_write_json_doc(const char *path, json_t *root, char *msg, size_t msglen) {
  if (!root) {
    st_msg(msg, msglen, "%s: out of memory", path);
    return SIDETRACK_ENOMEM;
  }
  /* every document names the sidetrack that wrote it, first */
  json_t *doc = json_object();
  if (doc && (json_object_set_new(doc, "sidetrack_version", json_string(SIDETRACK_VERSION)) != 0 ||
              json_object_update(doc, root) != 0)) {
    json_decref(doc);
    doc = NULL;
  }
  json_decref(root);
  if (!doc) {
    st_msg(msg, msglen, "%s: out of memory", path);
    return SIDETRACK_ENOMEM;
  }
  char *text = json_dumps(doc, JSON_INDENT(2) | JSON_REAL_PRECISION(17));
  json_decref(doc);
  if (!text) {
    st_msg(msg, msglen, "%s: out of memory", path);
    return SIDETRACK_ENOMEM;
  }
  sidetrack_status st = st_write_text(path, text, msg, msglen);
  free(text);
  return st;
}

/* The shortest of %.15g, %.16g and %.17g that reads back (strtod) to the
 * same double: 0.35 for 0.35, 0.30000000000000004 for 0.1 + 0.2. 15 digits
 * are always enough when the shortest representation has 15 or fewer (a
 * double is within half an ulp, 1.1e-16 relative, of it). */
const char *st_fmt_real(char *buf, size_t n, double v) {
  for (int digits = 15; digits <= 17; digits++) {
    snprintf(buf, n, "%.*g", digits, v);
    if (!isfinite(v) || strtod(buf, NULL) == v) break;
  }
  return buf;
}

static sidetrack_status write_sim_json(const char *path, const sidetrack_problem pb,
                                       const sidetrack_params *p, const sidetrack_result *res, char *msg,
                                       size_t msglen) {
  if (!path || !*path || !p || !res) {
    st_msg(msg, msglen, "write_json: missing path, parameters or result");
    return SIDETRACK_EINVAL;
  }
  jb b = {SIDETRACK_OK, ""};
  json_t *root = json_object();
  if (!root) {
    st_msg(msg, msglen, "%s: out of memory", path);
    return SIDETRACK_ENOMEM;
  }
  if (pb) {
    jb_str(&b, root, "", "problem", sidetrack_problem_path(pb) ? sidetrack_problem_path(pb) : "");
    if (b.status == SIDETRACK_OK && st_json_source(root, pb) != 0)
      jb_fail(&b, SIDETRACK_ENOMEM, "", "problem_files");
  }
  build_parameters(&b, root, p);
  build_metrics(&b, root, res);
  json_t *stages = json_array();
  if (!stages || json_object_set_new(root, "stages", stages) != 0) {
    jb_fail(&b, SIDETRACK_ENOMEM, "stages", "");
  } else {
    for (int i = 0; i < SIDETRACK_NSTAGES; i++)
      build_stage(&b, stages, i, &res->stage[i], p->model == SIDETRACK_MODEL_MILLING);
  }
  build_static(&b, root, &res->stage3_static);

  return finish(&b, root, path, msg, msglen);
}

sidetrack_status sidetrack_write_json(const char *path, const sidetrack_params *p,
                                      const sidetrack_result *res, char *msg, size_t msglen) {
  return write_sim_json(path, NULL, p, res, msg, msglen);
}

sidetrack_status sidetrack_write_problem_json(const char *path, const sidetrack_problem pb,
                                              const sidetrack_result *res, char *msg, size_t msglen) {
  return write_sim_json(path, pb, pb ? sidetrack_problem_params(pb) : NULL, res, msg, msglen);
}

/* ------------------------------------------------------ optimisation JSON */

/* What reproduces a study's result besides the problem file's name: every
 * --set assignment in order, and each file read (the problem
 * file, its base, ...) with the SHA-256 of its content; verify applies the
 * assignments and refuses a file whose content changed. */
static void build_source(jb *b, json_t *root, const sidetrack_problem pb) {
  if (b->status == SIDETRACK_OK && st_json_source(root, pb) != 0)
    jb_fail(b, SIDETRACK_ENOMEM, "", "problem_files");
}

/* The source of every study JSON (a result reproduces from its
 * file): "overrides" and "problem_files" [{"path", "sha256"}]. */
int st_json_source(json_t *root, const sidetrack_problem pb) {
  /* where verify looks for the problem after the JSON's own directory */
  const char *pp = sidetrack_problem_path(pb);
  char *abs = pp && pp[0] ? realpath(pp, NULL) : NULL;
  int bad = abs && json_object_set_new(root, "problem_abspath", json_string(abs)) != 0;
  free(abs);
  if (bad) return -1;
  json_t *ov = json_array(), *files = json_array();
  if (!ov || !files || json_object_set_new(root, "overrides", ov) != 0) {
    json_decref(files);
    return -1;
  }
  if (json_object_set_new(root, "problem_files", files) != 0) return -1;
  for (size_t i = 0; i < sidetrack_problem_noverrides(pb); i++)
    if (json_array_append_new(ov, json_string(sidetrack_problem_override(pb, i))) != 0) return -1;
  for (size_t i = 0; i < sidetrack_problem_nfiles(pb); i++) {
    json_t *e = json_object();
    if (!e || json_array_append_new(files, e) != 0) return -1;
    if (json_object_set_new(e, "path", json_string(sidetrack_problem_file(pb, i))) != 0 ||
        json_object_set_new(e, "sha256", json_string(sidetrack_problem_file_sha256(pb, i))) != 0)
      return -1;
  }
  /* the [uncertain] distributions, SI, with their parameters named */
  size_t nu = sidetrack_problem_nuncertain(pb);
  if (nu == 0) return 0;
  static const char *const dname[] = {"uniform", "normal", "lognormal", "triangular"};
  static const char *const pname[][3] = {
      {"lower", "upper", NULL}, {"mean", "sd", NULL}, {"median", "log_sd", NULL}, {"lower", "mode", "upper"}};
  json_t *dists = json_array();
  if (!dists || json_object_set_new(root, "distributions", dists) != 0) return -1;
  for (size_t u = 0; u < nu; u++) {
    const sidetrack_uncertain_var *v = sidetrack_problem_uncertain(pb, u);
    int d = v->dist >= SIDETRACK_DIST_UNIFORM && v->dist <= SIDETRACK_DIST_TRIANGULAR ? (int)v->dist : 0;
    json_t *e = json_object();
    if (!e || json_array_append_new(dists, e) != 0) return -1;
    const double par[3] = {v->a, v->b, v->c};
    if (json_object_set_new(e, "key", json_string(v->key)) != 0 ||
        json_object_set_new(e, "distribution", json_string(dname[d])) != 0)
      return -1;
    for (int k = 0; k < 3 && pname[d][k]; k++)
      if (json_object_set_new(e, pname[d][k], isfinite(par[k]) ? json_real(par[k]) : json_null()) != 0)
        return -1;
  }
  return 0;
}

static void build_design(jb *b, json_t *parent, const sidetrack_opt opt, size_t nd, const double *x) {
  json_t *o = jb_obj(b, parent, "design", "");
  for (size_t i = 0; i < nd; i++) jb_real(b, o, "design.", st_opt_design(opt, i)->key, x[i]);
}

sidetrack_status sidetrack_write_opt_json(const char *path, const sidetrack_problem pb,
                                          const sidetrack_opt opt, const sidetrack_opt_result *res, char *msg,
                                          size_t msglen) {
  if (!path || !*path || !pb || !opt || !res) {
    st_msg(msg, msglen, "write_opt_json: missing argument");
    return SIDETRACK_EINVAL;
  }
  jb b = {SIDETRACK_OK, ""};
  json_t *root = json_object();
  if (!root) {
    st_msg(msg, msglen, "%s: out of memory", path);
    return SIDETRACK_ENOMEM;
  }
  jb_str(&b, root, "", "problem", sidetrack_problem_path(pb));
  build_source(&b, root, pb);
  jb_str(&b, root, "", "algorithm", st_opt_algorithm(opt));
  jb_str(&b, root, "", "status", res->status ? res->status : "");
  jb_int(&b, root, "", "evaluations", (json_int_t)res->evaluations);
  jb_int(&b, root, "", "failed_evaluations", (json_int_t)res->failed_evaluations);
  jb_int(&b, root, "", "seed", (json_int_t)st_opt_seed(opt));
  if (sidetrack_problem_nuncertain(pb) > 0) { /* a robust optimisation: its sample set */
    const sidetrack_uq_options *uo = sidetrack_problem_uq_options(pb);
    json_t *u = jb_obj(&b, root, "uncertain", "");
    jb_int(&b, u, "uncertain.", "samples", (json_int_t)uo->samples);
    jb_str(&b, u, "uncertain.", "sampling", sidetrack_sampling_name(uo->sampling));
    jb_int(&b, u, "uncertain.", "seed", (json_int_t)uo->seed);
  }
  json_t *start = jb_obj(&b, root, "start", "");
  build_design(&b, start, opt, res->ndesign, res->start_design);
  if (res->start_ok)
    build_problem_metric_values(&b, start, "metrics", res->start_metrics, pb);
  else if (b.status == SIDETRACK_OK)
    json_object_set_new(start, "metrics", json_null());
  json_t *best = jb_obj(&b, root, "best", "");
  build_design(&b, best, opt, res->ndesign, res->best_design);
  build_problem_metric_values(&b, best, "metrics", res->best_metrics, pb);
  json_t *ob = jb_obj(&b, best, "objective", "best.");
  const sidetrack_objective *o = st_opt_objective(opt);
  jb_str(&b, ob, "best.objective.", "name", o->metric);
  jb_str(&b, ob, "best.objective.", "sense", o->sense == SIDETRACK_MAXIMIZE ? "max" : "min");
  jb_real(&b, ob, "best.objective.", "value", res->best_objective);
  json_t *cons = json_array();
  if (!cons || json_object_set_new(best, "constraints", cons) != 0)
    jb_fail(&b, SIDETRACK_ENOMEM, "best.", "constraints");
  for (size_t i = 0; cons && i < st_opt_nconstraints(opt) && b.status == SIDETRACK_OK; i++) {
    const sidetrack_constraint *c = st_opt_constraint(opt, i);
    json_t *e = json_object();
    if (!e || json_array_append_new(cons, e) != 0) {
      jb_fail(&b, SIDETRACK_ENOMEM, "best.", "constraints");
      break;
    }
    double v = res->best_constraints[i];
    jb_str(&b, e, "best.constraints.", "metric", c->metric);
    jb_str(&b, e, "best.constraints.", "op", sidetrack_op_name(c->op));
    jb_real(&b, e, "best.constraints.", "bound", c->bound);
    jb_real(&b, e, "best.constraints.", "value", v);
    jb_real(&b, e, "best.constraints.", "margin", c->op == SIDETRACK_LE ? c->bound - v : v - c->bound);
    if (b.status == SIDETRACK_OK)
      json_object_set_new(e, "satisfied",
                          json_boolean(c->op == SIDETRACK_LE ? v <= c->bound : v >= c->bound));
  }
  if (b.status == SIDETRACK_OK) json_object_set_new(best, "feasible", json_boolean(res->feasible));
  jb_str(&b, root, "", "journal", st_opt_journal(opt));
  return finish(&b, root, path, msg, msglen);
}

/* ------------------------------------------------------------ pareto JSON */

/* Front points as JSON objects {design, metrics, optimum} appended to arr. */
static void build_front_points(jb *b, json_t *arr, const char *where, const sidetrack_problem pb,
                               const sidetrack_pareto_point *pts, size_t n) {
  size_t nd = sidetrack_problem_ndesign(pb);
  char dwhere[64];
  snprintf(dwhere, sizeof dwhere, "%sdesign.", where);
  for (size_t i = 0; arr && i < n && b->status == SIDETRACK_OK; i++) {
    json_t *pt = json_object();
    if (!pt || json_array_append_new(arr, pt) != 0) {
      jb_fail(b, SIDETRACK_ENOMEM, where, "");
      break;
    }
    json_t *d = jb_obj(b, pt, "design", where);
    for (size_t k = 0; k < nd; k++)
      jb_real(b, d, dwhere, sidetrack_problem_design(pb, k)->key, pts[i].design[k]);
    build_problem_metric_values(b, pt, "metrics", pts[i].metrics, pb);
    if (b->status == SIDETRACK_OK) json_object_set_new(pt, "optimum", json_boolean(pts[i].optimum));
  }
}

sidetrack_status sidetrack_write_pareto_json(const char *path, const sidetrack_problem pb,
                                             const sidetrack_pareto_options *po,
                                             const sidetrack_pareto_result *res, const char *journal,
                                             char *msg, size_t msglen) {
  if (!path || !*path || !pb || !po || !res || sidetrack_problem_nobjectives(pb) != 2) {
    st_msg(msg, msglen, "write_pareto_json: missing argument");
    return SIDETRACK_EINVAL;
  }
  jb b = {SIDETRACK_OK, ""};
  json_t *root = json_object();
  if (!root) {
    st_msg(msg, msglen, "%s: out of memory", path);
    return SIDETRACK_ENOMEM;
  }
  jb_str(&b, root, "", "problem", sidetrack_problem_path(pb));
  build_source(&b, root, pb);
  json_t *names = json_array(), *senses = json_array(), *front = json_array();
  if (!names || !senses || !front || json_object_set_new(root, "objectives", names) ||
      json_object_set_new(root, "senses", senses) || json_object_set_new(root, "front", front)) {
    jb_fail(&b, SIDETRACK_ENOMEM, "", "front");
  }
  for (size_t k = 0; k < 2 && b.status == SIDETRACK_OK; k++) {
    const sidetrack_objective *o = sidetrack_problem_objective(pb, k);
    json_array_append_new(names, json_string(o->metric));
    json_array_append_new(senses, json_string(o->sense == SIDETRACK_MAXIMIZE ? "max" : "min"));
  }
  build_front_points(&b, front, "front.", pb, res->front, res->npoints);
  /* the full non-dominated set the front was thinned from (the front itself
   * when it was not thinned) */
  json_t *nondom = json_array();
  if (!nondom || json_object_set_new(root, "nondominated", nondom))
    jb_fail(&b, SIDETRACK_ENOMEM, "", "nondominated");
  if (res->nondominated)
    build_front_points(&b, nondom, "nondominated.", pb, res->nondominated, res->nnondominated);
  else
    build_front_points(&b, nondom, "nondominated.", pb, res->front, res->npoints);
  jb_real(&b, root, "", "resolution", res->resolution);
  jb_int(&b, root, "", "evaluations", (json_int_t)res->evaluations);
  jb_str(&b, root, "", "method", sidetrack_pareto_method_name(po->method));
  jb_int(&b, root, "", "points", po->points);
  jb_int(&b, root, "", "feasible_evaluations", (json_int_t)res->feasible_evaluations);
  jb_int(&b, root, "", "failed_evaluations", (json_int_t)res->failed_evaluations);
  if (b.status == SIDETRACK_OK)
    json_object_set_new(root, "knee", res->knee >= 0 ? json_integer(res->knee) : json_null());
  jb_str(&b, root, "", "journal", journal ? journal : "");
  return finish(&b, root, path, msg, msglen);
}

sidetrack_status sidetrack_write_pareto_csv(const char *path, const sidetrack_problem pb,
                                            const sidetrack_pareto_result *res, char *msg, size_t msglen) {
  if (!path || !pb || !res) return SIDETRACK_EINVAL;
  st_atomic_file af;
  sidetrack_status st = st_atomic_open(&af, path, msg, msglen);
  if (st != SIDETRACK_OK) return st;
  size_t nd = sidetrack_problem_ndesign(pb), nm = sidetrack_problem_metric_count(pb);
  fprintf(af.f, "index,knee");
  for (size_t k = 0; k < nd; k++) fprintf(af.f, ",%s", sidetrack_problem_design(pb, k)->key);
  for (size_t k = 0; k < nm; k++) fprintf(af.f, ",%s", sidetrack_problem_metric_name(pb, k));
  fputc('\n', af.f);
  for (size_t i = 0; i < res->npoints; i++) {
    fprintf(af.f, "%zu,%d", i, (long)i == res->knee);
    char num[40];
    for (size_t k = 0; k < nd; k++)
      fprintf(af.f, ",%s", st_fmt_real(num, sizeof num, res->front[i].design[k]));
    for (size_t k = 0; k < nm; k++)
      fprintf(af.f, ",%s", st_fmt_real(num, sizeof num, res->front[i].metrics[k]));
    fputc('\n', af.f);
  }
  return st_atomic_commit(&af, msg, msglen);
}

/* ------------------------------------------------------------ verify JSON */

sidetrack_status sidetrack_write_verify_json(const char *path, const sidetrack_verify_report *rep, char *msg,
                                             size_t msglen) {
  if (!path || !path[0] || !rep || (rep->nchecks && !rep->checks)) {
    st_msg(msg, msglen, "write_verify_json: missing path or report");
    return SIDETRACK_EINVAL;
  }
  jb b = {SIDETRACK_OK, ""};
  json_t *root = json_object();
  if (!root) {
    st_msg(msg, msglen, "%s: out of memory", path);
    return SIDETRACK_ENOMEM;
  }
  if (rep->result[0]) { /* what was verified */
    jb_str(&b, root, "", "result", rep->result);
    if (rep->point >= 0)
      jb_int(&b, root, "", "point", (json_int_t)rep->point);
    else if (b.status == SIDETRACK_OK)
      json_object_set_new(root, "point", json_null());
    jb_str(&b, root, "", "problem", rep->problem);
    jb_str(&b, root, "", "problem_digest", rep->digest);
  }
  if (json_object_set_new(root, "verified", json_boolean(rep->verified)) != 0)
    jb_fail(&b, SIDETRACK_ENOMEM, "", "verified");
  jb_real_or_null(&b, root, "", "tolerance", rep->tolerance);
  json_t *active = json_array(), *checks = json_array();
  if (!active || json_object_set_new(root, "active_constraints", active) != 0)
    jb_fail(&b, SIDETRACK_ENOMEM, "", "active_constraints");
  if (!checks || json_object_set_new(root, "checks", checks) != 0)
    jb_fail(&b, SIDETRACK_ENOMEM, "", "checks");
  char names[sizeof rep->active + 1];
  snprintf(names, sizeof names, "%.*s", (int)sizeof rep->active, rep->active);
  for (char *s = names; *s && b.status == SIDETRACK_OK;) {
    char *comma = strchr(s, ',');
    if (comma) *comma = '\0';
    while (*s == ' ') s++;
    if (*s && json_array_append_new(active, json_string(s)) != 0)
      jb_fail(&b, SIDETRACK_ENOMEM, "", "active_constraints");
    if (!comma) break;
    s = comma + 1;
  }
  for (size_t i = 0; i < rep->nchecks && b.status == SIDETRACK_OK; i++) {
    const sidetrack_verify_check *c = &rep->checks[i];
    json_t *e = json_object();
    if (!e || json_array_append_new(checks, e) != 0) {
      jb_fail(&b, SIDETRACK_ENOMEM, "", "checks");
      break;
    }
    char check[sizeof c->check + 1], quantity[sizeof c->quantity + 1];
    snprintf(check, sizeof check, "%.*s", (int)sizeof c->check, c->check);
    snprintf(quantity, sizeof quantity, "%.*s", (int)sizeof c->quantity, c->quantity);
    /* json_string() refuses invalid UTF-8 too (a quantity is built from
     * problem keys and messages): reported as a failed field */
    jb_str(&b, e, "checks.", "check", check);
    jb_str(&b, e, "checks.", "quantity", quantity);
    jb_real_or_null(&b, e, "checks.", "reference", c->reference);
    jb_real_or_null(&b, e, "checks.", "value", c->value);
    jb_real_or_null(&b, e, "checks.", "diff", c->diff);
    jb_real_or_null(&b, e, "checks.", "tolerance", c->tolerance);
    if (b.status == SIDETRACK_OK && json_object_set_new(e, "pass", json_boolean(c->pass)) != 0)
      jb_fail(&b, SIDETRACK_ENOMEM, "checks.", "pass");
    if (b.status == SIDETRACK_OK && json_object_set_new(e, "informative", json_boolean(c->informative)) != 0)
      jb_fail(&b, SIDETRACK_ENOMEM, "checks.", "informative");
  }
  return finish(&b, root, path, msg, msglen);
}

/* ------------------------------------------------------------------- CSV */

static sidetrack_status write_series_csv(const char *path, const sidetrack_series *s, char *msg,
                                         size_t msglen) {
  st_atomic_file af;
  sidetrack_status st = st_atomic_open(&af, path, msg, msglen);
  if (st != SIDETRACK_OK) return st;
  FILE *f = af.f;
  int bad = 0;
  errno = 0;
  for (size_t c = 0; c < s->ncols && !bad; c++) {
    const char *u = s->units && s->units[c] && s->units[c][0] ? s->units[c] : "1";
    bad = fprintf(f, "%s%s [%s]", c ? "," : "", s->names[c], u) < 0;
  }
  if (!bad) bad = fputc('\n', f) == EOF;
  /* every write checked: a full disk (or RLIMIT_FSIZE, SIGXFSZ ignored by
   * the CLI) stops the export at once and removes the temporary */
  for (size_t r = 0; r < s->nrows && !bad; r++) {
    const double *row = s->data + r * s->ncols;
    for (size_t c = 0; c < s->ncols && !bad; c++) bad = fprintf(f, "%s%.10g", c ? "," : "", row[c]) < 0;
    if (!bad) bad = fputc('\n', f) == EOF;
    if ((r & 1023) == 0 && !bad) bad = ferror(f) != 0;
    if ((r & 1023) == 0 && sidetrack_interrupted()) { /* Ctrl-C stops a long export too */
      st_msg(msg, msglen, "%s: interrupted while writing", af.shown);
      st_atomic_abort(&af);
      return SIDETRACK_EINTERRUPTED;
    }
  }
  (void)path;
  if (bad || ferror(f)) return st_atomic_write_error(&af, msg, msglen);
  return st_atomic_commit(&af, msg, msglen);
}

sidetrack_status sidetrack_write_csv(const char *dir, const sidetrack_sim sim, char *msg, size_t msglen) {
  if (!dir || !*dir || !sim) {
    st_msg(msg, msglen, "write_csv: missing directory or simulator");
    return SIDETRACK_EINVAL;
  }
  /* Check all three series before creating anything. */
  sidetrack_series ser[SIDETRACK_NSTAGES];
  for (int s = 1; s <= SIDETRACK_NSTAGES; s++) {
    sidetrack_series *z = &ser[s - 1];
    memset(z, 0, sizeof *z);
    if (sidetrack_sim_series(sim, s, z) != SIDETRACK_OK || z->nrows == 0 || z->ncols == 0 || !z->data ||
        !z->names) {
      st_msg(msg, msglen,
             "%s: stage %d has no recorded time series (call sidetrack_sim_set_record before "
             "the run)",
             dir, s);
      return SIDETRACK_EINVAL;
    }
  }
  sidetrack_status st = st_mkdirs(dir, msg, msglen);
  if (st != SIDETRACK_OK) return st;
  for (int s = 1; s <= SIDETRACK_NSTAGES; s++) {
    char path[4096];
    if ((size_t)snprintf(path, sizeof path, "%s/stage%d.csv", dir, s) >= sizeof path - 32) {
      st_msg(msg, msglen, "%s: path too long", dir);
      return SIDETRACK_EIO;
    }
    st = write_series_csv(path, &ser[s - 1], msg, msglen);
    if (st != SIDETRACK_OK) return st;
  }
  return SIDETRACK_OK;
}
