/*
 * omniplan's sparse LDL^T factorization of IPOPT's KKT systems, behind IPOPT's MA27 calling
 * convention (IPOPT loads it with `linear_solver ma27` and `hsllib <this file>`).
 *
 * Not HSL's MA27: only its four entry points and their argument lists are kept, so that IPOPT's
 * own MA27 interface (memory handling, inertia check, perturbation) drives it. The method is
 * different and simpler:
 *
 *   analysis   (ma27ad_): minimum-degree ordering of the symmetric pattern (exact degrees on the
 *              elimination graph; rows denser than 10 sqrt(n) ordered last) and the symbolic
 *              factorization in that order (elimination tree, L's pattern by columns and by rows;
 *              the code of both is in planner/_kkt_order.c), kept per pattern so that
 *              re-solving one NLP skips the ordering and every
 *              factorization skips the symbolic work (IKEEP names the kept one; a factorization
 *              whose slot has been refilled since builds its own).
 *   factorize  (ma27bd_): up-looking LDL^T with 1x1 pivots in that order, no pivot search; the
 *              inertia is the sign count of D (Sylvester's law). Static pivoting, as PARDISO
 *              does: a pivot below CNTL(1) (IPOPT's ma27_pivtol, 1e-8) times the largest entry of
 *              its row is raised to that size, with its own sign (an exact zero: the sign of the
 *              row's diagonal, negative for a zero diagonal, a constraint row's). Accuracy is
 *              IPOPT's to judge: it refines every solve iteratively against the unperturbed matrix,
 *              and asks for a larger ma27_pivtol, then perturbs the system, when the residual stays
 *              large. A pivot that is not finite is reported as a rank deficiency (IFLAG 3).
 *   solve      (ma27cd_): permuted forward / diagonal / backward substitution.
 *
 * All factor data lives in the arrays IPOPT passes (IKEEP keeps the ordering from the analysis
 * to each factorization, IW and A hold the factor for the solves), so the code keeps no state
 * but the cache (16 patterns: ordering and symbolic factorization, under a mutex; a slot in use by
 * a factorization is not refilled) and counters. Indices are 1-based (Fortran), as IPOPT passes them.
 *
 * The same file is a (method-less) Python extension module, `planner._kkt`, so that setuptools
 * builds it and Python finds its path (planner/kkt.py).
 */

#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <math.h>
#include <pthread.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "_kkt.h"

/* ------------------------------------------------------------------ cache: orderings, symbolic factorizations */

#define CACHE_SLOTS 16

typedef struct {
    uint64_t hash;
    fint n, nz;
    fint *irn, *icn; /* copies of the pattern, to confirm a hash match */
    fint *perm;      /* pivot order: perm[k] = 0-based original index of the k-th pivot */
    symbolic *sym;   /* its symbolic factorization, or NULL until the first analysis attaches one */
    long gen;        /* which filling of the slot this is (IKEEP's marker names slot and filling) */
    int users;       /* factorizations using sym right now: the slot is not refilled while > 0 */
} cache_slot;

static cache_slot cache[CACHE_SLOTS];
static long cache_generation = 0;
static long orderings_computed = 0, perturbed_factorizations = 0, zero_pivot_reports = 0;
static long factorizations = 0, solves = 0, symbolic_rebuilds = 0;
static double factor_seconds = 0.0, solve_seconds = 0.0, factor_flops = 0.0;

static double now_s(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}
static int cache_next = 0;
static pthread_mutex_t cache_lock = PTHREAD_MUTEX_INITIALIZER;

static uint64_t pattern_hash(fint n, fint nz, const fint *irn, const fint *icn) {
    uint64_t h = 1469598103934665603ULL;
    const uint64_t prime = 1099511628211ULL;
    h = (h ^ (uint64_t)n) * prime;
    h = (h ^ (uint64_t)nz) * prime;
    for (fint e = 0; e < nz; e++) {
        h = (h ^ (uint64_t)(uint32_t)irn[e]) * prime;
        h = (h ^ (uint64_t)(uint32_t)icn[e]) * prime;
    }
    return h;
}

