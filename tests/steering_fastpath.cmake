# The steering sub-step's fast paths (core/lut.c, steering/lugre.c, the EPS tables' speed
# parts in steering/eps_control.c) against their reference formulas, bit for bit.
steerlab_add_test_program(test_steering_fastpath
	SOURCES test_steering_fastpath.c
	LIBS steerlab_steering steerlab_core
	CASES
		lut1_matches_bisection
		lut2_matches_bisection
		lut2_y_segment_reuse_is_exact
		eps_speed_parts_reuse_is_exact
		lugre_matches_formula_bitwise
)
