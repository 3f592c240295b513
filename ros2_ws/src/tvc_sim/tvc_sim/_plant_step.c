/* Compiled inner loop of tvc_sim.plant_model: the same BDF2 step as
 * PlantModel._step / PlantModel._solve (and the same physics as
 * tvc_sim.dynamics, tvc_model.kinematics and tvc_model.hydraulics), written
 * out in C for speed.  tvc_sim/test/test_sim_fast_core.py holds the two to
 * 1e-7.  Built and loaded by tvc_sim.fast_core; see there for the layout of
 * the parameter and state arrays. */
#include <math.h>

enum {
    P_JOINT, P_C1, P_I3, P_MM, P_G,                    /* gravity 3 */
    P_RC31 = P_G + 3, P_RC32 = P_RC31 + 3, P_RC21 = P_RC32 + 3, P_RC22 = P_RC21 + 3,
    P_LMIN = P_RC22 + 3, P_LMAX = P_LMIN + 2,
    P_KSTOP = P_LMAX + 2, P_CSTOP, P_BETA, P_V0, P_AE, P_AC, P_STROKE,
    P_PS, P_PT, P_PVAP, P_K, P_RSPOOL, P_RPORT, P_UARC, P_FACTOR, P_LEAK, P_NULL, P_DPT2,
    P_FC, P_DFS, P_INVVS, P_INVVD, P_BVISC, P_ACTUATED, P_COMPRESSIBLE,
    P_SUPPLY, P_Q0, P_GPUMP, P_GRELIEF, P_PCRACK, P_RLINE, P_CSUPPLY, P_SEAL, P_SEALG, P_COUNT
};
enum { S_Q = 0, S_QD = 2, S_P = 4, S_QM = 8, S_QDM = 10, S_PM = 12, S_HM = 16, S_VALID = 17,
       S_QDD = 18, S_PS = 20, S_PSM = 21, S_PEAK = 22, S_OVER = 26, S_COUNT = 30 };

enum { OUT_COUNT = 71 };

/* sizes of the parameter (0), state (1) and output (2) arrays */
int tvc_layout(int which) { return which == 0 ? P_COUNT : which == 1 ? S_COUNT : OUT_COUNT; }

static void coefficients(double t2, double *a, double *b, double *c, double *d)
{
    /* a = sin t / t, b = (1 - cos t)/t^2 (rotation); c = b, d = (t - sin t)/t^3 (Jacobian) */
    if (t2 < 2.5e-3) {
        *a = 1.0 - t2 / 6.0 + t2 * t2 / 120.0 - t2 * t2 * t2 / 5040.0;
        *b = 0.5 - t2 / 24.0 + t2 * t2 / 720.0 - t2 * t2 * t2 / 40320.0;
        *d = 1.0 / 6.0 - t2 / 120.0 + t2 * t2 / 5040.0 - t2 * t2 * t2 / 362880.0;
    } else {
        double t = sqrt(t2);
        *a = sin(t) / t;
        *b = (1.0 - cos(t)) / t2;
        *d = (t - sin(t)) / (t2 * t);
    }
    *c = *b;
}

static void slopes(double t2, double *da, double *db)
{
    if (t2 < 2.5e-3) {
        *da = -1.0 / 24.0 + t2 / 360.0 - t2 * t2 / 13440.0;
        *db = -1.0 / 120.0 + t2 / 2520.0 - t2 * t2 / 120960.0;
    } else {
        double t = sqrt(t2), s = sin(t), c = cos(t);
        *da = (t * s - 2.0 * (1.0 - c)) / (2.0 * t2 * t2);
        *db = (t * (1.0 - c) - 3.0 * (t - s)) / (2.0 * t2 * t2 * t);
    }
}

static void skew(const double *v, double k[3][3])
{
    k[0][0] = 0.0;   k[0][1] = -v[2]; k[0][2] = v[1];
    k[1][0] = v[2];  k[1][1] = 0.0;   k[1][2] = -v[0];
    k[2][0] = -v[1]; k[2][1] = v[0];  k[2][2] = 0.0;
}

