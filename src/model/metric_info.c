/*
 * metric_info.c -- what each metric means: its unit, its formula
 * in words and the part of the run it is taken over. `sidetrack keys
 * --metrics` and the man page print this table; the definitions follow
 * src/solve/simulate.c (docs/model.md 7) and src/model/metrics.c.
 *
 * Every extreme is over the continuous solution of a stage's whole run,
 * t = 0 to simulation.duration, the start-up from the static state
 * included (observe.c). The table is looked up by name, so it may define
 * names a build does not report yet (peak_drive_torque_Nm, the per-stage
 * x_range_mm and mean_x_mm of the milling model).
 */
#include "model.h"

#include <string.h>

static const sidetrack_metric_info table[] = {
    {"overcut_mm", "mm", "w1_mm + w2_mm + w3_mm: how much wider than ideal the tool cuts the window",
     "stages 1 and 2 (whole runs) and the stage-3 beam-column"},
    {"w1_mm", "mm", "largest lateral displacement |x| of the free nodes A and B", "stage 1, whole run"},
    {"w2_mm", "mm", "largest lateral displacement |x| of node A", "stage 2, whole run"},
    {"w3_mm", "mm", "|x| of the stage-3 beam-column at z = L1 (node A), a static solution",
     "stage 3 (static: P, T, F_lat)"},
    {"ideal_width_mm", "mm",
     "max over x of the window width W(x) of Eq. 59 (casing.diameter, tool.window_mill_diameter, "
     "casing.wall_thickness)",
     "geometry only"},
    {"final_width_mm", "mm", "ideal_width_mm + overcut_mm", "as its terms"},
    {"clearance_mm", "mm",
     "beta - the largest radial excursion rho = sqrt(x^2 + y^2) of any free node, beta = "
     "(casing.inner_diameter - "
     "tool.outer_diameter)/2; < 0 means the tool reached the casing",
     "every stage, whole runs"},
    {"rop_m_per_h", "m/h",
     "rate of penetration of Eq. 57, c1 W0 sqrt(theta) + c2 (bit.rop_c1, operation.wob, operation.speed, "
     "bit.rop_c2)",
     "operating point only"},
    {"window_length_m", "m",
     "(tool.window_mill_diameter + casing.wall_thickness)/tan(whipstock.angle): the window's length",
     "geometry only"},
    {"milling_time_h", "h", "window_length_m / rop_m_per_h", "operating point only"},
    {"peak_bit_torque_Nm", "N m", "largest |T_b|, the torque at the bit (reaction of the rock)",
     "max over the stages, whole runs"},
    {"stick_slip", "1",
     "(max - min of the tip speed phi_tip')/(2 theta), theta = operation.speed: 0 steady; 1 a swing from 0 "
     "to 2 theta",
     "max over the stages, whole runs"},
    {"peak_drive_torque_Nm", "N m",
     "largest |torque| the top drive (or the restraint) delivers to the string",
     "max over the stages, whole runs"},
    {"x_range_mm", "mm", "per stage and free node: max - min of the lateral displacement x",
     "that stage, whole run"},
    {"mean_x_mm", "mm", "per stage and free node: time mean of the lateral displacement x",
     "that stage, whole run"},
};
#define NINFO (sizeof table / sizeof table[0])

const sidetrack_metric_info *sidetrack_metric_info_find(const char *name) {
  if (!name) return NULL;
  for (size_t i = 0; i < NINFO; i++)
    if (strcmp(table[i].name, name) == 0) return &table[i];
  return NULL;
}

size_t sidetrack_metric_info_count(void) { return NINFO; }

const sidetrack_metric_info *sidetrack_metric_info_at(size_t i) { return i < NINFO ? &table[i] : NULL; }
