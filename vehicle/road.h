/*
 * Road: a flat paved surface (z = 0) along x, with lane markings, friction
 * patches and road edges that drop off to a lower-friction shoulder (seed
 * 002 §6.2, run-off-road: "roadway edge drop-off and surface friction
 * differences" felt through the wheel).
 *
 * Cross-section at an edge (right edge shown, y to the left):
 *
 *        shoulder (mu_shoulder)  ramp      paved (mu)
 *     z=-drop ______________ /‾‾‾‾‾‾‾‾‾‾‾‾‾‾‾‾‾‾‾‾‾ z = 0
 *                      y_m - ramp  y_m
 *
 * The ramp is a plane of width ramp_width_m (a steep step; a true vertical
 * step cannot be felt by a point-contact tyre), its normal tilts towards the
 * shoulder, so a tyre on it is pushed off the road and must be steered back
 * against it: the edge is felt in the wheel. The shoulder continues flat.
 *
 * Friction patches are rectangles in x, y with their own mu; where patches
 * overlap the last one wins; patches override paved and shoulder friction.
 *
 * Query: veh_road_query() reads only the def, allocates nothing and is
 * deterministic; the renderer draws from the same exported def.
 *
 * Parameter file (libconfig via core/params.h), group `road`, every key
 * optional (defaults: infinite dry road, mu 1):
 *
 *     road: {
 *         mu = 1.0;
 *         lane_width_m = 3.5;  lanes = 2;     # markings, for the renderer
 *         right_edge: { y_m = -3.6; drop_m = 0.06; ramp_width_m = 0.03; shoulder_mu = 0.55; };
 *         left_edge:  { y_m =  3.6; drop_m = 0.0;  ramp_width_m = 0.03; shoulder_mu = 0.55; };
 *         patches: { x_min_m = [50.0]; x_max_m = [80.0]; y_min_m = [-1.8];
 *                    y_max_m = [0.0];  mu = [0.3]; };
 *     };
 */
#ifndef STEERLAB_VEH_ROAD_H
#define STEERLAB_VEH_ROAD_H

#include "core.h"

#define VEH_ROAD_MAX_PATCHES 16

typedef struct veh_road_patch {
	double x_min_m, x_max_m, y_min_m, y_max_m;
	double mu;
} veh_road_patch;

typedef struct veh_road_edge {
	int enabled;
	double y_m;          /* lateral position of the paved edge (top of the ramp) */
	double drop_m;       /* shoulder lies this far below the road (>= 0) */
	double ramp_width_m; /* horizontal width of the drop (> 0) */
	double shoulder_mu;  /* friction of the shoulder and the ramp */
} veh_road_edge;

typedef struct veh_road_def {
	double mu;           /* paved friction (scale of the tyre's nominal) */
	double lane_width_m; /* markings only: lanes of this width, lane 0 right of y = 0 */
	int lanes;
	veh_road_edge right_edge; /* y_m < left_edge.y_m when both enabled */
	veh_road_edge left_edge;
	int n_patches;
	veh_road_patch patches[VEH_ROAD_MAX_PATCHES];
} veh_road_def;

/* The road is the def itself: a query reads only these numbers. */
typedef veh_road_def veh_road;

enum {
	VEH_SURFACE_PAVED = 0,
	VEH_SURFACE_RAMP = 1,
	VEH_SURFACE_SHOULDER = 2,
	VEH_SURFACE_PATCH = 3,
};

typedef struct veh_road_point {
	double height_m;  /* z of the surface at (x, y) */
	double normal[3]; /* unit, pointing up out of the surface */
	double mu;        /* friction scale at the point */
	int surface;      /* VEH_SURFACE_* (PATCH when a patch set mu) */
	int patch;        /* index of the patch that set mu, or -1 */
} veh_road_point;

/* Infinite flat dry road, mu 1, no edges, no patches; lane width 3.5 m, 2 lanes. */
veh_road_def veh_road_default_def(void);

/* Checks a def (edge order, widths, mu in [0, 2], patch rectangles). */
int veh_road_def_check(const veh_road_def *def, core_err *e);

/* Reads group `group` (usually "road") into *def, starting from the default;
 * a missing group gives the default. Errors name file, line and key. */
struct core_params;
int veh_road_def_from_params(struct core_params *p, const char *group, veh_road_def *def,
                             core_err *e);

void veh_road_query(const veh_road *road, double x_m, double y_m, veh_road_point *out);

/* Flat everywhere (no edge, no patch): every query gives height 0, normal
 * (0, 0, 1) and mu = road->mu. */
static inline int veh_road_is_flat(const veh_road *road)
{
	return !road->right_edge.enabled && !road->left_edge.enabled && road->n_patches == 0;
}

#endif
