// Machine limits for docs/roofline.md: a STREAM-like copy / triad bandwidth at working-set
// sizes from L1 to beyond the caches, the peak SIMD issue rate of 16-bit integer adds,
// 16-bit integer minimums and f32 FMAs at 256 and 512 bits, and gathers. Minimum time of REPS repetitions
// (the machine is shared). Build and run:
//   gcc -O3 -march=native -o /tmp/limits docs/roofline/limits.c && /tmp/limits
#include <immintrin.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

// Thread CPU time: on this shared 2-core machine (other builds running) wall time would
// count the time the thread waits for a core; CPU time does not.
static double cpu(void) {
    struct timespec t;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

#define REPS 25

// Bandwidth (GB/s, bytes read + written) of copy b = a and triad a = b + s*c over n floats.
static void bandwidth(size_t bytes_per_array) {
    size_t n = bytes_per_array / sizeof(float);
    float *a = aligned_alloc(64, n * sizeof(float));
    float *b = aligned_alloc(64, n * sizeof(float));
    float *c = aligned_alloc(64, n * sizeof(float));
    for (size_t i = 0; i < n; i++) { a[i] = 1.0f; b[i] = 2.0f; c[i] = 3.0f; }
    // enough passes that one timing is >= ~20 ms
    size_t passes = (size_t)(4e7 / (double)bytes_per_array) + 1;
    double best_copy = 1e30, best_triad = 1e30;
    for (int r = 0; r < REPS; r++) {
        double t0 = cpu();
        for (size_t p = 0; p < passes; p++) {
            memcpy(b, a, n * sizeof(float));
            __asm__ volatile("" ::: "memory");
        }
        double t1 = cpu();
        for (size_t p = 0; p < passes; p++) {
            const float s = 0.5f;
            for (size_t i = 0; i < n; i++) a[i] = b[i] + s * c[i];
            __asm__ volatile("" ::: "memory");
        }
        double t2 = cpu();
        if (t1 - t0 < best_copy) best_copy = t1 - t0;
        if (t2 - t1 < best_triad) best_triad = t2 - t1;
    }
    double copy = 2.0 * n * sizeof(float) * passes / best_copy / 1e9;
    double triad = 3.0 * n * sizeof(float) * passes / best_triad / 1e9;
    printf("bandwidth %9zu KiB/array  copy %6.1f GB/s  triad %6.1f GB/s  (check %g)\n",
           bytes_per_array / 1024, copy, triad, (double)a[n / 2]);
    free(a); free(b); free(c);
}

#define ITERS 2000000L

// Peak rate of independent vector ops: 12 accumulators, each op depends only on its own, so
// the rate is the issue limit (ports), not the latency. The empty asm keeps the compiler from
// folding the chain; 12 ops per iteration hide the loop's own two instructions.
#define STEP(OP, a) a = OP(a, one);
#define PEAK(NAME, TYPE, ZERO, SET1, OP, LANES)                                              \
    static void NAME(void) {                                                                 \
        double best = 1e30;                                                                  \
        TYPE one = SET1;                                                                     \
        for (int r = 0; r < 40; r++) {                                                       \
            TYPE a0 = ZERO, a1 = ZERO, a2 = ZERO, a3 = ZERO, a4 = ZERO, a5 = ZERO;           \
            TYPE a6 = ZERO, a7 = ZERO, a8 = ZERO, a9 = ZERO, a10 = ZERO, a11 = ZERO;         \
            double t0 = cpu();                                                               \
            for (long i = 0; i < ITERS; i++) {                                               \
                STEP(OP, a0) STEP(OP, a1) STEP(OP, a2) STEP(OP, a3) STEP(OP, a4) STEP(OP, a5) \
                STEP(OP, a6) STEP(OP, a7) STEP(OP, a8) STEP(OP, a9) STEP(OP, a10)            \
                STEP(OP, a11)                                                                \
                __asm__ volatile("" : "+v"(a0), "+v"(a1), "+v"(a2), "+v"(a3), "+v"(a4),      \
                                 "+v"(a5), "+v"(a6), "+v"(a7), "+v"(a8), "+v"(a9),           \
                                 "+v"(a10), "+v"(a11));                                      \
            }                                                                                \
            double t = cpu() - t0;                                                           \
            if (t < best) best = t;                                                          \
        }                                                                                    \
        double ops = (double)ITERS * 12;                                                     \
        printf("%-16s %6.2f G instr/s  %7.1f G lane-ops/s\n", #NAME, ops / best / 1e9,      \
               ops * LANES / best / 1e9);                                                    \
    }

static inline __m256 fma256(__m256 a, __m256 b) { return _mm256_fmadd_ps(a, b, b); }
static inline __m512 fma512(__m512 a, __m512 b) { return _mm512_fmadd_ps(a, b, b); }

PEAK(add_epi16_256, __m256i, _mm256_setzero_si256(), _mm256_set1_epi16(1), _mm256_add_epi16, 16)
PEAK(min_epu16_256, __m256i, _mm256_setzero_si256(), _mm256_set1_epi16(1), _mm256_min_epu16, 16)
PEAK(add_epi16_512, __m512i, _mm512_setzero_si512(), _mm512_set1_epi16(1), _mm512_add_epi16, 32)
PEAK(min_epu16_512, __m512i, _mm512_setzero_si512(), _mm512_set1_epi16(1), _mm512_min_epu16, 32)
PEAK(fmadd_ps_256, __m256, _mm256_setzero_ps(), _mm256_set1_ps(1e-9f), fma256, 8)
PEAK(fmadd_ps_512, __m512, _mm512_setzero_ps(), _mm512_set1_ps(1e-9f), fma512, 16)

// Core clock: a chain of dependent register-register 64-bit adds retires one per cycle
// (an add of an immediate would not do: this core folds those chains at rename).
static void clock_rate(void) {
    double best = 1e30;
    for (int r = 0; r < 40; r++) {
        uint64_t x = 0, y = 1;
        double t0 = cpu();
        for (long i = 0; i < ITERS; i++) {
            __asm__ volatile(
                "add %1, %0\n\tadd %1, %0\n\tadd %1, %0\n\tadd %1, %0\n\t"
                "add %1, %0\n\tadd %1, %0\n\tadd %1, %0\n\tadd %1, %0\n\t"
                "add %1, %0\n\tadd %1, %0\n\tadd %1, %0\n\tadd %1, %0\n\t"
                "add %1, %0\n\tadd %1, %0\n\tadd %1, %0\n\tadd %1, %0"
                : "+r"(x)
                : "r"(y));
        }
        double t = cpu() - t0;
        if (t < best) best = t;
    }
    printf("%-16s %6.2f GHz (16 dependent reg-reg adds per iteration, 1 cycle each)\n", "core_clock",
           (double)ITERS * 16 / best / 1e9);
}

// Gathers: 8 (256-bit) or 16 (512-bit) 32-bit loads from an L1-resident table per instruction,
// 4 independent chains (as the remap's taps are independent).
static void gathers(void) {
    static int32_t table[4096] __attribute__((aligned(64)));
    for (int i = 0; i < 4096; i++) table[i] = (i * 37) & 4095;
    double best8 = 1e30, best16 = 1e30;
    for (int r = 0; r < 40; r++) {
        __m256i idx = _mm256_setr_epi32(0, 65, 130, 1000, 2000, 3000, 3500, 4000);
        __m256i i0 = idx, i1 = idx, i2 = idx, i3 = idx;
        double t0 = cpu();
        for (long i = 0; i < ITERS; i++) {
            __asm__ volatile("" : "+v"(idx));
            i0 = _mm256_xor_si256(i0, _mm256_i32gather_epi32(table, idx, 4));
            i1 = _mm256_xor_si256(i1, _mm256_i32gather_epi32(table + 1, idx, 4));
            i2 = _mm256_xor_si256(i2, _mm256_i32gather_epi32(table + 2, idx, 4));
            i3 = _mm256_xor_si256(i3, _mm256_i32gather_epi32(table + 3, idx, 4));
        }
        double t = cpu() - t0;
        __asm__ volatile("" : "+v"(i0), "+v"(i1), "+v"(i2), "+v"(i3));
        if (t < best8) best8 = t;
        __m512i jdx = _mm512_setr_epi32(0, 65, 130, 1000, 2000, 3000, 3500, 4000, 7, 77, 777,
                                        1777, 2777, 3777, 4001, 4090);
        __m512i j0 = jdx, j1 = jdx, j2 = jdx, j3 = jdx;
        t0 = cpu();
        for (long i = 0; i < ITERS; i++) {
            __asm__ volatile("" : "+v"(jdx));
            j0 = _mm512_xor_si512(j0, _mm512_i32gather_epi32(jdx, table, 4));
            j1 = _mm512_xor_si512(j1, _mm512_i32gather_epi32(jdx, table + 1, 4));
            j2 = _mm512_xor_si512(j2, _mm512_i32gather_epi32(jdx, table + 2, 4));
            j3 = _mm512_xor_si512(j3, _mm512_i32gather_epi32(jdx, table + 3, 4));
        }
        t = cpu() - t0;
        __asm__ volatile("" : "+v"(j0), "+v"(j1), "+v"(j2), "+v"(j3));
        if (t < best16) best16 = t;
    }
    double n = (double)ITERS * 4;
    printf("%-16s %6.2f G instr/s  %7.2f G elements/s (independent, L1 table)\n",
           "gather_256", n / best8 / 1e9, 8 * n / best8 / 1e9);
    printf("%-16s %6.2f G instr/s  %7.2f G elements/s (independent, L1 table)\n",
           "gather_512", n / best16 / 1e9, 16 * n / best16 / 1e9);
}

int main(void) {
    clock_rate();
    gathers();
    add_epi16_256();
    min_epu16_256();
    add_epi16_512();
    min_epu16_512();
    fmadd_ps_256();
    fmadd_ps_512();
    size_t sizes[] = {16 << 10, 256 << 10, 1 << 20, 8 << 20, 64 << 20, 512 << 20};
    for (size_t i = 0; i < sizeof sizes / sizeof *sizes; i++) bandwidth(sizes[i]);
    return 0;
}
