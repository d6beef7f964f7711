/*
 * integrate.c -- SUNDIALS time integration of one stage.
 *
 * Methods (simulation.method):
 *   erk   ARKODE ERKStep with the Dormand-Prince 5(4) table (7 stages,
 *         FSAL) and quintic Hermite dense output; the default: the stage
 *         models are not stiff away from contact (fastest mode about
 *         3e4 rad/s). The Fehlberg 7(8) table was tried first: with MODEL's
 *         scalar atol = 1e-12 its error estimate (which rests on four stages
 *         only) stalls at about 1e-10 rad/s where a node's speed crosses
 *         zero, and stage 2 of the paper case fails with h -> 1e-8 s;
 *         Dormand-Prince passes at the same cost per accepted second.
 *   cvode CVODE BDF with Newton and a dense direct linear solver (difference
 *         quotient Jacobian): the alternative for stiff contact (the
 *         regularised axial friction mu_r F_n / v_s is stiff in contact).
 *
 * Discontinuities. The right-hand side switches where a free node touches
 * the casing (delta_i = rho_i - beta changes sign: F_n jumps by c_p v_n) and
 * where the bit lifts off (penetration p changes sign: W_b has a kink). Both
 * are root functions; at each root the integrator stops exactly there and
 * restarts (ERKStepReset / CVodeReInit), as the SUNDIALS guides prescribe for
 * a right-hand side with discontinuities.
 *
 * The run goes step by step (ONE_STEP mode with a stop time at the end), and
 * after each step the observer samples the continuous solution through the
 * dense output (ERKStepGetDky / CVodeGetDky). Callbacks follow the SUNDIALS
 * contract: 0 success, > 0 recoverable (non-finite right-hand side), < 0 fatal.
 * Integrator memory is created once per (stage size, method) and reused with
 * ReInit; the SUNContext belongs to the owning simulator (one per thread).
 */
#include "integrate.h"

#include <arkode/arkode_erkstep.h>
#include <cvode/cvode.h>
#include <math.h>
#include <nvector/nvector_serial.h>
#include <stdlib.h>
#include <string.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

struct st_integ {
  SUNContext ctx;
  sidetrack_method method;
  int neq;
  void *mem; /* ERKStep or CVODE memory */
  N_Vector y, ydky;
  SUNMatrix A;
  SUNLinearSolver LS;
  const st_stage *sm; /* the stage being integrated */
  long nrhs;
  char err[256]; /* last SUNDIALS message */
};

static int rhs(realtype t, N_Vector y, N_Vector ydot, void *ud) {
  st_integ *ig = ud;
  ig->nrhs++;
  return st_stage_rhs(ig->sm, t, N_VGetArrayPointer(y), N_VGetArrayPointer(ydot));
}

/* Switching functions: contact of each free node, then the bit. */
static int roots(realtype t, N_Vector yv, realtype *g, void *ud) {
  st_integ *ig = ud;
  const st_stage *sm = ig->sm;
  const double *y = N_VGetArrayPointer(yv);
  int n = 0;
  if (sm->contact_on)
    for (int i = 0; i < sm->nf; i++) {
      double x = y[st_ix(sm, i)], yy = y[st_iy(sm, i)];
      g[n++] = sqrt(x * x + yy * yy) - sm->d.beta;
    }
  if (sm->bit_on) {
    int tip = sm->na - 1;
    g[n++] = st_bit_penetration(sm, t, y[st_iz(sm, tip)], y[st_iphi(sm, tip)]);
  }
  return 0;
}

static int nroots(const st_stage *sm) { return (sm->contact_on ? sm->nf : 0) + (sm->bit_on ? 1 : 0); }

static void errh(int code, const char *module, const char *function, char *msg, void *ud) {
  st_integ *ig = ud;
  (void)code;
  snprintf(ig->err, sizeof ig->err, "%s %s: %s", module, function, msg);
}

