/* tire_grid_gen: writes tests/tire_grid_ref.h, the checksums of the tyre grid
 * (tire_grid.h) as the code it is built against computes them. */
#include "tire_grid.h"

#include <stdio.h>

int main(void)
{
	static double s[TIRE_GRID_DEFS][TIRE_GRID_OUT][3];
	int bad;
	tire_grid_checksums(s, &bad);
	printf("/* Written by tire_grid_gen (tests/tire_grid.h) from the tyre code before the\n"
	       " * performance pass of 2026-12-13; %d grid points, %d non-finite outputs. */\n",
	       tire_grid_points(), bad);
	printf("static const int tire_grid_ref_bad = %d;\n", bad);
	printf("static const double tire_grid_ref[%d][%d][3] = {\n", TIRE_GRID_DEFS, TIRE_GRID_OUT);
	for (int k = 0; k < TIRE_GRID_DEFS; k++) {
		printf("        {\n");
		for (int j = 0; j < TIRE_GRID_OUT; j++)
			printf("                {%a, %a, %a},\n", s[k][j][0], s[k][j][1],
			       s[k][j][2]);
		printf("        },\n");
	}
	printf("};\n");
	return 0;
}
