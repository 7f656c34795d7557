/* main.c: runs flc_sldo on measurements read as CSV from stdin.

   Each line: the 2 measurements, comma separated (and optionally the
   1 fed signals after them); a line that does not parse (a header) is
   skipped.  Writes u, one line per sample ("-a": every output).  The
   state starts from flc_sldo_init at the plant start given as arguments
   (2 numbers), or else at the first line's first 2 values.
   Exits with the error code of the controller, its message on stderr. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "flc_sldo.h"

static int parse(char *line, double *v, int most)
{
    int n = 0;
    char *p = line, *end;
    while (n < most) {
        v[n] = strtod(p, &end);
        if (end == p) break;
        ++n;
        while (*end == ' ' || *end == '\t') ++end;
        if (*end != ',') break;
        p = end + 1;
    }
    return n;
}

int main(int argc, char **argv)
{
    flc_sldo_state s;
    flc_sldo_params p;
    flc_sldo_real meas[2], fed[1], out[12], x0[2];
    double v[4];
    char line[8192];
    int all = 0, started = 0, given = 0, i, n, code;
    for (i = 1; i < argc; ++i) {
        if (strcmp(argv[i], "-a") == 0) all = 1;
        else if (given < 2) x0[given++] = (flc_sldo_real)atof(argv[i]);
    }
    flc_sldo_default_params(&p);
    if (given == 2) { flc_sldo_init(&s, &p, x0); started = 1; }
    while (fgets(line, sizeof line, stdin)) {
        n = parse(line, v, 3);
        if (n != 2 && n != 3) continue;
        for (i = 0; i < 2; ++i) meas[i] = (flc_sldo_real)v[i];
        if (!started) {
            for (i = 0; i < 2; ++i) x0[i] = (flc_sldo_real)v[i];
            flc_sldo_init(&s, &p, x0);
            started = 1;
        }
        if (n == 2) code = flc_sldo_step(&s, &p, meas, out);
        else {
            for (i = 0; i < 1; ++i) fed[i] = (flc_sldo_real)v[2 + i];
            code = flc_sldo_output(&s, &p, meas, out);
            if (!code) code = flc_sldo_update(&s, &p, meas, fed);
        }
        if (code) {
            fprintf(stderr, "flc_sldo: %s\n", flc_sldo_error_message(code));
            return code;
        }
        for (i = 0; i < (all ? 12 : 1); ++i)
            printf(i ? ",%.17g" : "%.17g", (double)out[i]);
        printf("\n");
    }
    return 0;
}
