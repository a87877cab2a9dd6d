/* Reference kernel for issue 8: the bare first-order 2D HLL + Coulomb update, one fused sweep.
 *
 * Benchmark-only code (experiments/benchmarks/run.py compiles it with the system C compiler at
 * -O3 -ffast-math and runs it in the same benchmark run as the project's kernels).
 *
 * Model: slope-aligned shallow granular flow on a plane inclined at theta along x (physics.md section 1),
 * unknowns (h, hu, hv) on an n x n grid of square cells with one zero-gradient ghost layer per side:
 *     h_t + (hu)_x + (hv)_y = 0
 *     (hu)_t + (hu^2 + k h^2 / 2)_x + (huv)_y = g sin(theta) h - friction
 *     (hv)_t + (huv)_x + (hv^2 + k h^2 / 2)_y = - friction,        k = g cos(theta)
 * HLL fluxes with Davis speeds and the dry-front speeds u -+ 2a (as core/riemann.py), forward Euler, the
 * Coulomb friction tan(delta) g cos(theta) h as the closed-form implicit projection of |hU| (it stops, never
 * reverses). One sweep per step: row j computes its x-face fluxes into a row buffer and the y-face fluxes
 * between rows j and j+1 into a second row buffer (the south faces are the previous row's north faces), then
 * updates the cells of row j into the output arrays. The time step comes from the largest wave speed of the
 * previous step (max taken from a row buffer), CFL 0.45. No locked faces, no terrain metric, no boundary
 * options, no film-velocity desingularisation beyond a dry cut-off: what a minimal code would do.
 *
 * Two kernels of the same sweep: "scalar" (if/else HLL, which gcc 12 does not vectorise: the plain
 * `gcc -O3` row) and "vector" (below: branch-free row kernels, the tuned -ffast-math fused sweep).
 *
 *     hll2d N STEPS THREADS [vector|scalar]   -> one line of JSON: cells, steps, threads, kernel, wall_s, cpu_s,
 *                                                updates_per_s, mass
 * (STEPS timed steps after one untimed step; mass after all STEPS + 1)
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <time.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#define G 9.81

static inline void hll(double hl, double ul, double vl, double hr, double ur, double vr, double k,
                       double *fm, double *fn, double *ft, double *speed) {
    if (hl <= 0.0 && hr <= 0.0) { *fm = 0.0; *fn = 0.0; *ft = 0.0; *speed = 0.0; return; }
    double al = sqrt(k * hl), ar = sqrt(k * hr);
    double sl, sr;
    if (hl <= 0.0) { sl = ur - 2.0 * ar; sr = ur + ar; }
    else if (hr <= 0.0) { sl = ul - al; sr = ul + 2.0 * al; }
    else { sl = fmin(ul - al, ur - ar); sr = fmax(ul + al, ur + ar); }
    double ql = hl * ul, qr = hr * ur;
    double fl = ql * ul + 0.5 * k * hl * hl, fr = qr * ur + 0.5 * k * hr * hr;
    *speed = fmax(fabs(sl), fabs(sr));
    if (sl >= 0.0) { *fm = ql; *fn = fl; *ft = ql * vl; return; }
    if (sr <= 0.0) { *fm = qr; *fn = fr; *ft = qr * vr; return; }
    double inv = 1.0 / (sr - sl);
    *fm = (sr * ql - sl * qr + sl * sr * (hr - hl)) * inv;
    *fn = (sr * fl - sl * fr + sl * sr * (qr - ql)) * inv;
    *ft = *fm >= 0.0 ? *fm * vl : *fm * vr;
}

static inline double vel(double h, double q) { return h > 1e-8 ? q / h : 0.0; }

/* one step over rows [ja, jb) of the interior (rows and columns 1..n) of the (n+2)^2 arrays */
static double sweep(int n, int ja, int jb, const double *h, const double *hu, const double *hv,
                    double *h2, double *hu2, double *hv2, double dt, double dx, double gs, double k, double mu,
                    double *xm, double *xn, double *xt, double *ym, double *yn, double *yt, double *rowmax) {
    const int w = n + 2;
    double *ys_m = ym, *ys_n = yn, *ys_t = yt;          /* south faces of the current row */
    double *yn_m = ym + w, *yn_n = yn + w, *yn_t = yt + w; /* north faces */
    double smax = 0.0;
    double r = dt / dx;
    /* south faces of the first row */
    for (int i = 1; i <= n; i++) {
        int a = (ja - 1) * w + i, b = ja * w + i;
        double sp;
        hll(h[a], vel(h[a], hv[a]), vel(h[a], hu[a]), h[b], vel(h[b], hv[b]), vel(h[b], hu[b]), k,
            &ys_m[i], &ys_n[i], &ys_t[i], &sp);
        rowmax[i] = sp;
    }
    for (int i = 1; i <= n; i++) smax = fmax(smax, rowmax[i]);
    for (int j = ja; j < jb; j++) {
        const int row = j * w;
        for (int i = 0; i <= n; i++) {  /* x-face between i and i+1 */
            int a = row + i, b = a + 1;
            double sp;
            hll(h[a], vel(h[a], hu[a]), vel(h[a], hv[a]), h[b], vel(h[b], hu[b]), vel(h[b], hv[b]), k,
                &xm[i], &xn[i], &xt[i], &sp);
            rowmax[i] = sp;
        }
        for (int i = 0; i <= n; i++) smax = fmax(smax, rowmax[i]);
        for (int i = 1; i <= n; i++) {  /* y-face between j and j+1 */
            int a = row + i, b = a + w;
            double sp;
            hll(h[a], vel(h[a], hv[a]), vel(h[a], hu[a]), h[b], vel(h[b], hv[b]), vel(h[b], hu[b]), k,
                &yn_m[i], &yn_n[i], &yn_t[i], &sp);
            rowmax[i] = sp;
        }
        for (int i = 1; i <= n; i++) smax = fmax(smax, rowmax[i]);
        for (int i = 1; i <= n; i++) {
            int c = row + i;
            double hn = h[c] - r * (xm[i] - xm[i - 1]) - r * (yn_m[i] - ys_m[i]);
            if (hn < 0.0) hn = 0.0;
            double qx = hu[c] - r * (xn[i] - xn[i - 1]) - r * (yn_t[i] - ys_t[i]) + dt * gs * h[c];
            double qy = hv[c] - r * (xt[i] - xt[i - 1]) - r * (yn_n[i] - ys_n[i]);
            double q = sqrt(qx * qx + qy * qy);
            double s = q - dt * mu * hn;
            double ratio = (q > 0.0 && s > 0.0) ? s / q : 0.0;
            if (hn <= 1e-8) ratio = 0.0;
            h2[c] = hn;
            hu2[c] = qx * ratio;
            hv2[c] = qy * ratio;
        }
        double *t;
        t = ys_m; ys_m = yn_m; yn_m = t;
        t = ys_n; ys_n = yn_n; yn_n = t;
        t = ys_t; ys_t = yn_t; yn_t = t;
    }
    return smax;
}