/* The slot holding this pattern, or NULL (call with the lock held). */
static cache_slot *cache_find(uint64_t h, fint n, fint nz, const fint *irn, const fint *icn) {
    for (int s = 0; s < CACHE_SLOTS; s++) {
        cache_slot *c = &cache[s];
        if (c->perm && c->hash == h && c->n == n && c->nz == nz &&
            memcmp(c->irn, irn, sizeof(fint) * (size_t)nz) == 0 &&
            memcmp(c->icn, icn, sizeof(fint) * (size_t)nz) == 0)
            return c;
    }
    return NULL;
}

/* Copy a cached ordering of this pattern into perm; 1 if found. */
static int cache_get(uint64_t h, fint n, fint nz, const fint *irn, const fint *icn, fint *perm) {
    int found = 0;
    pthread_mutex_lock(&cache_lock);
    cache_slot *c = cache_find(h, n, nz, irn, icn);
    if (c) {
        memcpy(perm, c->perm, sizeof(fint) * (size_t)n);
        found = 1;
    }
    pthread_mutex_unlock(&cache_lock);
    return found;
}

/* Keep perm as this pattern's ordering (in the oldest slot). */
static void cache_put(uint64_t h, fint n, fint nz, const fint *irn, const fint *icn, const fint *perm) {
    fint *ci = malloc(sizeof(fint) * (size_t)(nz > 0 ? nz : 1));
    fint *cj = malloc(sizeof(fint) * (size_t)(nz > 0 ? nz : 1));
    fint *cp = malloc(sizeof(fint) * (size_t)(n > 0 ? n : 1));
    if (!ci || !cj || !cp) {
        free(ci); free(cj); free(cp);
        return;
    }
    memcpy(ci, irn, sizeof(fint) * (size_t)nz);
    memcpy(cj, icn, sizeof(fint) * (size_t)nz);
    memcpy(cp, perm, sizeof(fint) * (size_t)n);
    pthread_mutex_lock(&cache_lock);
    cache_slot *c = NULL;
    for (int tries = 0; tries < CACHE_SLOTS && !c; tries++) { /* the oldest slot no factorization is using */
        if (cache[cache_next].users == 0) c = &cache[cache_next];
        cache_next = (cache_next + 1) % CACHE_SLOTS;
    }
    if (c) {
        free(c->irn); free(c->icn); free(c->perm); symbolic_free(c->sym);
        cache_generation = cache_generation >= (1L << 26) ? 1 : cache_generation + 1;
        c->hash = h; c->n = n; c->nz = nz; c->irn = ci; c->icn = cj; c->perm = cp; c->sym = NULL;
        c->gen = cache_generation;
    }
    pthread_mutex_unlock(&cache_lock);
    if (!c) { free(ci); free(cj); free(cp); }
}

/* The marker IKEEP keeps for the factorizations of this pattern in the ordering perm, or 0 when no slot
 * holds both with a symbolic factorization; *nnzl and *flops: the kept symbolic factorization's. A slot
 * without one first takes *sym if there is one (*sym then becomes NULL; else it stays the caller's). */
static fint cache_attach(uint64_t h, fint n, fint nz, const fint *irn, const fint *icn, const fint *perm,
                         symbolic **sym, fint *nnzl, double *flops) {
    fint marker = 0;
    pthread_mutex_lock(&cache_lock);
    cache_slot *c = cache_find(h, n, nz, irn, icn);
    if (c && memcmp(c->perm, perm, sizeof(fint) * (size_t)n) == 0) {
        if (!c->sym && *sym) { c->sym = *sym; *sym = NULL; }
        if (c->sym) {
            marker = (fint)((c->gen << 4) | (long)(c - cache));
            *nnzl = c->sym->nnzl;
            *flops = c->sym->flops;
        }
    }
    pthread_mutex_unlock(&cache_lock);
    return marker;
}

/* The symbolic factorization IKEEP's marker (and check, the pattern hash's low bits) names, pinned for
 * the caller (release with cache_release), or NULL when its slot has been refilled since. */
