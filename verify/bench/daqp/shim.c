/*
 * A thin C layer over DAQP's C API for the solver benchmarks (feature `daqp`
 * of the verify crate): one workspace that persists between solves, so that
 * DAQP warm-starts from its previous working set. The workspace struct stays
 * on this side; Rust sees an opaque pointer (verify/bench/src/daqp.rs).
 *
 * The problem arrays belong to the caller, who overwrites them in place and
 * then calls daqp_bench_update with the parts that changed.
 */
#include <stdlib.h>
#include "api.h"
#include "utils.h"
#include "constants.h"

typedef struct {
    DAQPWorkspace work;
    DAQPProblem qp;
    int solved;
} DaqpBench;

/* Set up the workspace for min ½xᵀHx + fᵀx s.t. bl ≤ [x_0..x_ms; A x] ≤ bu.
 * Returns NULL when the setup fails (*flag holds DAQP's exit flag). */
DaqpBench *daqp_bench_new(int n, int m, int ms, double *H, double *f,
                          double *A, double *bu, double *bl, int *sense,
                          double primal_tol, int *flag) {
    DaqpBench *b = calloc(1, sizeof(DaqpBench));
    if (b == NULL) { *flag = -100; return NULL; }
    DAQPProblem qp = {n, m, ms, H, f, A, bu, bl, sense, NULL, 0, 0};
    b->qp = qp;
    allocate_daqp_settings(&b->work);
    b->work.settings->primal_tol = primal_tol;
    *flag = setup_daqp(&b->qp, &b->work, NULL);
    if (*flag < 0) {
        /* setup_daqp has released what it allocated */
        free(b);
        return NULL;
    }
    return b;
}

/* The caller overwrote H (h_changed), f, and the bounds: form the LDP again.
 * A new H means a new Cholesky factor R and M = A R⁻¹ (DAQP_UPDATE_Rinv); the
 * working set of the last solve is kept as the warm start. */
int daqp_bench_update(DaqpBench *b, int h_changed) {
    int mask = DAQP_UPDATE_v + DAQP_UPDATE_d;
    if (h_changed) {
        mask |= DAQP_UPDATE_Rinv;
        if (b->solved) {
            b->qp.sense = b->work.sense;
            mask |= DAQP_UPDATE_sense;
        }
    }
    return daqp_update_ldp(mask, &b->work, &b->qp);
}

/* Solve; the minimizer goes to x (n), the iteration count to *iter. */
int daqp_bench_solve(DaqpBench *b, double *x, int *iter) {
    DAQPResult res = {0};
    res.x = x;
    res.lam = NULL;
    daqp_solve(&res, &b->work);
    b->solved = 1;
    *iter = res.iter;
    return res.exitflag;
}

void daqp_bench_free(DaqpBench *b) {
    if (b == NULL) return;
    free_daqp_workspace(&b->work);
    free_daqp_ldp(&b->work);
    free(b);
}
