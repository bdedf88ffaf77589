#!/usr/bin/python3
"""The paper's pair's y axis through its roll loop alone (issue 15, the gust; docs/robustness.md, cause 11).

    scripts/roll_y_model.py

A linear model, independent of the firmware's code. Once the pair's body-y
force channel (about 0.27 N) is full, y moves only by tilting (cause 6):
    m y'' = m g phi,
with phi set by eq. 19's roll loop about hover (e_R = 2 theta for a small
angle, the paper's e_R has no 1/2), its feedback scaled by s
(control.attitude_axis_scale on roll):
    J_xx phi'' = s (2 k_R (phi_d - phi) + k_Omega (phi_d' - phi')) [+ J_xx phi_d''],
and phi_d = f_y / (m g) by eq. 15, f_y = -((K_p + K_i) e + K_i int(e) + K_d e')
by eq. 13 with Table 2's y gains (no observer: on Table 2's board the ESO
predicts with the applied force, eso_applied_force = 1, so q3-hat stays near
zero on the tilt path). Omega_d (phi_d') and its rate (fed
forward by eq. 19's J Omega_d' term) are formed as the firmware forms them
(control/position_loop.cpp), from eq. 13's model acceleration e'' = f_y / m
("model"), or from the true one, e'' = g phi ("exact", docs/robustness.md's
cause 6 table).
It prints the roll/y mode's poles (1/s; unstable when the real part is
positive) for each roll scale.
"""
import numpy as np

M = 2.695  # kg, the pair and the board (Table 1)
J_XX = 0.78  # kg m^2, about C (Table 1 with the 0.56 m offsets of Section 4)
G = 9.81
KP, KI, KD = 5.56, 0.588, 7.87  # Table 2, y
KPI = KP + KI  # eq. 13's proportional gain on e (control/position_loop.cpp: kp + ki)
K_R, K_OMEGA = 3.9, 1.3  # Table 2


def system(scale, derivative, feedforward_acceleration=False):
    """State matrix for x = [int(e), e, e', phi, phi']."""
    eye = np.eye(5)
    force = np.array([-KI, -KPI, -KD, 0.0, 0.0])
    if derivative == "model":
        e2 = force / M
        e3 = (np.array([0.0, -KI, -KPI, 0.0, 0.0]) - KD * e2) / M
    else:
        e2 = np.array([0.0, 0.0, 0.0, G, 0.0])
        e3 = np.array([0.0, 0.0, 0.0, 0.0, G])
    force_rate = np.array([0.0, -KI, -KPI, 0.0, 0.0]) - KD * e2
    force_acceleration = np.array([0.0, 0.0, -KI, 0.0, 0.0]) - KPI * e2 - KD * e3
    phi_d, phi_d1, phi_d2 = (v / (M * G) for v in (force, force_rate, force_acceleration))
    a = np.zeros((5, 5))
    a[0, 1] = a[1, 2] = a[3, 4] = 1.0
    a[2, 3] = G
    a[4] = (scale / J_XX) * (2.0 * K_R * (phi_d - eye[3]) + K_OMEGA * (phi_d1 - eye[4]))
    if feedforward_acceleration:
        a[4] += phi_d2
    return a


def roll_y_mode(a):
    """The least damped oscillatory pole pair (the roll/y mode), as 'a +- bj'."""
    poles = [p for p in np.linalg.eigvals(a) if p.imag > 0.1]
    p = max(poles, key=lambda z: z.real)
    return f"{p.real:+.2f} +- {p.imag:.2f}j"


def main():
    print("| roll scale s | roll loop omega, damping | as the firmware: Omega_d and Omega_d' "
          "from the model | Omega_d from the model only | Omega_d exact only | "
          "Omega_d and Omega_d' exact |")
    print("|---|---|---|---|---|---|")
    for s in (1.0, 1.25, 1.5, 1.75, 1.8, 2.0, 2.5, 3.0):
        omega = np.sqrt(2.0 * s * K_R / J_XX)
        zeta = s * K_OMEGA / (2.0 * J_XX * omega)
        cells = []
        for derivative, ff in (("model", True), ("model", False), ("exact", False),
                               ("exact", True)):
            cells.append(roll_y_mode(system(s, derivative, ff)))
        print(f"| {s:g} | {omega:.2f} rad/s, {zeta:.2f} | " + " | ".join(cells) + " |")
    # As the firmware forms them the characteristic polynomial factors into
    # eq. 14's cubic and J m^2 s^2 + m (s k_Omega m - J K_d) s + ...: the
    # roll/y mode is stable exactly when s k_Omega / J_xx > K_d / m.
    print(f"stable as the firmware forms Omega_d from s > J_xx K_d / (m k_Omega) = "
          f"{J_XX * KD / (M * K_OMEGA):.3f}")


if __name__ == "__main__":
    main()