static void matmul(double a[3][3], double b[3][3], double out[3][3])
{
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            out[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
}

typedef struct {
    double m[2][2], bias[2], jl[2][2], len[2];
    double r[3][3], jw[3][2], jwdqd[3], w[3], c3[2][3], u[2][3];
} Terms;

/* tvc_sim.dynamics.RigidBodyDynamics.terms + PlatformKinematics.actuators */
static void terms(const double *P, const double *q, const double *qd, Terms *T)
{
    double r[3][3], jw[3][2], jwdqd[3];
    if (P[P_JOINT] == 0.0) {
        double ca = cos(q[0]), sa = sin(q[0]), cb = cos(q[1]), sb = sin(q[1]);
        r[0][0] = cb;   r[0][1] = sb * sa; r[0][2] = sb * ca;
        r[1][0] = 0.0;  r[1][1] = ca;      r[1][2] = -sa;
        r[2][0] = -sb;  r[2][1] = cb * sa; r[2][2] = cb * ca;
        jw[0][0] = 1.0; jw[0][1] = 0.0;
        jw[1][0] = 0.0; jw[1][1] = ca;
        jw[2][0] = 0.0; jw[2][1] = -sa;
        jwdqd[0] = 0.0;
        jwdqd[1] = -sa * qd[0] * qd[1];
        jwdqd[2] = -ca * qd[0] * qd[1];
    } else {
        double rv[3] = {q[0], q[1], 0.0}, rvd[3] = {qd[0], qd[1], 0.0};
        double k[3][3], kd[3][3], k2[3][3], kdk[3][3], kkd[3][3];
        double t2 = q[0] * q[0] + q[1] * q[1];
        double sa, sb, a, b, da, db;
        skew(rv, k);
        skew(rvd, kd);
        matmul(k, k, k2);
        matmul(kd, k, kdk);
        matmul(k, kd, kkd);
        coefficients(t2, &sa, &sb, &a, &b);
        slopes(t2, &da, &db);
        double t2d = 2.0 * (q[0] * qd[0] + q[1] * qd[1]);
        double jd[3][3];
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j) {
                double e = (i == j) ? 1.0 : 0.0;
                r[i][j] = e + sa * k[i][j] + sb * k2[i][j];
                if (j < 2) jw[i][j] = e - a * k[i][j] + b * k2[i][j];
                jd[i][j] = -(da * t2d) * k[i][j] - a * kd[i][j] + (db * t2d) * k2[i][j]
                           + b * (kdk[i][j] + kkd[i][j]);
            }
        for (int i = 0; i < 3; ++i) jwdqd[i] = jd[i][0] * qd[0] + jd[i][1] * qd[1];
    }
    double c1 = P[P_C1], i3 = P[P_I3];
    double w[3];
    for (int i = 0; i < 3; ++i) w[i] = jw[i][0] * qd[0] + jw[i][1] * qd[1];
    for (int i = 0; i < 3; ++i) {
        T->w[i] = w[i];
        T->jwdqd[i] = jwdqd[i];
        T->jw[i][0] = jw[i][0];
        T->jw[i][1] = jw[i][1];
        for (int j = 0; j < 3; ++j) T->r[i][j] = r[i][j];
    }
    double gs[3];
    for (int i = 0; i < 3; ++i) gs[i] = r[0][i] * P[P_G] + r[1][i] * P[P_G + 1] + r[2][i] * P[P_G + 2];
    double kg = (i3 - c1) * w[2];
    double mom[3] = {
        P[P_MM] * -gs[1] - c1 * jwdqd[0] - kg * w[1],
        P[P_MM] * gs[0] - c1 * jwdqd[1] + kg * w[0],
        -i3 * jwdqd[2]};
    double inert[3] = {c1, c1, i3};
    for (int a2 = 0; a2 < 2; ++a2) {
        T->bias[a2] = jw[0][a2] * mom[0] + jw[1][a2] * mom[1] + jw[2][a2] * mom[2];
        for (int b2 = 0; b2 < 2; ++b2)
            T->m[a2][b2] = inert[0] * jw[0][a2] * jw[0][b2] + inert[1] * jw[1][a2] * jw[1][b2]
                           + inert[2] * jw[2][a2] * jw[2][b2];
    }
    for (int i = 0; i < 2; ++i) {
        const double *rs = P + (i == 0 ? P_RC31 : P_RC32);
        const double *rf = P + (i == 0 ? P_RC21 : P_RC22);
        double c3[3], dd[3], u[3], us[3], cr[3];
        for (int j = 0; j < 3; ++j) c3[j] = r[j][0] * rs[0] + r[j][1] * rs[1] + r[j][2] * rs[2];
        for (int j = 0; j < 3; ++j) dd[j] = c3[j] - rf[j];
        double l = sqrt(dd[0] * dd[0] + dd[1] * dd[1] + dd[2] * dd[2]);
        for (int j = 0; j < 3; ++j) u[j] = dd[j] / l;
        for (int j = 0; j < 3; ++j) us[j] = r[0][j] * u[0] + r[1][j] * u[1] + r[2][j] * u[2];
        cr[0] = rs[1] * us[2] - rs[2] * us[1];
        cr[1] = rs[2] * us[0] - rs[0] * us[2];
        cr[2] = rs[0] * us[1] - rs[1] * us[0];
        T->len[i] = l;
        for (int j = 0; j < 3; ++j) { T->c3[i][j] = c3[j]; T->u[i][j] = u[j]; }
        for (int j = 0; j < 2; ++j) T->jl[i][j] = cr[0] * jw[0][j] + cr[1] * jw[1][j] + cr[2] * jw[2][j];
    }
}

static double segment(double h, double r)
{
    if (h <= 0.0) return 0.0;
    if (h >= 2.0 * r) return M_PI * r * r;
    double c = r - h;
    return r * r * acos(c / r) - c * sqrt(h * (2.0 * r - h));
}

static void areas(const double *P, double th, double *ao, double *ac)
{
    double arc = P[P_RSPOOL] * (th + P[P_NULL]);
    *ao = P[P_FACTOR] * segment(P[P_UARC] + arc, P[P_RPORT]) + P[P_LEAK];
    *ac = P[P_FACTOR] * segment(P[P_UARC] - arc, P[P_RPORT]) + P[P_LEAK];
}