/* The vectorised kernel ("vector", the default): the same model and the same sweep, written so that gcc
 * vectorises every row loop (-fopt-info-vec: each loop "vectorized using 64 byte vectors" with AVX-512).
 * Row kernels take restrict-qualified row pointers (with the scalar sweep's nine arrays gcc gives up on the runtime
 * alias checks), the HLL flux is branch-free (the wet/dry speeds by selects; F = (s+ F_l - s- F_r +
 * s- s+ (U_r - U_l)) / (s+ - s-) with s- = min(s_l, 0), s+ = max(s_r, 0), which is the upwind flux when both
 * speeds have one sign and 0 between two dry cells), and the velocities q / max(h, 1e-8) behind a select.
 * The same arithmetic up to rounding: the mass after a run agrees with the scalar kernel's to 12 digits. */
static inline double velf(double h, double q) { return h > 1e-8 ? q / fmax(h, 1e-8) : 0.0; }

/* HLL faces between cells a[i] and b[i] (normal momentum qn, transverse qt) for i in [lo, hi) */
static void faces_row(int lo, int hi, const double *restrict ha, const double *restrict qna,
                      const double *restrict qta, const double *restrict hb, const double *restrict qnb,
                      const double *restrict qtb, double k, double *restrict fm, double *restrict fn,
                      double *restrict ft, double *restrict sp) {
    for (int i = lo; i < hi; i++) {
        double hl = ha[i], hr = hb[i];
        double ul = velf(hl, qna[i]), vl = velf(hl, qta[i]), ur = velf(hr, qnb[i]), vr = velf(hr, qtb[i]);
        double al = sqrt(k * hl), ar = sqrt(k * hr);
        int wl = hl > 0.0, wr = hr > 0.0;
        double sl = wl ? (wr ? fmin(ul - al, ur - ar) : ul - al) : ur - 2.0 * ar;
        double sr = wr ? (wl ? fmax(ul + al, ur + ar) : ur + ar) : ul + 2.0 * al;
        double ql = hl * ul, qr = hr * ur;
        double fl = ql * ul + 0.5 * k * hl * hl, fr = qr * ur + 0.5 * k * hr * hr;
        sp[i] = fmax(fabs(sl), fabs(sr));
        double sm = fmin(sl, 0.0), sx = fmax(sr, 0.0);
        double inv = 1.0 / fmax(sx - sm, 1e-300);
        double m = (sx * ql - sm * qr + sm * sx * (hr - hl)) * inv;
        fm[i] = m;
        fn[i] = (sx * fl - sm * fr + sm * sx * (qr - ql)) * inv;
        ft[i] = m >= 0.0 ? m * vl : m * vr;
    }
}

