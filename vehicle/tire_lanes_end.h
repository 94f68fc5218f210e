/* Private to the tyre files: undoes tire_lanes.h, so it can be included again
 * for another lane count. */
#undef T
#undef M
#undef TK_CMP
#undef TK_SEL
#undef TK_ANY
#undef TK_ALL
#undef TK_SPLAT
#undef TK_ABS
#undef TK_SQRT
#undef TK_COPYSIGN
#undef TK_BITS
#undef TK_FROM_BITS
#undef TK_MSEL
#undef TK_LT
#undef TK_LE
#undef TK_GT
#undef TK_GE
#undef TK_EQ
#undef TK_NE
#undef TK_FINITE
#undef TK_MIN
#undef TK_MAX
#undef TK_LANES
#undef TK_SUFFIX
#undef TK_USE_AVX
