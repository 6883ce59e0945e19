/* How the model's hot loops are compiled, private to core/model (contact.c, integrate.c).
 *
 * RH_CLONES: the hot loops are built for x86-64, AVX2 and AVX-512F (without FMA: no
 * contraction, so the same operations round the same way), and the loader picks by the
 * processor.
 * RH_SIMD(clauses): OpenMP's simd on a loop, which lets the compiler vectorise it and split
 * its sums and maxima into vector lanes (the lane count is fixed when the program is
 * built, so results stay bitwise reproducible); nothing without OpenMP.  OpenMP runs no
 * thread here: the threads are team.c's. */
#ifndef RH_SIMD_H
#define RH_SIMD_H

#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) &&                             \
    !defined(RHEOD_NO_CLONES) && !defined(__SANITIZE_THREAD__) /* TSan runs no ifunc resolver */
#define RH_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))
#else
#define RH_CLONES
#endif

#ifdef _OPENMP
#define RH_STR(x)        #x
#define RH_SIMD(clauses) _Pragma(RH_STR(omp simd clauses))
#else
#define RH_SIMD(clauses)
#endif

#endif
