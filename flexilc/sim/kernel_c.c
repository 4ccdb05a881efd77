/* Reference C implementation of one RK4 trial of the two-link elastic-joint arm under
 * the linear feedback form of flexilc.feedback and the drive's torque clip, with the same
 * conventions as flexilc/sim/kernel.py. Used only by `flexilc bench` to measure the compiled
 * kernel against plain C on the same machine in the same run. */
#include <math.h>

static void accel(const double *p, const double *x, const double *u, double *ddq, double *ddth) {
    double m1 = p[0], m2 = p[1], L1 = p[2], L2 = p[3], g = p[4];
    double q1 = x[0], q2 = x[1], dq1 = x[2], dq2 = x[3];
    double s2 = sin(q2), c2 = cos(q2), c1 = cos(q1), c12 = cos(q1 + q2);
    double a = m2 * L2 * L2, b = m2 * L1 * L2;
    double m11 = (m1 + m2) * L1 * L1 + a + 2.0 * b * c2, m12 = a + b * c2, m22 = a;
    double h = b * s2;
    double s1 = p[7] * (x[4] - q1), sk2 = p[8] * (x[5] - q2);
    double r1 = h * (2.0 * dq1 * dq2 + dq2 * dq2) - ((m1 + m2) * g * L1 * c1 + m2 * g * L2 * c12) + s1 - p[9] * dq1;
    double r2 = -h * dq1 * dq1 - m2 * g * L2 * c12 + sk2 - p[10] * dq2;
    double det = m11 * m22 - m12 * m12;
    ddq[0] = (m22 * r1 - m12 * r2) / det;
    ddq[1] = (m11 * r2 - m12 * r1) / det;
    ddth[0] = (u[0] - s1 - p[11] * x[6]) / p[5];
    ddth[1] = (u[1] - sk2 - p[12] * x[7]) / p[6];
}

static void closed_loop(const double *p, const double *fb, const double *r, double t, const double *x,
                        const double *v, double *dx, double *u, double *ddq) {
    double qd[2], dqd[2], ddth[2], ua[2];
    if (t <= r[1]) {
        double c = cos(r[0] * t), s = sin(r[0] * t);
        for (int i = 0; i < 2; i++) { qd[i] = r[2 + i] + r[4 + i] * (1.0 - c); dqd[i] = r[4 + i] * r[0] * s; }
    } else {
        for (int i = 0; i < 2; i++) { qd[i] = r[6 + i]; dqd[i] = 0.0; }
    }
    for (int i = 0; i < 2; i++) {
        u[i] = fb[i] * (qd[i] - x[i]) + fb[2 + i] * (qd[i] - x[4 + i]) + fb[4 + i] * dqd[i]
             - fb[6 + i] * x[2 + i] - fb[8 + i] * x[6 + i] + v[i];
        double a = u[i], limit = fb[10 + i];  /* the drive applies clip(u, -u_max, u_max); inf: none */
        ua[i] = a > limit ? limit : (a < -limit ? -limit : a);
    }
    accel(p, x, ua, ddq, ddth);
    for (int i = 0; i < 2; i++) { dx[i] = x[2 + i]; dx[2 + i] = ddq[i]; dx[4 + i] = x[6 + i]; dx[6 + i] = ddth[i]; }
}

/* p: 13 plant parameters; fb: 6x2 row-major, the 5 rows of gains and the torque limits u_max; r: 8 reference parameters;
 * v: N x 2; X: N x 8; DDQ, U (commanded torque): N x 2. Returns -1, or the first non-finite sample. */
int rk4_trial(const double *p, const double *fb, const double *r, const double *x0, const double *v,
              int N, double dt, double *X, double *DDQ, double *U) {
    double x[8], xs[8], k1[8], k2[8], k3[8], k4[8], u[2], ddq[2];
    for (int m = 0; m < 8; m++) x[m] = x0[m];
    double h2 = 0.5 * dt;
    for (int j = 0; j < N; j++) {
        double t = j * dt;
        const double *vj = v + 2 * j;
        for (int m = 0; m < 8; m++) X[8 * j + m] = x[m];
        closed_loop(p, fb, r, t, x, vj, k1, u, ddq);
        DDQ[2 * j] = ddq[0]; DDQ[2 * j + 1] = ddq[1]; U[2 * j] = u[0]; U[2 * j + 1] = u[1];
        if (!isfinite(x[0]) || !isfinite(x[1])) return j;
        if (j == N - 1) break;
        for (int m = 0; m < 8; m++) xs[m] = x[m] + h2 * k1[m];
        closed_loop(p, fb, r, t + h2, xs, vj, k2, u, ddq);
        for (int m = 0; m < 8; m++) xs[m] = x[m] + h2 * k2[m];
        closed_loop(p, fb, r, t + h2, xs, vj, k3, u, ddq);
        for (int m = 0; m < 8; m++) xs[m] = x[m] + dt * k3[m];
        closed_loop(p, fb, r, t + dt, xs, vj, k4, u, ddq);
        for (int m = 0; m < 8; m++) x[m] += dt / 6.0 * (k1[m] + 2.0 * k2[m] + 2.0 * k3[m] + k4[m]);
    }
    return -1;
}