static void chamber(double a_in, double a_out, double c, double p_hi, double p_lo, double *p, double *dpdc)
{
    double bp = p_hi - p_lo, sq = sqrt(bp);
    if (c > a_in * sq) {
        double x = (c * c - bp * a_in * a_in) / (c * a_out + a_in * sqrt(c * c + bp * (a_out * a_out - a_in * a_in)));
        double y = sqrt(bp + x * x);
        *p = p_lo - x * x;
        *dpdc = x > 0.0 ? -2.0 * x * y / (a_in * x + a_out * y) : -2.0 * sq / a_in;
        return;
    }
    if (c < -a_out * sq) {
        double d = -c;
        double y = (d * d - bp * a_out * a_out) / (d * a_in + a_out * sqrt(d * d + bp * (a_in * a_in - a_out * a_out)));
        double x = sqrt(bp + y * y);
        *p = p_hi + y * y;
        *dpdc = y > 0.0 ? -2.0 * x * y / (a_in * x + a_out * y) : -2.0 * sq / a_out;
        return;
    }
    double s = a_in * a_in + a_out * a_out;
    double disc = bp * s - c * c;
    double x = (a_in * sqrt(disc > 0.0 ? disc : 0.0) - c * a_out) / s;
    if (x < 0.0) x = 0.0;
    if (x > sq) x = sq;
    double yy = bp - x * x;
    double y = sqrt(yy > 0.0 ? yy : 0.0);
    *p = p_lo + x * x;
    double den = a_in * x + a_out * y;
    *dpdc = den > 0.0 ? -2.0 * x * y / den : 0.0;
}

/* ValveHydraulics.pressures_and_slopes: chamber() with the seals' leakage above their
 * rating (tvc_model.seal_leakage.SealLeakage.bound) */
static void chamber_seal(const double *P, double a_in, double a_out, double c, double p_hi, double p_lo,
                         double *p, double *dpdc)
{
    chamber(a_in, a_out, c, p_hi, p_lo, p, dpdc);
    double onset = P[P_SEAL], gk = P[P_SEALG] / P[P_K];
    if (*p <= onset || P[P_SEALG] <= 0.0) return;
    double lo = onset, hi = *p, x = 0.5 * (lo + hi), r = 0.0, dr = -1.0;
#define RESID(xx) do { double h_ = p_hi - (xx), l_ = (xx) - p_lo; \
        r = a_in * copysign(sqrt(fabs(h_)), h_) - a_out * copysign(sqrt(fabs(l_)), l_) - gk * ((xx) - onset) - c; \
        dr = -0.5 * a_in / sqrt(fmax(fabs(h_), 1e-300)) - 0.5 * a_out / sqrt(fmax(fabs(l_), 1e-300)) - gk; } while (0)
    for (int it = 0; it < 100; ++it) {
        RESID(x);
        if (r > 0.0) lo = x; else hi = x;
        double nx = x - r / dr;
        if (!(lo < nx && nx < hi)) nx = 0.5 * (lo + hi);
        if (fabs(nx - x) <= 1e-12 * (1.0 + fabs(x))) { x = nx; break; }
        x = nx;
    }
    RESID(x);
#undef RESID
    *p = x;
    *dpdc = 1.0 / dr;
}

static void friction(const double *P, double v, double *f, double *df)
{
    double x = v * P[P_INVVS], e = exp(-x * x);
    double mag = P[P_FC] + P[P_DFS] * e, th = tanh(v * P[P_INVVD]);
    double dmag = -2.0 * x * P[P_INVVS] * P[P_DFS] * e;
    *f = mag * th + P[P_BVISC] * v;
    *df = dmag * th + mag * (1.0 - th * th) * P[P_INVVD] + P[P_BVISC];
}

static void stop(const double *P, int i, double l, double v, double *f, double *dl, double *dv)
{
    double over = l - P[P_LMAX + i], under = P[P_LMIN + i] - l;
    *f = 0.0; *dl = 0.0; *dv = 0.0;
    if (over > 0.0) {
        double g = P[P_KSTOP] * over + P[P_CSTOP] * v;
        if (g > 0.0) { *f = -g; *dl = -P[P_KSTOP]; *dv = -P[P_CSTOP]; }
    } else if (under > 0.0) {
        double g = P[P_KSTOP] * under - P[P_CSTOP] * v;
        if (g > 0.0) { *f = g; *dl = -P[P_KSTOP]; *dv = -P[P_CSTOP]; }
    }
}

static void flow(const double *P, double a, double dp, double *q, double *s)
{
    double ss = dp * dp + P[P_DPT2];
    double rr = 1.0 / sqrt(sqrt(ss));
    double ka = P[P_K] * a;
    *q = ka * dp * rr;
    *s = ka * rr * (0.5 * dp * dp + P[P_DPT2]) / ss;
}