static symbolic *cache_pin(fint marker, fint check, fint n, fint nz, cache_slot **slot) {
    symbolic *s = NULL;
    if (marker <= 0) return NULL;
    pthread_mutex_lock(&cache_lock);
    cache_slot *c = &cache[marker & (CACHE_SLOTS - 1)];
    if (c->perm && c->sym && c->gen == (long)(marker >> 4) && c->n == n && c->nz == nz &&
        (fint)(c->hash & 0x7fffffff) == check) {
        c->users++;
        s = c->sym;
        *slot = c;
    }
    pthread_mutex_unlock(&cache_lock);
    return s;
}

static void cache_release(cache_slot *c) {
    pthread_mutex_lock(&cache_lock);
    c->users--;
    pthread_mutex_unlock(&cache_lock);
}

/* ------------------------------------------------------------------ MA27 entry points */

/* Integer workspace layout after a factorization: [n, nnzL, perm (n), Lp (n+1), Li (nnzL)], then n ints
 * of work; real workspace: [D (n), Lx (nnzL), Y and row maxima (2n)], the matrix values at its top.
 * IKEEP (3n, kept by IPOPT from the analysis to every factorization): [perm (n), iperm (n), the marker
 * of the kept symbolic factorization and its check (cache_attach), then unused]. */
static fint liw_needed(fint n, fint nnzl) { return 2 + n + (n + 1) + nnzl + n; }
static fint la_needed(fint n, fint nz, fint nnzl) { return n + nnzl + 2 * n + nz; }

static void count(long *counter) {
    pthread_mutex_lock(&cache_lock);
    (*counter)++;
    pthread_mutex_unlock(&cache_lock);
}

/* Add one call's wall time [s] (and flops) to a counter pair. */
static void add_time(long *calls, double *seconds, double t0, double *flops_total, double flops) {
    double dt = now_s() - t0;
    pthread_mutex_lock(&cache_lock);
    (*calls)++;
    *seconds += dt;
    if (flops_total) *flops_total += flops;
    pthread_mutex_unlock(&cache_lock);
}

void ma27id_(fint *icntl, double *cntl) {
    for (int i = 0; i < 30; i++) icntl[i] = 0;
    for (int i = 0; i < 5; i++) cntl[i] = 0.0;
    cntl[0] = 1e-8; /* static pivoting's tau (IPOPT passes its ma27_pivtol here) */
}

void ma27ad_(fint *N, fint *NZ, const fint *irn, const fint *icn, fint *iw, fint *liw, fint *ikeep, fint *iw1,
             fint *nsteps, fint *iflag, fint *icntl, double *cntl, fint *info, double *ops) {
    (void)iw; (void)liw; (void)iw1; (void)iflag; (void)icntl; (void)cntl;
    fint n = *N, nz = *NZ;
    for (int i = 0; i < 20; i++) info[i] = 0;
    *ops = 0.0;
    *nsteps = n > 0 ? n : 1;
    if (n < 1) { info[0] = -1; info[1] = n; return; }
    if (nz < 0) { info[0] = -2; info[1] = nz; return; }
    uint64_t h = pattern_hash(n, nz, irn, icn);
    if (!cache_get(h, n, nz, irn, icn, ikeep)) {
        if (!min_degree(n, nz, irn, icn, ikeep)) { info[0] = -3; info[1] = n; return; }
        count(&orderings_computed);
        cache_put(h, n, nz, irn, icn, ikeep);
    }
    for (fint k = 0; k < n; k++) ikeep[n + ikeep[k]] = k;
    for (fint k = 0; k < n; k++) ikeep[2 * n + k] = 0;
    symbolic *s = NULL;
    fint nnzl = 0;
    double flops = 0.0;
    fint marker = n >= 2 ? cache_attach(h, n, nz, irn, icn, ikeep, &s, &nnzl, &flops) : 0; /* kept already? */
    if (!marker) {
        s = symbolic_build(n, nz, irn, icn, ikeep + n);
        if (!s) { info[0] = -3; info[1] = n; return; }
        nnzl = s->nnzl;
        flops = s->flops;
        if (n >= 2) marker = cache_attach(h, n, nz, irn, icn, ikeep, &s, &nnzl, &flops);
    }
    if (marker) { ikeep[2 * n] = marker; ikeep[2 * n + 1] = (fint)(h & 0x7fffffff); }
    info[4] = la_needed(n, nz, nnzl);
    info[5] = liw_needed(n, nnzl);
    *ops = flops;
    symbolic_free(s); /* NULL when the cache took it */
}

