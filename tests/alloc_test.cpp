// No allocation after init: malloc/calloc/realloc/aligned_alloc and operator new are
// interposed for the whole process (glibc's __libc_* do the work) and counted while the BO
// loop runs. Counting covers every library in the process, Eigen and libstdc++ included.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <cmath>
#include <new>

extern "C" {
#include <stdarg.h>
#include <setjmp.h>
#include <cmocka.h>
void *__libc_malloc(size_t);
void *__libc_calloc(size_t, size_t);
void *__libc_realloc(void *, size_t);
void *__libc_memalign(size_t, size_t);
void __libc_free(void *);
}

#include <cstdio>
#include <valgrind/valgrind.h>

#include "gaintune/gt_bo.h"

static volatile int g_counting = 0;
static volatile long g_allocs = 0;

#if !defined(__SANITIZE_ADDRESS__)  // ASan owns the allocator (make check-asan): see main()
#define GT_COUNTING 1

extern "C" void *malloc(size_t n) {
    if (g_counting) ++g_allocs;
    return __libc_malloc(n);
}
extern "C" void *calloc(size_t a, size_t b) {
    if (g_counting) ++g_allocs;
    return __libc_calloc(a, b);
}
extern "C" void *realloc(void *p, size_t n) {
    if (g_counting) ++g_allocs;
    return __libc_realloc(p, n);
}
extern "C" void *aligned_alloc(size_t al, size_t n) {
    if (g_counting) ++g_allocs;
    return __libc_memalign(al, n);
}
extern "C" int posix_memalign(void **p, size_t al, size_t n) {
    if (g_counting) ++g_allocs;
    *p = __libc_memalign(al, n);
    return *p ? 0 : 12;
}
extern "C" void free(void *p) { __libc_free(p); }
void *operator new(size_t n) {
    if (g_counting) ++g_allocs;
    void *p = __libc_malloc(n ? n : 1);
    if (!p) throw std::bad_alloc();
    return p;
}
void *operator new[](size_t n) { return operator new(n); }
void operator delete(void *p) noexcept { __libc_free(p); }
void operator delete[](void *p) noexcept { __libc_free(p); }
void operator delete(void *p, size_t) noexcept { __libc_free(p); }
void operator delete[](void *p, size_t) noexcept { __libc_free(p); }
#endif

static double cost(const double *z, int d) {
    double s = 1.0;
    for (int i = 0; i < d; ++i) s += (z[i] - 1.3) * (z[i] - 1.3) + 0.1 * std::sin(5 * z[i]);
    return s;
}

// Under valgrind (make check-valgrind) its own malloc replaces ours, so the counter is blind:
// those tests skip and tests/sys_bo_alloc.sh does the counting with valgrind instead.
static bool interposed() {
    g_allocs = 0;
    g_counting = 1;
    void *volatile p = malloc(8);
    int *volatile q = new int[2];
    g_counting = 0;
    free(p);
    delete[] q;
    return g_allocs == 2;
}

static long allocs_in_loop(gt_bo_domain dom, gt_acq_kind acq, int d, int iters) {
    gt_bo_settings s;
    gt_bo_settings_default(&s, d);
    s.domain = dom;
    s.acq = acq;
    if (dom == GT_BO_VD) s.adapt.vd_period = 2;
    if (dom == GT_BO_REMBO) {
        s.param_dim = d + 3;
        for (int i = 0; i < s.param_dim; ++i) s.rembo_half[i] = 1;
    }
    gt_status st;
    gt_bo *bo = gt_bo_create(&s, &st);
    assert_non_null(bo);
    double z[GT_MAX_DIM], th[GT_MAX_DIM], J;
    gt_bo_event ev;
    g_allocs = 0;
    g_counting = 1;  // everything below is "after init"
    for (int i = 0; i < d; ++i) z[i] = 0.5;
    st = gt_bo_observe(bo, z, cost(z, d));  // the caller's initial policy
    for (int t = 0; t < iters && st == GT_OK; ++t) {
        st = gt_bo_suggest(bo, z);
        if (st == GT_OK) st = gt_bo_to_param(bo, z, th);
        if (st == GT_OK) st = gt_bo_observe(bo, z, cost(th, d));
        while (gt_bo_next_event(bo, &ev)) {}
    }
    if (st == GT_OK) st = gt_bo_optimum(bo, z);
    if (st == GT_OK) st = gt_bo_best(bo, z, &J);
    double bad[GT_MAX_DIM] = {NAN};
    gt_status bad_st = gt_bo_observe(bo, bad, 1.0);  // the error path formats a message
    g_counting = 0;
    long n = g_allocs;
    assert_int_equal(st, GT_OK);
    assert_int_equal(bad_st, GT_E_NOT_FINITE);
    assert_int_equal(gt_bo_count(bo), iters + 1);
    gt_bo_destroy(bo);
    return n;
}