/* PlantModel._chamber */
static void chamber_c(const double *P, double ps, double base, double cb, double a_in, double a_out,
                      double demand, double d_demand, double guess, double *pout, double *dpdv)
{
    double pt = P[P_PT], onset = P[P_SEAL], gs = P[P_SEALG];
#define RESID(xx, rr, dd) do { double q1, s1, q2, s2; flow(P, a_in, ps - (xx), &q1, &s1); \
        flow(P, a_out, (xx) - pt, &q2, &s2); \
        double q3 = ((xx) > onset && gs > 0.0) ? gs * ((xx) - onset) : 0.0, s3 = q3 > 0.0 ? gs : 0.0; \
        rr = (xx) - base - cb * (q1 - q2 - q3 + demand); \
        dd = 1.0 + cb * (s1 + s2 + s3); } while (0)
    /* Newton from the guess inside a bracket [lo, hi] that shrinks with each
     * residual's sign (hi starts open); bisection whenever a step leaves it;
     * the vapour floor is tested only when a step heads below it */
    double vap = P[P_PVAP], lo = vap, hi = INFINITY, r, dr;
    int floor_checked = 0;
    double x = guess > vap ? guess : vap;
    for (int it = 0; it < 100; ++it) {
        RESID(x, r, dr);
        if (r > 0.0) hi = x; else lo = x;
        double nx = x - r / dr;
        if (fabs(nx - x) <= 1e-12 * (1.0 + fabs(x))) { x = nx; break; }   /* before the bracket */
        if (nx <= lo) {
            if (lo == vap && !floor_checked) {
                double rv, dv;
                RESID(vap, rv, dv);
                floor_checked = 1;
                if (rv >= 0.0) { *pout = vap; *dpdv = 0.0; return; }
            }
            nx = 0.5 * (lo + (hi < INFINITY ? hi : x));
        } else if (nx >= hi) {
            nx = 0.5 * (lo + hi);
        }
        if (fabs(nx - x) <= 1e-12 * (1.0 + fabs(x))) { x = nx; break; }
        x = nx;
    }
    RESID(x, r, dr);
#undef RESID
    *pout = x;
    *dpdv = cb * d_demand / dr;
}

/* PlantModel._solve */
static void solve(const double *P, const Terms *T, const double *qdb, const double *pb,
                  const double *qdp, double bh, const double *th, double ps, double *xout, double *pout)
{
    double x0 = qdp[0], x1 = qdp[1];
    const double m00 = T->m[0][0], m01 = T->m[0][1], m10 = T->m[1][0], m11 = T->m[1][1];
    if (P[P_ACTUATED] == 0.0) {
        double det = m00 * m11 - m01 * m10, r0 = bh * T->bias[0], r1 = bh * T->bias[1];
        xout[0] = qdb[0] + (m11 * r0 - m01 * r1) / det;
        xout[1] = qdb[1] + (m00 * r1 - m10 * r0) / det;
        for (int i = 0; i < 4; ++i) pout[i] = pb[i];
        return;
    }
    int comp = P[P_COMPRESSIBLE] != 0.0;
    double ao[2], ac[2], p[4], cb[4] = {0, 0, 0, 0};
    for (int i = 0; i < 2; ++i) areas(P, th[i], &ao[i], &ac[i]);
    for (int i = 0; i < 4; ++i) p[i] = pb[i];
    if (comp)
        for (int i = 0; i < 2; ++i) {
            double xl = T->len[i] - P[P_LMIN + i];
            if (xl < 0.0) xl = 0.0;
            if (xl > P[P_STROKE]) xl = P[P_STROKE];
            cb[2 * i] = bh * P[P_BETA] / (P[P_V0] + P[P_AE] * xl);
            cb[2 * i + 1] = bh * P[P_BETA] / (P[P_V0] + P[P_AC] * (P[P_STROKE] - xl));
        }
    const double ae = P[P_AE], acc = P[P_AC];
    for (int it = 0; it < 12; ++it) {
        double f[2], d[2];
        for (int i = 0; i < 2; ++i) {
            double ji0 = T->jl[i][0], ji1 = T->jl[i][1];
            double v = ji0 * x0 + ji1 * x1;
            double length = T->len[i] + bh * (ji0 * (x0 - qdp[0]) + ji1 * (x1 - qdp[1]));
            double ff, dff, fs, dsl, dsv;
            friction(P, v, &ff, &dff);
            stop(P, i, length, v, &fs, &dsl, &dsv);
            if (comp) {
                double pa, pbb, dpa, dpb;
                chamber_c(P, ps, pb[2 * i], cb[2 * i], ao[i], ac[i], -ae * v, -ae, p[2 * i], &pa, &dpa);
                chamber_c(P, ps, pb[2 * i + 1], cb[2 * i + 1], ac[i], ao[i], acc * v, acc, p[2 * i + 1], &pbb, &dpb);
                p[2 * i] = pa;
                p[2 * i + 1] = pbb;
                f[i] = pa * ae - pbb * acc - ff + fs;
                d[i] = ae * dpa - acc * dpb - dff + dsv + bh * dsl;
            } else {
                double kk = P[P_K], pa, pbb, dpa, dpb;
                chamber_seal(P, ao[i], ac[i], ae * v / kk, ps, P[P_PT], &pa, &dpa);
                dpa *= ae / kk;
                chamber_seal(P, ac[i], ao[i], -acc * v / kk, ps, P[P_PT], &pbb, &dpb);
                dpb *= -acc / kk;
                if (pa < P[P_PVAP]) { pa = P[P_PVAP]; dpa = 0.0; }
                if (pbb < P[P_PVAP]) { pbb = P[P_PVAP]; dpb = 0.0; }
                p[2 * i] = pa;
                p[2 * i + 1] = pbb;
                f[i] = pa * ae - pbb * acc - ff + fs;
                d[i] = ae * dpa - acc * dpb - dff + dsv + bh * dsl;
            }
        }
        const double j00 = T->jl[0][0], j01 = T->jl[0][1], j10 = T->jl[1][0], j11 = T->jl[1][1];
        double r0 = m00 * (x0 - qdb[0]) + m01 * (x1 - qdb[1]) - bh * (T->bias[0] + j00 * f[0] + j10 * f[1]);
        double r1 = m10 * (x0 - qdb[0]) + m11 * (x1 - qdb[1]) - bh * (T->bias[1] + j01 * f[0] + j11 * f[1]);
        double k00 = m00 - bh * (j00 * d[0] * j00 + j10 * d[1] * j10);
        double k01 = m01 - bh * (j00 * d[0] * j01 + j10 * d[1] * j11);
        double k10 = m10 - bh * (j01 * d[0] * j00 + j11 * d[1] * j10);
        double k11 = m11 - bh * (j01 * d[0] * j01 + j11 * d[1] * j11);
        double det = k00 * k11 - k01 * k10;
        double dx0 = -(k11 * r0 - k01 * r1) / det;
        double dx1 = -(k00 * r1 - k10 * r0) / det;
        x0 += dx0;
        x1 += dx1;
        if (fabs(dx0) + fabs(dx1) <= 1e-12 * (1.0 + fabs(x0) + fabs(x1))) break;
    }
    xout[0] = x0; xout[1] = x1;
    for (int i = 0; i < 4; ++i) pout[i] = p[i];
}

