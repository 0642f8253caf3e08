/* Times the FMU's C core on its own: reads rtol, separation rule and impact speeds from stdin,
 * integrates each collision of the default pair from contact to separation, and prints e_n per
 * impact and the mean seconds per collision. Used by `jkr-impact bench`. */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "jkr_model.h"

int main(void) {
    double rtol;
    int rule, n;
    if (scanf("%lf %d %d", &rtol, &rule, &n) != 3 || n <= 0) return 1;
    double *v = malloc((size_t)n * sizeof *v), *e = malloc((size_t)n * sizeof *e);
    for (int i = 0; i < n; i++)
        if (scanf("%lf", &v[i]) != 1) return 1;
    char msg[256];
    JKRModel m;
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    for (int i = 0; i < n; i++) {
        jkr_default_parameters(&m.p);
        m.p.rtol = rtol, m.p.separation = rule, m.p.v0 = v[i], m.p.gap0 = 0.0;
        m.st.F_ext = 0.0;
        double elapsed;
        if (jkr_initialize(&m, 0.0, msg, sizeof msg) != JKR_OK ||
            jkr_advance(&m, 0.0, 1.0, 1, &elapsed, msg, sizeof msg) == JKR_ERROR) {
            fprintf(stderr, "%s\n", msg);
            return 2;
        }
        e[i] = m.st.e_n;
    }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    for (int i = 0; i < n; i++) printf("%.17g\n", e[i]);
    printf("%.9g\n", ((double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec)) / n);
    free(v), free(e);
    return 0;
}
