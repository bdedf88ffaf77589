#!/usr/bin/python3
"""Linearised x axis of the paper's pair about hover (docs/robustness.md, "The x axis").

The pair reaches x only by pitching the whole team (body-x force is
unreachable, gram rank 5), so the x loop is
    mocap x -> ESO (eq. 9, w0) -> eq. 13 -> theta_d = f_dx / (m g) (eq. 15),
    Omega_d, Omega_d' from the modelled force rate (control/position_loop.hpp)
    -> eq. 19 on pitch (e_R = 2 theta, no 1/2) -> a 20 ms motor lag -> J_yy
    -> x'' = g theta,
with the leader's attitude estimate in between: a Mahony filter (estimator_kp,
estimator_ki) whose accelerometer reference R^T (a + g z) uses the motion-
capture acceleration of an input-free third-order observer at accel_filter_w0
(H(s) = w^3 / (s + w)^3), or, with body x matched (accel_match = [1, y, z]),
no lag at all (theta_hat = theta in this linear model).

Prints the three right-most closed-loop poles for each board and option. The
ESO's input is f_d (eq. 9, "demand") or the force applied by the estimate
("applied", control.eso_applied_force = 1): m g theta_hat on x.

Usage: scripts/x_axis_model.py
"""
import numpy as np

M, G = 2.695, 9.81  # Table 1: 0.453 + 2 x 1.121 kg
J_YY = 0.0177       # rigidlift-inspect board/qdrone-pair.toml, inertia[1][1]
MOTOR = 0.02        # s, [sim] motor_time_constant

TABLE2 = dict(kp=6.9, ki=0.492, kd=10.8, w0=1.5, k_r=3.9, k_omega=1.3, est_kp=1.0, est_ki=0.02)
TUNED = dict(TABLE2, ki=0.1, k_r=10.0, k_omega=3.0, est_kp=2.0, est_ki=0.5)

X, V, TH, OM, TAU, THH, BH, Z1, Z2, Z3, Q1, Q2, Q3, I = range(14)
N = 14


def row(**terms):
    r = np.zeros(N)
    for name, value in terms.items():
        r[globals()[name]] += value
    return r


def x_axis(gains, accel_w, lag_free, eso_applied):
    g = gains
    a = np.zeros((N, N))
    kpi = g["kp"] + g["ki"]
    f = row(X=-kpi, I=-1.0, Q2=-g["kd"], Q3=-M)  # eq. 13 about hover, r_d = 0
    u = row(THH=G) if eso_applied else f / M      # the ESO's model input
    w0 = g["w0"]
    a[Q1] = row(Q2=1.0, X=3 * w0, Q1=-3 * w0)
    a[Q2] = row(Q3=1.0, X=3 * w0**2, Q1=-3 * w0**2) + u
    a[Q3] = row(X=w0**3, Q1=-w0**3)
    a[I] = row(X=g["ki"])
    # Force rate and its derivative as control/position_loop.cpp forms them.
    e_dd = f / M + row(Q3=1.0)
    f_rate = row(Q2=-kpi, X=-g["ki"]) - g["kd"] * e_dd
    f_acc = -kpi * e_dd - g["ki"] * row(Q2=1.0) - g["kd"] * f_rate / M
    th_d, om_d, om_dd = f / (M * G), f_rate / (M * G), f_acc / (M * G)
    # Plant.
    a[X, V], a[V, TH], a[TH, OM], a[OM, TAU] = 1.0, G, 1.0, 1.0 / J_YY
    # Motion-capture acceleration: input-free observer on x at accel_w.
    w = accel_w
    a[Z1] = row(Z2=1.0, X=3 * w, Z1=-3 * w)
    a[Z2] = row(Z3=1.0, X=3 * w**2, Z1=-3 * w**2)
    a[Z3] = row(X=w**3, Z1=-w**3)
    # Accelerometer tilt: theta + (a_hat - a) / g; a = g theta.
    th_acc = row(TH=1.0) if lag_free else row(Z3=1.0 / G)
    err = th_acc - row(THH=1.0)
    om_hat = row(OM=1.0, BH=-1.0)
    a[THH] = om_hat + g["est_kp"] * err
    a[BH] = -g["est_ki"] * err
    tau = -2 * g["k_r"] * (row(THH=1.0) - th_d) - g["k_omega"] * (om_hat - om_d) + J_YY * om_dd
    a[TAU] = (tau - row(TAU=1.0)) / MOTOR
    return a


def poles(a, count=3):
    ev = np.linalg.eigvals(a)
    ev = ev[np.argsort(-ev.real)]
    return ["%.3f%+.3fj" % (e.real, abs(e.imag)) for e in ev if e.imag >= 0][:count]


def main():
    print("| board | accelerometer reference | ESO input | right-most poles |")
    print("|---|---|---|---|")
    cases = [("Table 2", TABLE2, 12.0), ("tuned", TUNED, 15.0)]
    for name, gains, w in cases:
        for lag_free in (False, True):
            ref = "lag-free (accel_match 1)" if lag_free else "H(s), w = %g" % w
            for applied in (False, True):
                p = poles(x_axis(gains, w, lag_free, applied))
                print("| %s | %s | %s | %s |" % (name, ref, "applied" if applied else "f_d (eq. 9)",
                                                 ", ".join(p)))
    print()
    print("Table 2, ESO input f_d, against accel_filter_w0:")
    for w in (8.0, 12.0, 15.0, 20.0):
        print("  w = %4.1f: %s" % (w, ", ".join(poles(x_axis(TABLE2, w, False, False)))))


if __name__ == "__main__":
    main()