/* tvc_model.supply.SupplyUnit.inflow */
static void inflow(const double *P, double ps, double *q, double *dq)
{
    double g = P[P_GPUMP], gr = P[P_GRELIEF], pc = P[P_PCRACK], r = P[P_RLINE];
    if (r <= 0.0) {
        *q = P[P_Q0] - g * ps - (ps > pc ? gr * (ps - pc) : 0.0);
        *dq = -g - (ps > pc ? gr : 0.0);
        return;
    }
    double gl = 1.0 / r, pn = (P[P_Q0] + gl * ps) / (g + gl), dpn = gl / (g + gl);
    if (pn > pc) {
        double den = g + gr + gl;
        pn = (P[P_Q0] + gr * pc + gl * ps) / den;
        dpn = gl / den;
    }
    *q = (pn - ps) * gl;
    *dq = (dpn - 1.0) * gl;
}

/* PlantModel._supply_pressure */
static double supply_c(const double *P, double base, double cb, double guess, const double *ao,
                       const double *ac, const double *p)
{
#define RESID(xx, rr, dd) do { double qi, dqi, qd = 0.0, dqd = 0.0, q1, s1, q2, s2; \
        inflow(P, (xx), &qi, &dqi); \
        for (int i_ = 0; i_ < 2; ++i_) { flow(P, ao[i_], (xx) - p[2 * i_], &q1, &s1); \
            flow(P, ac[i_], (xx) - p[2 * i_ + 1], &q2, &s2); qd += q1 + q2; dqd += s1 + s2; } \
        rr = (xx) - base - cb * (qi - qd); dd = 1.0 + cb * (dqd - dqi); } while (0)
    double vap = P[P_PVAP], lo = vap, hi = INFINITY, r, dr;
    double x = guess > vap ? guess : vap;
    int floor_checked = 0;
    for (int it = 0; it < 100; ++it) {
        RESID(x, r, dr);
        if (r > 0.0) hi = x; else lo = x;
        double nx = x - r / dr;
        if (fabs(nx - x) <= 1e-12 * (1.0 + fabs(x))) return nx;         /* before the bracket */
        if (nx <= lo) {
            if (lo == vap && !floor_checked) {
                double rv, dv;
                RESID(vap, rv, dv);
                floor_checked = 1;
                if (rv >= 0.0) return vap;
            }
            nx = 0.5 * (lo + (hi < INFINITY ? hi : x));
        } else if (nx >= hi) {
            nx = 0.5 * (lo + hi);
        }
        if (fabs(nx - x) <= 1e-12 * (1.0 + fabs(x))) return nx;
        x = nx;
    }
#undef RESID
    return x;
}

static void flatten(const Terms *T, double *o)
{
    for (int i = 0; i < 2; ++i) for (int j = 0; j < 2; ++j) *o++ = T->m[i][j];
    for (int i = 0; i < 2; ++i) *o++ = T->bias[i];
    for (int i = 0; i < 2; ++i) for (int j = 0; j < 2; ++j) *o++ = T->jl[i][j];
    for (int i = 0; i < 2; ++i) *o++ = T->len[i];
    for (int i = 0; i < 3; ++i) for (int j = 0; j < 3; ++j) *o++ = T->r[i][j];
    for (int i = 0; i < 3; ++i) for (int j = 0; j < 2; ++j) *o++ = T->jw[i][j];
    for (int i = 0; i < 3; ++i) *o++ = T->jwdqd[i];
    for (int i = 0; i < 3; ++i) *o++ = T->w[i];
    for (int i = 0; i < 2; ++i) for (int j = 0; j < 3; ++j) *o++ = T->c3[i][j];
    for (int i = 0; i < 2; ++i) for (int j = 0; j < 3; ++j) *o++ = T->u[i][j];
}

/* tvc_sim.dynamics.RigidBodyDynamics.terms, flattened: m[4] bias[2] jl[4] len[2] r[9] jw[6]
 * jwdqd[3] w[3] c3[6] u[6] (45 doubles, row-major) */
void tvc_terms(const double *P, const double *q, const double *qd, double *out)
{
    Terms T;
    terms(P, q, qd, &T);
    flatten(&T, out);
}

/* tvc_model.rotations.quaternion_from_matrix: unit quaternion (x, y, z, w) of r, w >= 0,
 * from the largest of the trace and the diagonal (the branch scipy's Rotation.from_matrix takes) */