/* LDL^T of the values in a (in triplet order) with the symbolic factorization s, the pivot order
 * perm; the factor into a and iw. A pivot smaller than tau * (the largest |a_ij| of its row in the
 * unfactored matrix) is replaced by that size (static pivoting), with its own sign, or for an exact
 * zero the sign of the row's diagonal, negative for a zero diagonal (a constraint row); *perturbed
 * counts them. Returns the number of pivots that are not finite, or -3 / -4 (info[1]: the size
 * needed) if iw / a is too small. */
static fint factorize(const symbolic *s, double *a, fint la, fint *iw, fint liw, const fint *perm, double tau,
                      fint *perturbed, fint *info) {
    fint n = s->n, nz = s->nz, nnzl = s->nnzl;
    if (liw < liw_needed(n, nnzl)) { info[1] = liw_needed(n, nnzl); return -3; }
    if (la < la_needed(n, nz, nnzl)) { info[1] = la_needed(n, nz, nnzl); return -4; }
    const fint *cp = s->cp, *ci = s->ci, *src = s->src, *rp = s->rp, *rows = s->rows;
    double *raw = a + (la - nz); /* the values move to the top of A, out of the factor's way */
    memmove(raw, a, sizeof(double) * (size_t)nz);
    iw[0] = n; iw[1] = nnzl;
    memcpy(iw + 2, perm, sizeof(fint) * (size_t)n);
    fint *lp = iw + 2 + n, *li = lp + (n + 1), *next = li + nnzl;
    memcpy(lp, s->lp, sizeof(fint) * (size_t)(n + 1));
    memcpy(li, s->li, sizeof(fint) * (size_t)nnzl);
    double *d = a, *lx = a + n, *y = lx + nnzl;
    double *rowmax = y + n; /* (n doubles, part of the Y work space) the largest |a_ij| of each row, permuted */
    for (fint k = 0; k < n; k++) { rowmax[k] = 0.0; y[k] = 0.0; next[k] = 0; }
    for (fint k = 0; k < n; k++)
        for (fint p = cp[k]; p < cp[k + 1]; p++) {
            double v = fabs(raw[src[p]]);
            if (v > rowmax[k]) rowmax[k] = v; /* not fmax: a call into libm for NaN rules the values do not need */
            if (v > rowmax[ci[p]]) rowmax[ci[p]] = v;
        }
    fint zero = 0, neg = 0;
    *perturbed = 0;
    for (fint k = 0; k < n; k++) {
        for (fint p = cp[k]; p < cp[k + 1]; p++) y[ci[p]] += raw[src[p]]; /* scatter column k */
        double dk = y[k], akk = y[k];
        y[k] = 0.0;
        for (fint t = rp[k]; t < rp[k + 1]; t++) { /* row k of L, in elimination order */
            fint i = rows[t];
            double yi = y[i];
            y[i] = 0.0;
            fint p2 = lp[i] + next[i];
            for (fint p = lp[i]; p < p2; p++) y[li[p]] -= lx[p] * yi;
            double l = yi / d[i];
            dk -= l * yi;
            lx[p2] = l;
            next[i]++;
        }
        if (!isfinite(dk)) { zero++; dk = 1.0; }
        else if (fabs(dk) < tau * rowmax[k] || dk == 0.0) {
            double small = tau * (rowmax[k] > 0.0 ? rowmax[k] : 1.0);
            (*perturbed)++;
            dk = (dk > 0.0 || (dk == 0.0 && akk > 0.0)) ? small : -small;
        }
        if (dk < 0.0) neg++;
        d[k] = dk;
    }
    info[14] = neg;
    info[8] = nnzl + n;
    info[9] = nnzl + 2 * n + 3;
    return zero;
}