// Four rigs: a batch for the idle rigs at the start, then every completion is observed and the
// freed rig gets the next point with the other three pending.
static long allocs_in_batch_loop(int d, int iters) {
    gt_bo_settings s;
    gt_bo_settings_default(&s, d);
    gt_status st;
    gt_bo *bo = gt_bo_create(&s, &st);
    assert_non_null(bo);
    enum { Q = 4 };
    double z[Q][GT_MAX_DIM], pend[Q * GT_MAX_DIM], th[GT_MAX_DIM], batch[Q * GT_MAX_DIM];
    gt_bo_event ev;
    g_allocs = 0;
    g_counting = 1;
    for (int i = 0; i < d; ++i) z[0][i] = 0.5;
    st = gt_bo_observe(bo, z[0], cost(z[0], d));
    if (st == GT_OK) st = gt_bo_suggest_batch(bo, nullptr, 0, Q, batch);
    for (int r = 0; r < Q; ++r) std::memcpy(z[r], batch + r * d, sizeof(double) * d);
    for (int t = 0; t < iters && st == GT_OK; ++t) {
        const int r = t % Q;  // completion order: round robin
        st = gt_bo_to_param(bo, z[r], th);
        if (st == GT_OK) st = gt_bo_observe(bo, z[r], cost(th, d));
        while (gt_bo_next_event(bo, &ev)) {}
        int np = 0;
        for (int o = 1; o < Q; ++o) std::memcpy(pend + d * np++, z[(r + o) % Q], sizeof(double) * d);
        if (st == GT_OK) st = gt_bo_suggest_pending(bo, pend, np, z[r]);
    }
    double bad[GT_MAX_PENDING * GT_MAX_DIM] = {NAN};
    gt_status bad_st = gt_bo_suggest_pending(bo, bad, 1, th);  // the error path formats a message
    gt_status cap_st = gt_bo_suggest_batch(bo, bad, GT_MAX_PENDING, 1, th);
    g_counting = 0;
    long n = g_allocs;
    assert_int_equal(st, GT_OK);
    assert_int_equal(bad_st, GT_E_NOT_FINITE);
    assert_int_equal(cap_st, GT_E_CAPACITY);
    assert_int_equal(gt_bo_count(bo), iters + 1);
    gt_bo_destroy(bo);
    return n;
}

static void test_the_counter_sees_allocations(void **state) {
    (void)state;
    if (!interposed()) skip();
    g_allocs = 0;
    g_counting = 1;
    void *p = malloc(16);
    int *q = new int[4];
    g_counting = 0;
    free(p);
    delete[] q;
    assert_int_equal(g_allocs, 2);
}

static void test_fifty_dda_ucb_iterations_allocate_nothing(void **state) {
    (void)state;
    if (!interposed()) skip();
    assert_int_equal(allocs_in_loop(GT_BO_DDA, GT_ACQ_UCB, 4, 50), 0);
}

static void test_every_domain_and_acquisition_allocates_nothing(void **state) {
    (void)state;
    if (!interposed()) skip();
    assert_int_equal(allocs_in_loop(GT_BO_VD, GT_ACQ_EI, 3, 50), 0);
    assert_int_equal(allocs_in_loop(GT_BO_UBQ, GT_ACQ_PI, 2, 50), 0);
    assert_int_equal(allocs_in_loop(GT_BO_VANILLA, GT_ACQ_UCB, 12, 50), 0);
    assert_int_equal(allocs_in_loop(GT_BO_REMBO, GT_ACQ_UCB, 2, 50), 0);
}

static void test_batch_and_pending_suggestions_allocate_nothing(void **state) {
    (void)state;
    if (!interposed()) skip();
    assert_int_equal(allocs_in_batch_loop(4, 40), 0);
    assert_int_equal(allocs_in_batch_loop(12, 20), 0);
}

int main(void) {
#ifndef GT_COUNTING
    std::printf("1..0 # SKIP AddressSanitizer owns malloc; the plain build counts\n");
    return 0;
#endif
    if (RUNNING_ON_VALGRIND) {  // valgrind replaces the allocator we count with: see interposed()
        std::printf("1..0 # SKIP valgrind owns malloc; tests/sys_bo_alloc.sh counts with valgrind\n");
        return 0;
    }
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_the_counter_sees_allocations),
        cmocka_unit_test(test_fifty_dda_ucb_iterations_allocate_nothing),
        cmocka_unit_test(test_every_domain_and_acquisition_allocates_nothing),
        cmocka_unit_test(test_batch_and_pending_suggestions_allocate_nothing),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