static double rowmax_of(int lo, int hi, const double *restrict sp) {
    double m = 0.0;
    for (int i = lo; i < hi; i++) m = fmax(m, sp[i]);
    return m;
}

static void update_row(int n, const double *restrict h, const double *restrict hu, const double *restrict hv,
                       double *restrict h2, double *restrict hu2, double *restrict hv2,
                       const double *restrict xm, const double *restrict xn, const double *restrict xt,
                       const double *restrict sm_, const double *restrict sn, const double *restrict st,
                       const double *restrict nm, const double *restrict nn, const double *restrict nt,
                       double r, double dt, double gs, double mu) {
    for (int i = 1; i <= n; i++) {
        double hn = fmax(h[i] - r * (xm[i] - xm[i - 1]) - r * (nm[i] - sm_[i]), 0.0);
        double qx = hu[i] - r * (xn[i] - xn[i - 1]) - r * (nt[i] - st[i]) + dt * gs * h[i];
        double qy = hv[i] - r * (xt[i] - xt[i - 1]) - r * (nn[i] - sn[i]);
        double q = sqrt(qx * qx + qy * qy);
        double s = q - dt * mu * hn;
        double ratio = (q > 0.0 && s > 0.0 && hn > 1e-8) ? s / fmax(q, 1e-300) : 0.0;
        h2[i] = hn;
        hu2[i] = qx * ratio;
        hv2[i] = qy * ratio;
    }
}

static double sweep_vec(int n, int ja, int jb, const double *h, const double *hu, const double *hv,
                        double *h2, double *hu2, double *hv2, double dt, double dx, double gs, double k, double mu,
                        double *xm, double *xn, double *xt, double *ym, double *yn, double *yt, double *rowmax) {
    const int w = n + 2;
    double *ys_m = ym, *ys_n = yn, *ys_t = yt, *yn_m = ym + w, *yn_n = yn + w, *yn_t = yt + w;
    double r = dt / dx, smax = 0.0;
    {
        const int a = (ja - 1) * w, b = ja * w;
        faces_row(1, n + 1, h + a, hv + a, hu + a, h + b, hv + b, hu + b, k, ys_m, ys_n, ys_t, rowmax);
        smax = fmax(smax, rowmax_of(1, n + 1, rowmax));
    }
    for (int j = ja; j < jb; j++) {
        const int row = j * w;
        faces_row(0, n + 1, h + row, hu + row, hv + row, h + row + 1, hu + row + 1, hv + row + 1, k, xm, xn, xt,
                  rowmax);
        smax = fmax(smax, rowmax_of(0, n + 1, rowmax));
        faces_row(1, n + 1, h + row, hv + row, hu + row, h + row + w, hv + row + w, hu + row + w, k, yn_m, yn_n,
                  yn_t, rowmax);
        smax = fmax(smax, rowmax_of(1, n + 1, rowmax));
        update_row(n, h + row, hu + row, hv + row, h2 + row, hu2 + row, hv2 + row, xm, xn, xt, ys_m, ys_n, ys_t,
                   yn_m, yn_n, yn_t, r, dt, gs, mu);
        double *t;
        t = ys_m; ys_m = yn_m; yn_m = t;
        t = ys_n; ys_n = yn_n; yn_n = t;
        t = ys_t; ys_t = yn_t; yn_t = t;
    }
    return smax;
}

static void ghosts(int n, double *a) {
    const int w = n + 2;
    for (int j = 1; j <= n; j++) { a[j * w] = a[j * w + 1]; a[j * w + n + 1] = a[j * w + n]; }
    memcpy(a, a + w, sizeof(double) * w);
    memcpy(a + (n + 1) * w, a + n * w, sizeof(double) * w);
}

/* a zeroed plane as numpy allocates a large one (the project's planes are numpy arrays): untouched zero pages with
 * transparent huge pages advised, so that the first write to a plane faults once per 2 MB, not once per 4 kB (on
 * this VM a 4 kB fault costs about 2 ms per MB: at 1000 x 1000 the output planes' first touch took as long as the
 * 10 timed steps of the two-thread run) */