static void quaternion(double r[3][3], double *quat)
{
    double tr = r[0][0] + r[1][1] + r[2][2];
    double d[4] = {r[0][0], r[1][1], r[2][2], tr};
    int c = 0;
    for (int i = 1; i < 4; ++i)
        if (d[i] > d[c]) c = i;
    if (c == 3) {
        quat[0] = r[2][1] - r[1][2];
        quat[1] = r[0][2] - r[2][0];
        quat[2] = r[1][0] - r[0][1];
        quat[3] = 1.0 + tr;
    } else {
        int i = c, j = (i + 1) % 3, k = (j + 1) % 3;
        quat[i] = 1.0 - tr + 2.0 * r[i][i];
        quat[j] = r[j][i] + r[i][j];
        quat[k] = r[k][i] + r[i][k];
        quat[3] = r[k][j] - r[j][k];
    }
    double n = sqrt(quat[0] * quat[0] + quat[1] * quat[1] + quat[2] * quat[2] + quat[3] * quat[3]);
    double sgn = quat[3] < 0.0 ? -1.0 : 1.0;
    for (int i = 0; i < 4; ++i) quat[i] = sgn * (quat[i] / n);
}

/* PlantModel._outputs + the rest of PlantModel._make_state, at the state S with spool
 * angles th[2]; out (71 doubles): tvc_terms' 45, then velocities[2], forces[2],
 * friction[2], p_a[2], p_b[2], at_end_stop[2], qdd[2], omega_dot[3], base moment z
 * (joint), base moment z (total), kinetic energy, potential energy, spare, orientation
 * quaternion (x, y, z, w) */
void tvc_outputs(const double *P, const double *S, const double *th, double *out)
{
    Terms T;
    const double *q = S + S_Q, *qd = S + S_QD;
    terms(P, q, qd, &T);
    flatten(&T, out);
    quaternion(T.r, out + 67);
    double *o = out + 45;
    double vel[2], F[2], fr[2], pa[2], pbb[2];
    for (int i = 0; i < 2; ++i) {
        double v = T.jl[i][0] * qd[0] + T.jl[i][1] * qd[1];
        vel[i] = v;
        if (P[P_COMPRESSIBLE] != 0.0) {
            pa[i] = S[S_P + 2 * i];
            pbb[i] = S[S_P + 2 * i + 1];
        } else {
            double ao, ac, d1, d2, kk = P[P_K];
            areas(P, th[i], &ao, &ac);
            chamber_seal(P, ao, ac, P[P_AE] * v / kk, S[S_PS], P[P_PT], &pa[i], &d1);
            chamber_seal(P, ac, ao, -P[P_AC] * v / kk, S[S_PS], P[P_PT], &pbb[i], &d2);
            if (pa[i] < P[P_PVAP]) pa[i] = P[P_PVAP];
            if (pbb[i] < P[P_PVAP]) pbb[i] = P[P_PVAP];
        }
        F[i] = 0.0; fr[i] = 0.0;
        o[10 + i] = 0.0;
        if (P[P_ACTUATED] != 0.0) {
            double dff, fs, dl, dv;
            friction(P, v, &fr[i], &dff);
            stop(P, i, T.len[i], v, &fs, &dl, &dv);
            F[i] = pa[i] * P[P_AE] - pbb[i] * P[P_AC] - fr[i] + fs;
            o[10 + i] = (T.len[i] >= P[P_LMAX + i] || T.len[i] <= P[P_LMIN + i]) ? 1.0 : 0.0;
        }
        o[0 + i] = vel[i]; o[2 + i] = F[i]; o[4 + i] = fr[i]; o[6 + i] = pa[i]; o[8 + i] = pbb[i];
    }
    double g0 = T.bias[0] + T.jl[0][0] * F[0] + T.jl[1][0] * F[1];
    double g1 = T.bias[1] + T.jl[0][1] * F[0] + T.jl[1][1] * F[1];
    double det = T.m[0][0] * T.m[1][1] - T.m[0][1] * T.m[1][0];
    double qdd0 = (T.m[1][1] * g0 - T.m[0][1] * g1) / det;
    double qdd1 = (T.m[0][0] * g1 - T.m[1][0] * g0) / det;
    o[12] = qdd0; o[13] = qdd1;
    double c1 = P[P_C1], i3 = P[P_I3], wd[3], inert[3] = {c1, c1, i3};
    for (int i = 0; i < 3; ++i) { wd[i] = T.jw[i][0] * qdd0 + T.jw[i][1] * qdd1 + T.jwdqd[i]; o[14 + i] = wd[i]; }
    double kg = (i3 - c1) * T.w[2];
    double dh[3] = {c1 * wd[0] + kg * T.w[1], c1 * wd[1] - kg * T.w[0], i3 * wd[2]};
    double gs[3], mf[3] = {0.0, 0.0, 0.0};
    for (int i = 0; i < 3; ++i) gs[i] = T.r[0][i] * P[P_G] + T.r[1][i] * P[P_G + 1] + T.r[2][i] * P[P_G + 2];
    for (int i = 0; i < 2; ++i) {
        const double *c = T.c3[i], *u = T.u[i];
        mf[0] += F[i] * (c[1] * u[2] - c[2] * u[1]);
        mf[1] += F[i] * (c[2] * u[0] - c[0] * u[2]);
        mf[2] += F[i] * (c[0] * u[1] - c[1] * u[0]);
    }
    double mj[3];
    double tg[3] = {P[P_MM] * -gs[1], P[P_MM] * gs[0], 0.0};
    for (int i = 0; i < 3; ++i) {
        double ms = T.r[0][i] * mf[0] + T.r[1][i] * mf[1] + T.r[2][i] * mf[2];   /* S_T_F m_act */
        mj[i] = dh[i] - tg[i] - ms;
    }
    o[17] = T.r[2][0] * mj[0] + T.r[2][1] * mj[1] + T.r[2][2] * mj[2];
    o[18] = T.r[2][0] * dh[0] + T.r[2][1] * dh[1] + T.r[2][2] * dh[2];
    o[19] = 0.5 * (inert[0] * T.w[0] * T.w[0] + inert[1] * T.w[1] * T.w[1] + inert[2] * T.w[2] * T.w[2]);
    o[20] = -P[P_MM] * (P[P_G] * T.r[0][2] + P[P_G + 1] * T.r[1][2] + P[P_G + 2] * T.r[2][2]);
    o[21] = 0.0;
}

