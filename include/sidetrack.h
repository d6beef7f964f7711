/*
 * sidetrack.h -- the whole public API of libsidetrack.
 *
 * libsidetrack simulates a casing-window sidetracking tool (watermelon mill A,
 * pilot mill B, window mill C on one body) in the three milling stages of
 * Energies 2023, 16, 588, and turns the vibration into window geometry. The
 * model is the project's baseline reading of the paper, ../shared/MODEL.md;
 * section numbers below ("MODEL 3") refer to it.
 *
 * Conventions (NLopt-like):
 *  - every call returns a sidetrack_status; sidetrack_strerror() names it;
 *  - opaque handles come in create/destroy pairs; destroy accepts NULL;
 *  - each handle keeps its last error message (sidetrack_*_errmsg);
 *  - SI units everywhere (m, kg, s, N, Pa, rad); conversion happens only when
 *    a problem file or a --set value is read, and when results are written;
 *  - the library never prints and never exits.
 */
#ifndef SIDETRACK_H
#define SIDETRACK_H

#include <stddef.h>
#include <stdio.h>

#ifdef __cplusplus
extern "C" {
#endif

#define SIDETRACK_VERSION "0.1.0"

/* ------------------------------------------------------------------ status */

typedef enum {
  SIDETRACK_OK = 0,
  SIDETRACK_EINVAL,     /* invalid argument or parameter value */
  SIDETRACK_ESYNTAX,    /* malformed problem-file line or value */
  SIDETRACK_EKEY,       /* unknown key or section, missing section */
  SIDETRACK_EUNIT,      /* unknown unit, or a unit of the wrong dimension */
  SIDETRACK_EGEOMETRY,  /* impossible geometry (tool wider than casing, ...) */
  SIDETRACK_EDOMAIN,    /* argument outside a function's domain */
  SIDETRACK_EIO,        /* file could not be read or written */
  SIDETRACK_ENOMEM,     /* allocation failed */
  SIDETRACK_ESOLVER,    /* the time integrator failed */
  SIDETRACK_ESTEPS,     /* the step budget (simulation.max_steps) ran out */
  SIDETRACK_ENONFINITE  /* NaN or infinity in the state or a result */
} sidetrack_status;

/* A short constant description of a status ("unknown key", ...). */
const char *sidetrack_strerror(sidetrack_status s);

/* -------------------------------------------------------------- parameters */

typedef enum { SIDETRACK_ERK = 0, SIDETRACK_CVODE = 1 } sidetrack_method;

/* MODEL 2: `beam` = inverse flexibility of a pinned-pinned beam (baseline),
 * `paper` = the printed diagonal values 33 EI/L^3 and 48 EI/L^3. */
typedef enum { SIDETRACK_LATERAL_BEAM = 0, SIDETRACK_LATERAL_PAPER = 1 } sidetrack_lateral;

/* Model switches for verification runs (not problem-file keys). */
enum {
  SIDETRACK_NO_BIT = 1u << 0,        /* W_b = T_b = 0 (and no W0 in the static state) */
  SIDETRACK_NO_CONTACT = 1u << 1,    /* casing contact forces off */
  SIDETRACK_NO_UNBALANCE = 1u << 2,  /* Eq. 18 unbalance off */
  SIDETRACK_NO_GRAVITY = 1u << 3,    /* g = 0 */
  SIDETRACK_NO_WHIPSTOCK = 1u << 4,  /* F_ob sin(alpha) off */
  SIDETRACK_TOP_FIXED = 1u << 5      /* top held still: v0 = theta = 0, start at rest */
};

/* All model inputs, SI. Field comments give the problem-file key
 * (MODEL 8). Fill with sidetrack_params_preset() and check with
 * sidetrack_params_validate(). */
typedef struct {
  double L1, L2, L3;          /* tool.L1/L2/L3: top-A, A-B, B-C spacing [m] */
  double Do, Di;              /* tool.outer_diameter, tool.inner_diameter [m] */
  double d_mill;              /* tool.window_mill_diameter, Eq. 59's d [m] */
  double e;                   /* tool.eccentricity [m] */
  double m_b;                 /* tool.unbalanced_mass [kg]; Table 1, unused by the baseline */
  double E, G, rho;           /* material.youngs_modulus/shear_modulus [Pa], density [kg/m^3] */
  double Dc;                  /* casing.inner_diameter, contact clearance [m] */
  double D, wall;             /* casing.diameter, casing.wall_thickness: Eq. 59's D, delta [m] */
  double alpha, F_ob;         /* whipstock.angle [rad], whipstock.support_force [N] */
  double W0, theta, phi_t0;   /* operation.wob [N], speed [rad/s], initial_twist [rad] */
  double k_p, c_p, mu_r, v_s; /* contact.stiffness/damping/friction/axial_slip_velocity */
  double k_c;                 /* bit.stiffness [N/m] */
  double mu_e, mu_d;          /* bit.static_friction, bit.dynamic_friction */
  double eps, tau;            /* bit.steepness, bit.decay [s/rad] */
  double zeta, s0, n_b;       /* bit.cutting_coefficient, surface_amplitude [m], lobes */
  double c1, c2;              /* bit.rop_c1 [SI], bit.rop_c2 [m/s] (Eq. 57) */
  double c_a, c_b, c_t;       /* damping.axial, lateral [N s/m], torsional [N m s/rad] */
  double F_lat;               /* stage3.lateral_force [N] */
  double P3, T3;              /* stage3.wob [N], stage3.torque [N m]; used when not auto */
  int P3_auto, T3_auto;       /* 1: P3 = W0, T3 = max |T_b| of stage 3 (MODEL 6) */
  double duration;            /* simulation.duration, per stage [s] */
  double rtol, atol;          /* simulation.rtol, simulation.atol (scalar, SI) */
  double g;                   /* simulation.gravity [m/s^2] */
  double max_steps;           /* simulation.max_steps: step budget per stage */
  double output_step;         /* simulation.output_step: time-series grid for CSV/plots [s] */
  sidetrack_method method;    /* simulation.method: erk | cvode */
  sidetrack_lateral lateral;  /* simulation.lateral_stiffness: beam | paper */
  unsigned flags;             /* SIDETRACK_NO_* switches; 0 for the model */
} sidetrack_params;

/* Named presets: "paper" (MODEL 8 defaults, the paper's case). */
sidetrack_status sidetrack_params_preset(sidetrack_params *p, const char *name);

/* One validation function: finiteness, positivity, geometry. On failure
 * writes "KEY: reason" into msg (may be NULL). */
sidetrack_status sidetrack_params_validate(const sidetrack_params *p, char *msg, size_t msglen);

/* Physical dimension of a key's value; selects the units it accepts. */
typedef enum {
  SIDETRACK_DIM_NONE = 0,  /* dimensionless: bare number only */
  SIDETRACK_DIM_LENGTH,
  SIDETRACK_DIM_FORCE,
  SIDETRACK_DIM_MASS,
  SIDETRACK_DIM_PRESSURE,
  SIDETRACK_DIM_STIFFNESS,      /* N/m */
  SIDETRACK_DIM_DAMPING,        /* N s/m */
  SIDETRACK_DIM_TORQUE,         /* N m */
  SIDETRACK_DIM_ROT_DAMPING,    /* N m s/rad */
  SIDETRACK_DIM_ANGLE,
  SIDETRACK_DIM_ANGULAR_SPEED,
  SIDETRACK_DIM_TIME,
  SIDETRACK_DIM_DENSITY,
  SIDETRACK_DIM_ACCELERATION,
  SIDETRACK_DIM_VELOCITY,
  SIDETRACK_DIM_INV_ANGULAR_SPEED, /* s/rad */
  SIDETRACK_DIM_SI,             /* composite SI unit: bare number only */
  SIDETRACK_DIM_CHOICE          /* a word from a fixed list (e.g. erk | cvode) */
} sidetrack_dim;

typedef struct {
  const char *key;      /* "tool.L1" */
  sidetrack_dim dim;
  const char *si_unit;  /* "m", "N", ... ("" when dimensionless) */
  const char *choices;  /* "erk|cvode" for DIM_CHOICE; "auto" allowed for stage3 loads */
  const char *help;     /* symbol and source, one line */
} sidetrack_param_info;

/* The key table (MODEL 8), in problem-file order. */
size_t sidetrack_param_count(void);
const sidetrack_param_info *sidetrack_param_at(size_t i);
const sidetrack_param_info *sidetrack_param_find(const char *key);

/* Read one key as text in SI ("0.64", "erk", "auto"), for JSON and listings. */
sidetrack_status sidetrack_params_format(const sidetrack_params *p, const char *key, char *buf,
                                         size_t buflen);
/* Numeric value of a key in SI; EINVAL for choice keys and for "auto". */
sidetrack_status sidetrack_params_get(const sidetrack_params *p, const char *key, double *value);
/* Set a key from text "NUMBER [UNIT]" or a choice word; msg gets the reason. */
sidetrack_status sidetrack_params_set(sidetrack_params *p, const char *key, const char *text,
                                      char *msg, size_t msglen);
/* Set a numeric key from an SI value (design variables). */
sidetrack_status sidetrack_params_set_si(sidetrack_params *p, const char *key, double value);

/* Parse "NUMBER [UNIT]" for a dimension into SI. */
sidetrack_status sidetrack_parse_quantity(const char *text, sidetrack_dim dim, double *si, char *msg,
                                          size_t msglen);

/* ----------------------------------------------------------- problem files */

/* A problem: the model parameters read from an INI file plus --set overrides.
 * Errors carry "FILE:LINE: KEY: reason" in sidetrack_problem_errmsg(). */
typedef struct sidetrack_problem_s *sidetrack_problem;

sidetrack_problem sidetrack_problem_create(void);
void sidetrack_problem_destroy(sidetrack_problem pb);
sidetrack_status sidetrack_problem_load(sidetrack_problem pb, const char *path);
/* "KEY=VALUE" as on the command line. */
sidetrack_status sidetrack_problem_set(sidetrack_problem pb, const char *assignment);
/* Final validation (geometry, ranges) of the loaded and overridden values. */
sidetrack_status sidetrack_problem_validate(sidetrack_problem pb);
const sidetrack_params *sidetrack_problem_params(const sidetrack_problem pb);
const char *sidetrack_problem_path(const sidetrack_problem pb);
const char *sidetrack_problem_errmsg(const sidetrack_problem pb);

/* ----------------------------------------------------------------- results */

#define SIDETRACK_NSTAGES 3

typedef struct {
  char name;          /* 'A' or 'B' */
  double max_abs_x;   /* max_t |x_i(t)| [m] */
  double max_radius;  /* max_t sqrt(x_i^2 + y_i^2) [m] */
} sidetrack_node_result;

typedef struct {
  int stage;                /* 1, 2, 3 */
  int dof;                  /* 10, 6, 2 */
  int nfree;                /* laterally free nodes listed in nodes[] */
  sidetrack_node_result nodes[2];
  double tip_min_speed, tip_max_speed; /* min/max of phi_tip' [rad/s] */
  double mean_wob;          /* (1/T) integral of W_b dt [N] */
  double max_abs_bit_torque;/* max_t |T_b| [N m] */
  long steps, rhs_evals, restarts; /* internal steps, RHS calls, restarts at switches */
  double wall_s;            /* wall time of the stage [s] */
  sidetrack_method method;
} sidetrack_stage_result;

typedef struct {
  double P, T, F_lat;       /* loads used [N, N m, N] */
  double x_at_A, y_at_A;    /* deflection at z = L1 [m] */
  double y_tip;             /* y at z = L [m] */
} sidetrack_static_result;

typedef struct {
  double overcut, w1, w2, w3;       /* [m] */
  double ideal_width, final_width;  /* [m] */
  double clearance;                 /* [m], negative = contact */
  double rop;                       /* [m/s] */
  double window_length;             /* [m] */
  double milling_time;              /* [s] */
  double peak_bit_torque;           /* [N m] */
  double stick_slip;                /* [1] */
} sidetrack_metrics;

typedef struct {
  sidetrack_metrics metrics;
  sidetrack_stage_result stage[SIDETRACK_NSTAGES];
  sidetrack_static_result stage3_static;
} sidetrack_result;

/* -------------------------------------------------------------- simulation */

/* A simulator: owns one SUNContext and the integrator memories of the three
 * stages, reused (ReInit) from run to run. One per thread. */
typedef struct sidetrack_sim_s *sidetrack_sim;

sidetrack_sim sidetrack_sim_create(void);
void sidetrack_sim_destroy(sidetrack_sim sim);
/* Record time series on the p->output_step grid during the next runs. */
sidetrack_status sidetrack_sim_set_record(sidetrack_sim sim, int on);
/* The full evaluation: three stages, the stage-3 beam, Eq. 59, the metrics. */
sidetrack_status sidetrack_sim_run(sidetrack_sim sim, const sidetrack_params *p,
                                   sidetrack_result *res);
/* Only stage s (1..3); res->stage[s-1] is filled. */
sidetrack_status sidetrack_sim_run_stage(sidetrack_sim sim, const sidetrack_params *p, int stage,
                                         sidetrack_result *res);
const char *sidetrack_sim_errmsg(const sidetrack_sim sim);

/* A recorded time series of one stage (valid until the next run). Row r has
 * ncols values; column names and units describe them. */
typedef struct {
  int stage;
  size_t nrows, ncols;
  const double *data;          /* row-major nrows x ncols */
  const char *const *names;    /* "t", "x_A", ..., "phi_C_dot", "W_b", "T_b" */
  const char *const *units;    /* "s", "m", ... */
} sidetrack_series;

sidetrack_status sidetrack_sim_series(const sidetrack_sim sim, int stage, sidetrack_series *out);

/* ------------------------------------------------------------ model pieces */

/* Section properties, Eqs. 3-4: A_s [m^2], I [m^4]. */
void sidetrack_section(double Do, double Di, double *A_s, double *I_2nd);

/* MODEL 2: lateral stiffness of n (1 or 2) free nodes at positions z[] on a
 * pinned-pinned beam of span S: K = F^-1, row-major n x n. */
sidetrack_status sidetrack_lateral_stiffness(double EI, double S, int n, const double *z,
                                             double *K);

/* MODEL 6: static beam-column, clamped at 0, free at L, tip load F in +y,
 * compression P >= 0, axial torque T. Deflection at nz points z[]. */
sidetrack_status sidetrack_beam_column(double EI, double L, double P, double T, double F,
                                       size_t nz, const double *z, double *x, double *y);

/* MODEL 7, Eq. 59: window width at offset x in [0, d + delta], D > d > 0. */
sidetrack_status sidetrack_window_width(double D, double d, double delta, double x, double *W);
/* max over the domain of W (equals d when the maximiser lies inside). */
sidetrack_status sidetrack_window_ideal(double D, double d, double delta, double *Wmax,
                                        double *x_at_max);

/* Eq. 57: ROP = c1 W0 sqrt(theta) + c2 [m/s]. */
double sidetrack_rop(const sidetrack_params *p);

/* ------------------------------------------------------------------ output */

/* JSON of `simulate` (shape in the README); written to a temporary file and
 * renamed, or to stdout when path is "-". */
sidetrack_status sidetrack_write_json(const char *path, const sidetrack_params *p,
                                      const sidetrack_result *res, char *msg, size_t msglen);
/* One CSV per stage, stageN.csv, header row with units. */
sidetrack_status sidetrack_write_csv(const char *dir, const sidetrack_sim sim, char *msg,
                                     size_t msglen);
/* PNG and SVG figures (MODEL figures 6-16). */
sidetrack_status sidetrack_write_plots(const char *dir, const sidetrack_sim sim,
                                       const sidetrack_params *p, const sidetrack_result *res,
                                       char *msg, size_t msglen);

#ifdef __cplusplus
}
#endif
#endif /* SIDETRACK_H */