static double *plane(size_t cells) {
    size_t bytes = cells * sizeof(double);
    void *p = mmap(NULL, bytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (p == MAP_FAILED) { perror("hll2d: mmap"); exit(1); }
#ifdef MADV_HUGEPAGE
    madvise(p, bytes, MADV_HUGEPAGE);
#endif
    return p;
}

static double now(clockid_t id) { struct timespec t; clock_gettime(id, &t); return t.tv_sec + 1e-9 * t.tv_nsec; }

int main(int argc, char **argv) {
    int n = argc > 1 ? atoi(argv[1]) : 1000;
    int steps = argc > 2 ? atoi(argv[2]) : 20;
    int threads = argc > 3 ? atoi(argv[3]) : 1;
    if (argc > 4 && strcmp(argv[4], "vector") != 0 && strcmp(argv[4], "scalar") != 0) {
        fprintf(stderr, "hll2d: kernel %s: expected vector or scalar\n", argv[4]);
        return 2;
    }
    const int vector = !(argc > 4 && strcmp(argv[4], "scalar") == 0);
#ifdef _OPENMP
    omp_set_num_threads(threads);
#else
    threads = 1;
#endif
    const int w = n + 2;
    const double dx = 1.0, theta = 30.0 * M_PI / 180.0, delta = 20.0 * M_PI / 180.0;
    const double gs = G * sin(theta), k = G * cos(theta), mu = tan(delta) * G * cos(theta);
    size_t cells = (size_t)w * w;
    double *h = plane(cells), *hu = plane(cells), *hv = plane(cells);
    double *h2 = plane(cells), *hu2 = plane(cells), *hv2 = plane(cells);
    /* the project benchmark's wet case: a 1 m layer with a 0.5 m Gaussian hump in the middle */
    for (int j = 1; j <= n; j++)
        for (int i = 1; i <= n; i++) {
            double x = i - 0.5 * (n + 1), y = j - 0.5 * (n + 1), s = 0.05 * n;
            h[j * w + i] = 1.0 + 0.5 * exp(-(x * x + y * y) / (s * s));
        }
    double speed = 0.0;
    { /* initial speed */
        for (size_t c = 0; c < cells; c++) speed = fmax(speed, sqrt(k * h[c]) * 2.0);
    }
    int nt = threads;
    double *buf = calloc((size_t)nt * 10 * w, 8);
    /* one untimed step first, which writes every plane once (the first touch of fresh memory is a cost of the VM's
     * page faults, not of the kernel: it varied 2.6x between runs), then `steps` timed steps; the project's rows to
     * compare with are its "flowing" rates, timed the same way */
    double t_wall = 0.0, t_cpu = 0.0;
    for (int s = -1; s < steps; s++) {
        if (s == 0) { t_wall = now(CLOCK_MONOTONIC); t_cpu = now(CLOCK_PROCESS_CPUTIME_ID); }
        ghosts(n, h); ghosts(n, hu); ghosts(n, hv);
        double dt = 0.45 * dx / (2.0 * speed);
        double smax = 0.0;
#ifdef _OPENMP
#pragma omp parallel reduction(max : smax)
#endif
        {
            int t = 0;
#ifdef _OPENMP
            t = omp_get_thread_num();
#endif
            int ja = 1 + (int)((long)n * t / nt), jb = 1 + (int)((long)n * (t + 1) / nt);
            /* per thread: x-face row buffers (w each), the speed row buffer, and the y-face buffers (2 w each:
               south and north faces of the current row) */
            double *b = buf + (size_t)t * 10 * w;
            double *xm = b, *xn = b + w, *xt = b + 2 * w, *rowmax = b + 3 * w;
            double *ym = b + 4 * w, *yn = b + 6 * w, *yt = b + 8 * w;
            double m = (vector ? sweep_vec : sweep)(n, ja, jb, h, hu, hv, h2, hu2, hv2, dt, dx, gs, k, mu, xm, xn, xt, ym, yn, yt, rowmax);
            smax = fmax(smax, m);
        }
        speed = smax;
        double *t;
        t = h; h = h2; h2 = t;
        t = hu; hu = hu2; hu2 = t;
        t = hv; hv = hv2; hv2 = t;
    }
    t_wall = now(CLOCK_MONOTONIC) - t_wall;
    t_cpu = now(CLOCK_PROCESS_CPUTIME_ID) - t_cpu;
    double mass = 0.0;
    for (int j = 1; j <= n; j++)
        for (int i = 1; i <= n; i++) mass += h[j * w + i];
    printf("{\"cells\": %ld, \"steps\": %d, \"threads\": %d, \"kernel\": \"%s\", \"wall_s\": %.6f, \"cpu_s\": %.6f, "
           "\"updates_per_s\": %.6e, \"mass\": %.12e}\n", (long)n * n, steps, threads, vector ? "vector" : "scalar", t_wall, t_cpu,
           (double)n * n * steps / t_wall, mass);
    return 0;
}