/* PlantModel._step, n times */
void tvc_advance(const double *P, double *S, int n, const double *sizes, const double *th1,
                 const double *th2)
{
    for (int i = 0; i < 4; ++i) { S[S_PEAK + i] = -INFINITY; S[S_OVER + i] = 0.0; }
    for (int k = 0; k < n; ++k) {
        double h = sizes[k], a1, a2, b;
        double qb[2], qdb[2], pb[4];
        if (S[S_VALID] == 0.0) {
            a1 = 1.0; a2 = 0.0; b = 1.0;
        } else {
            double w = h / S[S_HM];
            a1 = (1.0 + w) * (1.0 + w) / (1.0 + 2.0 * w);
            a2 = -w * w / (1.0 + 2.0 * w);
            b = (1.0 + w) / (1.0 + 2.0 * w);
        }
        for (int i = 0; i < 2; ++i) {
            qb[i] = a1 * S[S_Q + i] + a2 * S[S_QM + i];
            qdb[i] = a1 * S[S_QD + i] + a2 * S[S_QDM + i];
        }
        for (int i = 0; i < 4; ++i) pb[i] = a1 * S[S_P + i] + a2 * S[S_PM + i];
        double psb = S[S_VALID] == 0.0 ? S[S_PS] : a1 * S[S_PS] + a2 * S[S_PSM];
        double bh = b * h, qdp[2], qp[2], xnew[2], pnew[4], th[2] = {th1[k], th2[k]};
        int passes = 1;
        if (S[S_VALID] == 0.0) {
            qdp[0] = S[S_QD]; qdp[1] = S[S_QD + 1];
            passes = 2;
        } else {
            qdp[0] = S[S_QD] + h * S[S_QDD];
            qdp[1] = S[S_QD + 1] + h * S[S_QDD + 1];
        }
        for (int pass = 0; pass < passes; ++pass) {
            Terms T;
            qp[0] = qb[0] + bh * qdp[0];
            qp[1] = qb[1] + bh * qdp[1];
            terms(P, qp, qdp, &T);
            solve(P, &T, qdb, pb, qdp, bh, th, S[S_PS], xnew, pnew);
            qdp[0] = xnew[0]; qdp[1] = xnew[1];
        }
        double psnew = S[S_PS];
        if (P[P_SUPPLY] != 0.0) {
            double ao[2], ac[2];
            for (int i = 0; i < 2; ++i) areas(P, th[i], &ao[i], &ac[i]);
            psnew = supply_c(P, psb, bh / P[P_CSUPPLY], S[S_PS], ao, ac, pnew);
        }
        for (int i = 0; i < 2; ++i) {
            S[S_QM + i] = S[S_Q + i];
            S[S_QDM + i] = S[S_QD + i];
            S[S_QDD + i] = (xnew[i] - qdb[i]) / bh;
            S[S_Q + i] = qb[i] + bh * xnew[i];
            S[S_QD + i] = xnew[i];
        }
        for (int i = 0; i < 4; ++i) {
            S[S_PM + i] = S[S_P + i];
            S[S_P + i] = pnew[i];
            if (pnew[i] > S[S_PEAK + i]) S[S_PEAK + i] = pnew[i];
            if (pnew[i] > P[P_SEAL]) S[S_OVER + i] += h;
        }
        S[S_PSM] = S[S_PS];
        S[S_PS] = psnew;
        S[S_HM] = h;
        S[S_VALID] = 1.0;
    }
}

/* tvc_advance, then tvc_outputs at the new state with the last spool angles: one
 * control period of PlantModel.advance in a single call */
void tvc_advance_outputs(const double *P, double *S, int n, const double *sizes, const double *th1,
                         const double *th2, double *out)
{
    tvc_advance(P, S, n, sizes, th1, th2);
    double th[2] = {th1[n - 1], th2[n - 1]};
    tvc_outputs(P, S, th, out);
}

/* ---------------------------------------------------------------------------------------------
 * The DAQ frame of the sensor models (tvc_sim.sensors.SensorModel.read): the ideal IMUs
 * (tvc_model.kinematics.PlatformKinematics.imu_at, eq. 5.1), the MPU-6050's low-pass
 * (tvc_sim.imu_filter.FrameLowPass), the biases, the noise (standard normals drawn by the
 * caller's generator, scaled here) and the converters (tvc_model.sensor_scaling.LinearScale)
 * of the 21 channels, in the order and arithmetic of the Python reference.  Layouts in
 * tvc_sim.fast_core. */
