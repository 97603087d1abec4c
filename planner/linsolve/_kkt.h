/*
 * Internals shared by the two C files of omniplan's sparse LDL^T (planner/_kkt.c, the cache and IPOPT's
 * MA27 entry points; planner/_kkt_order.c, the ordering and the symbolic factorization).
 */
#ifndef OMNIPLAN_KKT_H
#define OMNIPLAN_KKT_H

#if defined(__GNUC__)
#define KKT_INTERNAL __attribute__((visibility("hidden")))
#else
#define KKT_INTERNAL
#endif

typedef int fint; /* IPOPT's ipfint: 32-bit in CasADi's build */

/* The symbolic factorization of one pattern in one ordering (built by symbolic_build), kept with the
 * ordering so that each numeric factorization of the pattern skips it. */
typedef struct {
    fint n, nz, nnzl;
    double flops;        /* multiply-adds of a numeric factorization: sum over columns of |L_k|^2 */
    fint *cp, *ci, *src; /* the permuted upper pattern (permuted_upper): (n+1), nz, nz */
    fint *lp, *li;       /* L by columns: pointers (n+1), row indices (nnzl) in the order the factorization fills them */
    fint *rp, *rows;     /* L by rows: pointers (n+1), column indices (nnzl) in elimination (topological) order */
} symbolic;

KKT_INTERNAL void symbolic_free(symbolic *s);

/* A minimum-degree pivot order of the symmetric pattern (1-based triplets): perm[k] = the 0-based
 * original index of the k-th pivot. 0 if memory runs out. */
KKT_INTERNAL int min_degree(fint n, fint nz, const fint *irn, const fint *icn, fint *perm);

/* The symbolic factorization of the pattern in the ordering iperm; NULL if memory runs out. */
KKT_INTERNAL symbolic *symbolic_build(fint n, fint nz, const fint *irn, const fint *icn, const fint *iperm);

#endif
