/*
 * omniplan's sparse LDL^T, its analysis (see planner/_kkt.c): a minimum-degree ordering of the symmetric
 * pattern and the symbolic factorization in that order (elimination tree, L's pattern by columns and by
 * rows). No state: the cache that keeps both per pattern is in planner/_kkt.c.
 */

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "_kkt.h"

void symbolic_free(symbolic *s) {
    if (!s) return;
    free(s->cp); free(s->ci); free(s->src); free(s->lp); free(s->li); free(s->rp); free(s->rows);
    free(s);
}

/* ------------------------------------------------------------------ minimum degree */

typedef struct {
    fint *v;
    fint len, cap;
} adj_list;

static int adj_push(adj_list *a, fint w) {
    if (a->len == a->cap) {
        fint cap = a->cap ? 2 * a->cap : 8;
        fint *v = realloc(a->v, sizeof(fint) * (size_t)cap);
        if (!v) return 0;
        a->v = v; a->cap = cap;
    }
    a->v[a->len++] = w;
    return 1;
}

/* Degree buckets: doubly linked lists of the live vertices of each degree. */
typedef struct {
    fint *head, *next, *prev, *deg;
    fint n;
} buckets;

static void bucket_insert(buckets *b, fint v, fint d) {
    if (d > b->n - 1) d = b->n - 1;
    b->deg[v] = d;
    b->prev[v] = -1;
    b->next[v] = b->head[d];
    if (b->head[d] >= 0) b->prev[b->head[d]] = v;
    b->head[d] = v;
}

static void bucket_remove(buckets *b, fint v) {
    fint d = b->deg[v];
    if (b->prev[v] >= 0) b->next[b->prev[v]] = b->next[v];
    else b->head[d] = b->next[v];
    if (b->next[v] >= 0) b->prev[b->next[v]] = b->prev[v];
}

/* Minimum-degree pivot order of the symmetric pattern (1-based triplets): perm[k] = vertex.
 * Returns 0 on allocation failure. */
int min_degree(fint n, fint nz, const fint *irn, const fint *icn, fint *perm) {
    int ok = 0;
    adj_list *adj = calloc((size_t)n, sizeof(adj_list));
    fint *mark = malloc(sizeof(fint) * (size_t)n);
    char *gone = calloc((size_t)n, 1);
    buckets b = {malloc(sizeof(fint) * (size_t)n), malloc(sizeof(fint) * (size_t)n),
                 malloc(sizeof(fint) * (size_t)n), malloc(sizeof(fint) * (size_t)n), n};
    if (!adj || !mark || !gone || !b.head || !b.next || !b.prev || !b.deg) goto done;
    for (fint i = 0; i < n; i++) { mark[i] = -1; b.head[i] = -1; }

    for (fint e = 0; e < nz; e++) {
        fint i = irn[e] - 1, j = icn[e] - 1;
        if (i < 0 || j < 0 || i >= n || j >= n || i == j) continue;
        if (!adj_push(&adj[i], j) || !adj_push(&adj[j], i)) goto done;
    }
    fint stamp = 0;
    for (fint i = 0; i < n; i++) { /* remove duplicate neighbours */
        fint m = 0;
        for (fint p = 0; p < adj[i].len; p++) {
            fint w = adj[i].v[p];
            if (mark[w] != i) { mark[w] = i; adj[i].v[m++] = w; }
        }
        adj[i].len = m;
    }
    for (fint i = 0; i < n; i++) mark[i] = -1;

    /* Dense vertices are ordered last, without taking part in the elimination. */
    fint dense = (fint)(10.0 * sqrt((double)n));
    if (dense < 16) dense = 16;
    fint k = 0, nlast = 0;
    fint *last = malloc(sizeof(fint) * (size_t)n);
    if (!last) goto done;
    for (fint i = 0; i < n; i++) {
        if (adj[i].len > dense) { gone[i] = 2; last[nlast++] = i; }
    }
    for (fint i = 0; i < n; i++) {
        if (gone[i]) continue;
        fint m = 0;
        for (fint p = 0; p < adj[i].len; p++)
            if (!gone[adj[i].v[p]]) adj[i].v[m++] = adj[i].v[p];
        adj[i].len = m;
        bucket_insert(&b, i, m);
    }

    fint mindeg = 0;
    while (k < n - nlast) {
        while (b.head[mindeg] < 0) mindeg++;
        fint v = b.head[mindeg];
        bucket_remove(&b, v);
        gone[v] = 1;
        perm[k++] = v;
        adj_list *av = &adj[v];
        /* Each neighbour u loses v and gains v's other neighbours (v's clique). */
        for (fint p = 0; p < av->len; p++) {
            fint u = av->v[p];
            adj_list *au = &adj[u];
            stamp++;
            fint m = 0;
            for (fint q = 0; q < au->len; q++) {
                fint w = au->v[q];
                if (w != v) { au->v[m++] = w; mark[w] = stamp; }
            }
            au->len = m;
            mark[u] = stamp;
            for (fint q = 0; q < av->len; q++) {
                fint w = av->v[q];
                if (mark[w] != stamp) { mark[w] = stamp; if (!adj_push(au, w)) { free(last); goto done; } }
            }
            bucket_remove(&b, u);
            bucket_insert(&b, u, au->len);
            if (b.deg[u] < mindeg) mindeg = b.deg[u];
        }
        free(av->v); av->v = NULL; av->len = av->cap = 0;
    }
    for (fint i = 0; i < nlast; i++) perm[k++] = last[i];
    free(last);
    ok = 1;
done:
    if (adj) for (fint i = 0; i < n; i++) free(adj[i].v);
    free(adj); free(mark); free(gone);
    free(b.head); free(b.next); free(b.prev); free(b.deg);
    return ok;
}

