// Test-only reference: the closed-form equations of motion of the four plants, integrated with
// RK4, to check the ODE plants against. Same parameters as sim/src (qube.h values repeated here on
// purpose: a typo in one place is caught by the other).
#ifndef SIM_REFERENCE_H
#define SIM_REFERENCE_H

#include <cmath>
#include <cstring>
#include <functional>

#include "sim_cartpole.h"
#include "sim_quadcopter.h"

namespace ref {
constexpr double Rm = 8.4, kt = 0.042, km = 0.042, Jm = 4.0e-6, mh = 0.0106, rh = 0.0111,
                 md = 0.053, rd = 0.0248, mr = 0.095, Lr = 0.085, Dr = 0.0015, mp = 0.024,
                 Lp = 0.129, Dp = 0.0005, rp = 0.0045, g = 9.81;

using rhs = std::function<void(const double *x, double *dx)>;

inline void rk4(const rhs &f, double *x, int n, double h, int steps) {
    double k1[12], k2[12], k3[12], k4[12], t[12];
    for (int s = 0; s < steps; ++s) {
        f(x, k1);
        for (int i = 0; i < n; ++i) t[i] = x[i] + 0.5 * h * k1[i];
        f(t, k2);
        for (int i = 0; i < n; ++i) t[i] = x[i] + 0.5 * h * k2[i];
        f(t, k3);
        for (int i = 0; i < n; ++i) t[i] = x[i] + h * k3[i];
        f(t, k4);
        for (int i = 0; i < n; ++i) x[i] += h / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
    }
}

inline double motor(double v, double w) { return kt * (v - km * w) / Rm; }

inline rhs disk(double v) {
    const double Jeq = Jm + 0.5 * mh * rh * rh + 0.5 * md * rd * rd;
    return [=](const double *x, double *dx) {
        dx[0] = x[1];
        dx[1] = motor(v, x[1]) / Jeq;
    };
}

// Furuta (Lagrangian of the arm + rod pendulum, α = 0 upright, see sim/README.md):
// M11 = Jr + mp Lr² + (mp l² + Jp − Ja) sin²α + Ja,  M12 = −mp Lr l cos α,  M22 = Jp + mp l²
// M11 θ̈ + M12 α̈ + 2(mp l² + Jp − Ja) sα cα α̇ θ̇ + mp Lr l sα α̇² = τ − Dr θ̇
// M12 θ̈ + M22 α̈ − (mp l² + Jp − Ja) sα cα θ̇² − mp g l sα = −Dp α̇
inline rhs furuta(double v, bool damped = true, bool motor_on = true) {
    return [=](const double *x, double *dx) {
        const double Jr = mr * Lr * Lr / 12, Jp = mp * Lp * Lp / 12, Ja = 0.5 * mp * rp * rp;
        const double l = 0.5 * Lp, s = std::sin(x[1]), c = std::cos(x[1]);
        const double E = mp * l * l + Jp - Ja;
        const double M11 = Jr + mp * Lr * Lr + E * s * s + Ja, M12 = -mp * Lr * l * c,
                     M22 = Jp + mp * l * l;
        const double tau = motor_on ? motor(v, x[2]) : 0.0;
        const double f1 = tau - (damped ? Dr * x[2] : 0) - 2 * E * s * c * x[3] * x[2] -
                          mp * Lr * l * s * x[3] * x[3];
        const double f2 = -(damped ? Dp * x[3] : 0) + E * s * c * x[2] * x[2] + mp * g * l * s;
        const double det = M11 * M22 - M12 * M12;
        dx[0] = x[2];
        dx[1] = x[3];
        dx[2] = (M22 * f1 - M12 * f2) / det;
        dx[3] = (-M12 * f1 + M11 * f2) / det;
    };
}

// Gym/Barto cart-pole, g = 9.81 as in the plant.
inline rhs cartpole(double F) {
    return [=](const double *x, double *dx) {
        const double mc = SIM_CARTPOLE_MC, m = SIM_CARTPOLE_MP, l = SIM_CARTPOLE_L, M = mc + m;
        const double s = std::sin(x[1]), c = std::cos(x[1]);
        const double temp = (F + m * l * x[3] * x[3] * s) / M;
        const double phdd = (g * s - c * temp) / (l * (4.0 / 3.0 - m * c * c / M));
        dx[0] = x[2];
        dx[1] = x[3];
        dx[2] = temp - m * l * phdd * c / M;
        dx[3] = phdd;
    };
}

// Quadcopter: ṗ = v, v̇ = R e3 T/m − g e3, Euler rates from body rates (ZYX), I ω̇ = τ − ω × Iω.
inline rhs quadcopter(const double *domega) {
    double om2[4];
    const double wh = std::sqrt(SIM_QUAD_M * SIM_QUAD_G / (4 * SIM_QUAD_K));
    for (int i = 0; i < 4; ++i) {
        double o = wh + domega[i];
        o = o < 0 ? 0 : (o > SIM_QUAD_OMEGA_MAX ? SIM_QUAD_OMEGA_MAX : o);
        om2[i] = o * o;
    }
    const double T = SIM_QUAD_K * (om2[0] + om2[1] + om2[2] + om2[3]);
    const double tx = SIM_QUAD_L * SIM_QUAD_K * (om2[0] - om2[2]);
    const double ty = SIM_QUAD_L * SIM_QUAD_K * (om2[1] - om2[3]);
    const double tz = SIM_QUAD_B * (om2[0] - om2[1] + om2[2] - om2[3]);
    return [=](const double *x, double *dx) {
        const double f = x[6], t = x[7], p = x[8];
        const double cf = std::cos(f), sf = std::sin(f), ct = std::cos(t), st = std::sin(t),
                     cp = std::cos(p), sp = std::sin(p);
        const double wx = x[9], wy = x[10], wz = x[11];
        for (int i = 0; i < 3; ++i) dx[i] = x[3 + i];
        dx[3] = (cp * st * cf + sp * sf) * T / SIM_QUAD_M;
        dx[4] = (sp * st * cf - cp * sf) * T / SIM_QUAD_M;
        dx[5] = ct * cf * T / SIM_QUAD_M - SIM_QUAD_G;
        dx[6] = wx + (wy * sf + wz * cf) * st / ct;
        dx[7] = wy * cf - wz * sf;
        dx[8] = (wy * sf + wz * cf) / ct;
        const double Ix = SIM_QUAD_IXX, Iy = SIM_QUAD_IYY, Iz = SIM_QUAD_IZZ;
        dx[9] = (tx - (wy * Iz * wz - wz * Iy * wy)) / Ix;
        dx[10] = (ty - (wz * Ix * wx - wx * Iz * wz)) / Iy;
        dx[11] = (tz - (wx * Iy * wy - wy * Ix * wx)) / Iz;
    };
}
}  // namespace ref
#endif