st_integ *st_integ_create(SUNContext ctx, sidetrack_method method, int neq) {
  st_integ *ig = calloc(1, sizeof *ig);
  if (!ig) return NULL;
  ig->ctx = ctx;
  ig->method = method;
  ig->neq = neq;
  ig->y = N_VNew_Serial(neq, ctx);
  ig->ydky = N_VNew_Serial(neq, ctx);
  if (!ig->y || !ig->ydky) goto fail;
  /* fused vector kernels: one pass for the Runge-Kutta stage sums instead
   * of a chain of N_VLinearSum calls (off by default in NVECTOR_SERIAL);
   * the integrators clone their work vectors from y and inherit this */
  N_VEnableFusedOps_Serial(ig->y, SUNTRUE);
  N_VEnableFusedOps_Serial(ig->ydky, SUNTRUE);
  N_VConst(0.0, ig->y);
  if (method == SIDETRACK_ERK) {
    ig->mem = ERKStepCreate(rhs, 0.0, ig->y, ctx);
    if (!ig->mem) goto fail;
    ERKStepSetErrHandlerFn(ig->mem, errh, ig);
    ERKStepSetUserData(ig->mem, ig);
    if (ERKStepSetTableNum(ig->mem, ARKODE_DORMAND_PRINCE_7_4_5) != ARK_SUCCESS) goto fail;
    ERKStepSetNoInactiveRootWarn(ig->mem);
  } else {
    ig->mem = CVodeCreate(CV_BDF, ctx);
    if (!ig->mem) goto fail;
    CVodeSetErrHandlerFn(ig->mem, errh, ig);
    if (CVodeInit(ig->mem, rhs, 0.0, ig->y) != CV_SUCCESS) goto fail;
    CVodeSetUserData(ig->mem, ig);
    ig->A = SUNDenseMatrix(neq, neq, ctx);
    ig->LS = SUNLinSol_Dense(ig->y, ig->A, ctx);
    if (!ig->A || !ig->LS || CVodeSetLinearSolver(ig->mem, ig->LS, ig->A) != CV_SUCCESS) goto fail;
    CVodeSetNoInactiveRootWarn(ig->mem);
  }
  return ig;
fail:
  st_integ_destroy(ig);
  return NULL;
}

void st_integ_destroy(st_integ *ig) {
  if (!ig) return;
  if (ig->mem) {
    if (ig->method == SIDETRACK_ERK)
      ERKStepFree(&ig->mem);
    else
      CVodeFree(&ig->mem);
  }
  if (ig->LS) SUNLinSolFree(ig->LS);
  if (ig->A) SUNMatDestroy(ig->A);
  if (ig->y) N_VDestroy(ig->y);
  if (ig->ydky) N_VDestroy(ig->ydky);
  free(ig);
}

static int dense(void *ud, double t, double *out) {
  st_integ *ig = ud;
  int flag = ig->method == SIDETRACK_ERK ? ERKStepGetDky(ig->mem, t, 0, ig->ydky)
                                         : CVodeGetDky(ig->mem, t, 0, ig->ydky);
  if (flag != 0) return -1;
  memcpy(out, N_VGetArrayPointer(ig->ydky), (size_t)ig->neq * sizeof *out);
  return 0;
}

/* (Re)start the integrator at (t, y): used at t = 0 and at every switch. */
static int restart(st_integ *ig, double t, int first) {
  if (ig->method == SIDETRACK_ERK) {
    if (first) return ERKStepReInit(ig->mem, rhs, t, ig->y);
    return ERKStepReset(ig->mem, t, ig->y);
  }
  return CVodeReInit(ig->mem, t, ig->y);
}