void ma27bd_(fint *N, fint *NZ, const fint *irn, const fint *icn, double *a, fint *la, fint *iw, fint *liw,
             fint *ikeep, fint *nsteps, fint *maxfrt, fint *iw1, fint *icntl, double *cntl, fint *info) {
    (void)nsteps; (void)iw1; (void)icntl;
    fint n = *N, nz = *NZ;
    for (int i = 0; i < 20; i++) info[i] = 0;
    *maxfrt = n;
    double t0 = now_s();
    cache_slot *slot = NULL;
    symbolic *own = NULL;
    const symbolic *s = n >= 2 ? cache_pin(ikeep[2 * n], ikeep[2 * n + 1], n, nz, &slot) : NULL;
    if (!s) { /* not kept (or its slot refilled since the analysis): built for this factorization */
        own = symbolic_build(n, nz, irn, icn, ikeep + n);
        if (!own) { info[0] = -3; info[1] = *liw; return; }
        s = own;
        count(&symbolic_rebuilds);
    }
    fint perturbed = 0;
    fint zero = factorize(s, a, *la, iw, *liw, ikeep, cntl[0], &perturbed, info);
    double flops = s->flops;
    if (slot) cache_release(slot);
    symbolic_free(own);
    if (zero < 0) { info[0] = zero; return; }
    add_time(&factorizations, &factor_seconds, t0, &factor_flops, flops);
    if (perturbed > 0) count(&perturbed_factorizations);
    if (zero > 0) {
        count(&zero_pivot_reports);
        info[0] = 3;
        info[1] = n - zero; /* the rank IPOPT is told */
    }
}

void ma27cd_(fint *N, double *a, fint *la, fint *iw, fint *liw, double *w, fint *maxfrt, double *rhs, fint *iw1,
             fint *nsteps, fint *icntl, fint *info) {
    (void)la; (void)liw; (void)maxfrt; (void)iw1; (void)nsteps; (void)icntl; (void)info;
    fint n = *N;
    double t0 = now_s();
    const fint *perm = iw + 2, *lp = perm + n, *li = lp + (n + 1);
    const double *d = a, *lx = a + n;
    double *x = w;
    for (fint k = 0; k < n; k++) x[k] = rhs[perm[k]];
    for (fint j = 0; j < n; j++) {
        double xj = x[j];
        if (xj != 0.0)
            for (fint p = lp[j]; p < lp[j + 1]; p++) x[li[p]] -= lx[p] * xj;
    }
    for (fint j = 0; j < n; j++) x[j] /= d[j];
    for (fint j = n - 1; j >= 0; j--) {
        double s = x[j];
        for (fint p = lp[j]; p < lp[j + 1]; p++) s -= lx[p] * x[li[p]];
        x[j] = s;
    }
    for (fint k = 0; k < n; k++) rhs[perm[k]] = x[k];
    add_time(&solves, &solve_seconds, t0, NULL, 0.0);
}

/* Counts in this process: [orderings computed (the others came from the cache), factorizations with a
 * perturbed pivot, factorizations reported rank-deficient to IPOPT, factorizations, solves,
 * factorizations that found no kept symbolic factorization and built their own]. */
void omniplan_kkt_counts(long *out) {
    pthread_mutex_lock(&cache_lock);
    out[0] = orderings_computed;
    out[1] = perturbed_factorizations;
    out[2] = zero_pivot_reports;
    out[3] = factorizations;
    out[4] = solves;
    out[5] = symbolic_rebuilds;
    pthread_mutex_unlock(&cache_lock);
}

/* Totals in this process: [seconds in factorizations, seconds in solves, flops of the factorizations
 * (sum over columns of |L_k|^2)]. */
void omniplan_kkt_times(double *out) {
    pthread_mutex_lock(&cache_lock);
    out[0] = factor_seconds;
    out[1] = solve_seconds;
    out[2] = factor_flops;
    pthread_mutex_unlock(&cache_lock);
}

/* ------------------------------------------------------------------ Python module */

static struct PyModuleDef kkt_module = {
    PyModuleDef_HEAD_INIT, "_kkt",
    "omniplan's sparse LDL^T for IPOPT's KKT systems (loaded by IPOPT as its hsllib; see planner.kkt).",
    -1, NULL, NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit__kkt(void) { return PyModule_Create(&kkt_module); }
