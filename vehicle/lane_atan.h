/* Four atan2 at once with the tyres' atan kernel (lane_atan.c). */
#ifndef STEERLAB_VEHICLE_LANE_ATAN_H
#define STEERLAB_VEHICLE_LANE_ATAN_H

/* out[l] = atan2(y[l], x[l]) lane by lane, within 4 ulp of libm (the kernel's
 * bound; the quotient y / x adds at most 1 ulp of the argument). */
void veh_k_atan2_4(const double y[4], const double x[4], double out[4]);
/* The same for eight lanes in one call (two vectors of four). */
void veh_k_atan2_8(const double y[8], const double x[8], double out[8]);

#endif