enum { F_CHANNELS = 21, F_NOISE = 14, F_FILTERED = 12 };
enum {
    SP_HEIGHT = 0, SP_G = 2, SP_DLPF = 5, SP_PERIOD, SP_AREAD, SP_AFULL = SP_AREAD + 4,
    SP_GREAD = SP_AFULL + 8, SP_GFULL = SP_GREAD + 4, SP_LSB = SP_GFULL + 8,
    SP_OFFSET = SP_LSB + F_CHANNELS, SP_CMIN = SP_OFFSET + F_CHANNELS, SP_CMAX = SP_CMIN + F_CHANNELS,
    SP_SIMIN = SP_CMAX + F_CHANNELS, SP_SIMAX = SP_SIMIN + F_CHANNELS, SP_BIAS = SP_SIMAX + F_CHANNELS,
    SP_SIGMA = SP_BIAS + F_CHANNELS, SP_ORDER = SP_SIGMA + F_NOISE, SP_COUNT = SP_ORDER + F_NOISE
};
enum { SS_X = 0, SS_U = 2 * F_FILTERED, SS_STARTED = SS_U + F_FILTERED, SS_COUNT };

/* sizes of the sensor parameter (0) and sensor state (1) arrays */
int tvc_sensor_layout(int which) { return which == 0 ? SP_COUNT : SS_COUNT; }

/* one frame of the bank of second-order low-passes (FrameLowPass.__call__), channels [c0, c0 + 6) */
static void low_pass(const double *P, double *S, int c0, const double *rd, const double *full, double *v)
{
    for (int c = c0; c < c0 + 6; ++c) {
        double u = v[c], *x = S + SS_X + 2 * c, *up = S + SS_U + c;
        if (S[SS_STARTED] == 0.0) {          /* at rest on the first input */
            x[0] = u; x[1] = 0.0; *up = u;
            continue;
        }
        double z[4] = {x[0], x[1], *up, (u - *up) / P[SP_PERIOD]};
        v[c] = z[0] * rd[0] + z[1] * rd[1] + z[2] * rd[2] + z[3] * rd[3];
        x[0] = z[0] * full[0] + z[1] * full[1] + z[2] * full[2] + z[3] * full[3];
        x[1] = z[0] * full[4] + z[1] * full[5] + z[2] * full[6] + z[3] * full[7];
        *up = u;
    }
}

/* in: F_T_S[9] (row-major), omega[3], omega_dot[3] (S), alpha, beta, p_A[2], p_B[2], p_s, forces[2];
 * noise: F_NOISE standard normals; out: codes[21] (as doubles), then their SI values[21]. */
void tvc_sensor_frame(const double *P, double *S, const double *in, const double *noise, double *out)
{
    const double *t = in, *w = in + 9, *wd = in + 12, *g = P + SP_G;
    double v[F_CHANNELS];
    /* (w_dot~ + w~ w~) z per metre of height, and S g = F_T_S^T g (eq. 5.1) */
    double pm[3] = {wd[1] + w[2] * w[0], -wd[0] + w[2] * w[1], -(w[1] * w[1]) - w[0] * w[0]};
    double gs[3] = {t[0] * g[0] + t[3] * g[1] + t[6] * g[2], t[1] * g[0] + t[4] * g[1] + t[7] * g[2],
                    t[2] * g[0] + t[5] * g[1] + t[8] * g[2]};
    for (int i = 0; i < 2; ++i)
        for (int j = 0; j < 3; ++j) {
            v[3 * i + j] = P[SP_HEIGHT + i] * pm[j] - gs[j];
            v[6 + 3 * i + j] = w[j];
        }
    if (P[SP_DLPF] != 0.0) {
        low_pass(P, S, 0, P + SP_AREAD, P + SP_AFULL, v);
        low_pass(P, S, 6, P + SP_GREAD, P + SP_GFULL, v);
        S[SS_STARTED] = 1.0;
    }
    v[12] = in[15]; v[13] = in[16];                                   /* encoders */
    v[14] = in[17]; v[15] = in[19]; v[16] = in[18]; v[17] = in[20];   /* HA1 A, B, HA2 A, B */
    v[18] = in[21]; v[19] = in[22]; v[20] = in[23];                   /* supply, load cells */
    for (int c = 0; c < F_CHANNELS; ++c)
        v[c] += P[SP_BIAS + c];
    for (int k = 0; k < F_NOISE; ++k)
        v[(int)P[SP_ORDER + k]] += noise[k] * P[SP_SIGMA + k];
    for (int c = 0; c < F_CHANNELS; ++c) {
        double x = v[c], lo = P[SP_CMIN + c], hi = P[SP_CMAX + c];
        x = x < P[SP_SIMIN + c] ? P[SP_SIMIN + c] : x;
        x = x > P[SP_SIMAX + c] ? P[SP_SIMAX + c] : x;
        double code = rint((x - P[SP_OFFSET + c]) / P[SP_LSB + c]);
        code = !(code >= lo) ? lo : code > hi ? hi : code;            /* NaN (not allowed) saturates low */
        out[c] = code;
        out[F_CHANNELS + c] = P[SP_OFFSET + c] + P[SP_LSB + c] * code;
    }
}
