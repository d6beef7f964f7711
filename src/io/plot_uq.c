#include "internal.h"
sidetrack_status sidetrack_write_uq_plots(const char *dir, const sidetrack_problem pb,
                                          const sidetrack_uq_result *res, char *msg, size_t msglen) {
  (void)dir, (void)pb, (void)res;
  st_msg(msg, msglen, "uq plots: not built yet");
  return SIDETRACK_EINVAL;
}
sidetrack_status sidetrack_write_cal_plot(const char *dir, const sidetrack_cal_result *res, char *msg,
                                          size_t msglen) {
  (void)dir, (void)res;
  st_msg(msg, msglen, "calibrate plots: not built yet");
  return SIDETRACK_EINVAL;
}