/* ------------------------------------------------------------------ symbolic factorization */

/* The permuted upper pattern in compressed columns: column j of P A P^T holds rows i <= j.
 * cp (n+1), ci (nz), src (nz): entry p of column j is triplet src[p]. Out-of-range entries
 * are dropped. */
static void permuted_upper(fint n, fint nz, const fint *irn, const fint *icn, const fint *iperm,
                           fint *cp, fint *ci, fint *src) {
    for (fint j = 0; j <= n; j++) cp[j] = 0;
    for (fint e = 0; e < nz; e++) {
        fint i = irn[e] - 1, j = icn[e] - 1;
        if (i < 0 || j < 0 || i >= n || j >= n) continue;
        fint a = iperm[i], c = iperm[j];
        cp[(a > c ? a : c) + 1]++;
    }
    for (fint j = 0; j < n; j++) cp[j + 1] += cp[j];
    for (fint e = 0; e < nz; e++) {
        fint i = irn[e] - 1, j = icn[e] - 1;
        if (i < 0 || j < 0 || i >= n || j >= n) continue;
        fint a = iperm[i], c = iperm[j];
        fint col = a > c ? a : c, row = a > c ? c : a;
        fint p = cp[col]++;
        ci[p] = row;
        src[p] = e;
    }
    for (fint j = n; j > 0; j--) cp[j] = cp[j - 1];
    cp[0] = 0;
}

/* Elimination tree and column counts of L (strictly lower, by columns) of the permuted matrix;
 * lp (n+1) gets the column pointers. Returns nnz(L). flag: n ints of work. */
static fint etree_counts(fint n, const fint *cp, const fint *ci, fint *parent, fint *lnz, fint *flag,
                         fint *lp) {
    for (fint k = 0; k < n; k++) {
        parent[k] = -1; flag[k] = k; lnz[k] = 0;
        for (fint p = cp[k]; p < cp[k + 1]; p++) {
            fint i = ci[p];
            for (; i < k && flag[i] != k; i = parent[i]) {
                if (parent[i] == -1) parent[i] = k;
                lnz[i]++;
                flag[i] = k;
            }
        }
    }
    lp[0] = 0;
    for (fint k = 0; k < n; k++) lp[k + 1] = lp[k] + lnz[k];
    return lp[n];
}

/* The symbolic factorization of the pattern (irn, icn) in the ordering iperm (iperm[i]: the pivot
 * position of original index i): the permuted upper pattern, L's pattern by columns and by rows (each
 * row's in the order the up-looking factorization eliminates it). NULL if memory runs out. */
symbolic *symbolic_build(fint n, fint nz, const fint *irn, const fint *icn, const fint *iperm) {
    symbolic *s = calloc(1, sizeof(symbolic));
    fint *parent = malloc(sizeof(fint) * (size_t)n), *next = malloc(sizeof(fint) * (size_t)n);
    fint *flag = malloc(sizeof(fint) * (size_t)n), *pattern = malloc(sizeof(fint) * (size_t)n);
    size_t nz1 = (size_t)(nz > 0 ? nz : 1);
    int ok = s && parent && next && flag && pattern;
    if (ok) {
        s->n = n; s->nz = nz;
        s->cp = malloc(sizeof(fint) * (size_t)(n + 1)); s->lp = malloc(sizeof(fint) * (size_t)(n + 1));
        s->rp = malloc(sizeof(fint) * (size_t)(n + 1));
        s->ci = malloc(sizeof(fint) * nz1); s->src = malloc(sizeof(fint) * nz1);
        ok = s->cp && s->lp && s->rp && s->ci && s->src;
    }
    if (ok) {
        permuted_upper(n, nz, irn, icn, iperm, s->cp, s->ci, s->src);
        s->nnzl = etree_counts(n, s->cp, s->ci, parent, next, flag, s->lp);
        s->flops = 0.0;
        for (fint k = 0; k < n; k++) s->flops += (double)next[k] * (double)next[k];
        size_t nl = (size_t)(s->nnzl > 0 ? s->nnzl : 1);
        s->li = malloc(sizeof(fint) * nl); s->rows = malloc(sizeof(fint) * nl);
        ok = s->li && s->rows;
    }
    if (ok) {
        fint q = 0;
        s->rp[0] = 0;
        for (fint k = 0; k < n; k++) { next[k] = 0; flag[k] = -1; }
        for (fint k = 0; k < n; k++) {
            fint t = n;
            flag[k] = k;
            for (fint p = s->cp[k]; p < s->cp[k + 1]; p++) { /* row k's pattern: etree paths from column k's rows */
                fint i = s->ci[p], len = 0;
                for (; flag[i] != k; i = parent[i]) { pattern[len++] = i; flag[i] = k; }
                while (len > 0) pattern[--t] = pattern[--len];
            }
            for (; t < n; t++) {
                fint i = pattern[t];
                s->rows[q++] = i;
                s->li[s->lp[i] + next[i]++] = k;
            }
            s->rp[k + 1] = q;
        }
    }
    free(parent); free(next); free(flag); free(pattern);
    if (!ok) { symbolic_free(s); return NULL; }
    return s;
}

