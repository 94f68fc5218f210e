/* The CSV reader and writer's private declarations (csv.c, csv_write.c,
 * dtoa.cc). */
#ifndef STEERLAB_CSV_INTERNAL_H
#define STEERLAB_CSV_INTERNAL_H

#ifdef __cplusplus
extern "C" {
#endif

/* A cell in SI, as the reader takes it: empty or nan -> NaN; otherwise a
 * finite number times the unit's scale sc (long double; 1 for an SI unit,
 * read with strtod). 0 on success, -1 for anything else. */
int core_csv_parse_cell(const char *s, long double sc, double *out);

#define CSV_DTOA_CAP 24 /* room for a core_dtoa_shortest result and its NUL */

/* The shortest decimal digits of a finite v that read back to v with a
 * correctly rounded strtod, by std::to_chars (dtoa.cc): v is
 * digits * 10^(*point - length), roughly; *neg is the sign bit (set for
 * -0.0). No trailing zeros (0 is "0"). Returns the length, at most 17. */
int core_dtoa_shortest(double v, char digits[CSV_DTOA_CAP], int *point, int *neg);

#ifdef __cplusplus
}
#endif

#endif