sidetrack_status st_integ_run(st_integ *ig, const st_stage *sm, const double *y0, st_observer *ob,
                              st_run_stats *stats, char *msg, size_t msglen) {
  const sidetrack_params *p = sm->p;
  double t0 = st_now();
  memset(stats, 0, sizeof *stats);
  if (sm->neq != ig->neq) return SIDETRACK_EINVAL;
  ig->sm = sm;
  ig->nrhs = 0;
  ig->err[0] = '\0';
  double *y = N_VGetArrayPointer(ig->y);
  memcpy(y, y0, (size_t)sm->neq * sizeof *y);
  double T = p->duration;
  int flag;
  int nr = nroots(sm);
  if (ig->method == SIDETRACK_ERK) {
    flag = restart(ig, 0.0, 1);
    if (!flag) flag = ERKStepSStolerances(ig->mem, p->rtol, p->atol);
    if (!flag) flag = ERKStepSetStopTime(ig->mem, T);
    if (!flag) flag = ERKStepSetMaxNumSteps(ig->mem, -1); /* the budget is ours */
    if (!flag) flag = ERKStepRootInit(ig->mem, nr, nr ? roots : NULL);
  } else {
    flag = restart(ig, 0.0, 1);
    if (!flag) flag = CVodeSStolerances(ig->mem, p->rtol, p->atol);
    if (!flag) flag = CVodeSetStopTime(ig->mem, T);
    if (!flag) flag = CVodeSetMaxNumSteps(ig->mem, -1);
    if (!flag) flag = CVodeRootInit(ig->mem, nr, nr ? roots : NULL);
  }
  if (flag) {
    st_msg(msg, msglen, "stage %d: integrator set-up failed: %s", sm->stage, ig->err);
    return SIDETRACK_ESOLVER;
  }
  if (st_obs_start(ob, 0.0, y0) != 0) {
    st_msg(msg, msglen, "stage %d: out of memory", sm->stage);
    return SIDETRACK_ENOMEM;
  }
  double t = 0.0;
  long budget = (long)p->max_steps;
  sidetrack_status st = SIDETRACK_OK;
  while (t < T) {
    if (stats->steps >= budget) {
      st_msg(msg, msglen,
             "stage %d: step budget simulation.max_steps = %ld exhausted at t = %.6g s of %.6g s", sm->stage,
             budget, t, T);
      st = SIDETRACK_ESTEPS;
      break;
    }
    /* ---- harden (issue 10): Ctrl-C and the wall-clock budget, once per step */
    if ((st = st_guard_check(sm->stage, t, T, msg, msglen)) != SIDETRACK_OK) break;
    /* ---- end harden */
    flag = ig->method == SIDETRACK_ERK ? ERKStepEvolve(ig->mem, T, ig->y, &t, ARK_ONE_STEP)
                                       : CVode(ig->mem, T, ig->y, &t, CV_ONE_STEP);
    if (flag < 0) {
      st_msg(msg, msglen, "stage %d: %s at t = %.6g s: %s", sm->stage,
             ig->method == SIDETRACK_ERK ? ERKStepGetReturnFlagName(flag) : CVodeGetReturnFlagName(flag), t,
             ig->err[0] ? ig->err : "integration failed");
      st = SIDETRACK_ESOLVER;
      break;
    }
    stats->steps++;
    for (int i = 0; i < sm->neq; i++)
      if (!isfinite(y[i])) {
        st_msg(msg, msglen, "stage %d: non-finite state at t = %.6g s", sm->stage, t);
        st = SIDETRACK_ENONFINITE;
        break;
      }
    if (st != SIDETRACK_OK) break;
    if (st_obs_advance(ob, t, y, dense, ig) != 0) {
      st_msg(msg, msglen, "stage %d: dense output failed at t = %.6g s", sm->stage, t);
      st = SIDETRACK_ESOLVER;
      break;
    }
    if (flag == ARK_ROOT_RETURN /* == CV_ROOT_RETURN */) {
      stats->roots++;
      if (t < T) {
        if (restart(ig, t, 0) != 0) {
          st_msg(msg, msglen, "stage %d: restart failed at t = %.6g s: %s", sm->stage, t, ig->err);
          st = SIDETRACK_ESOLVER;
          break;
        }
        stats->restarts++;
      }
    }
  }
  stats->rhs_evals = ig->nrhs;
  stats->wall_s = st_now() - t0;
  return st;
}
