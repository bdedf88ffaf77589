#!/usr/bin/python3
"""The paper's pair's pitch axis against the follower's command delay (issue 10, cause 5).

    scripts/pitch_delay_model.py

A linear model, independent of the firmware's code: eq. 19 on the pitch axis
about hover (e_R = 2 theta for a small angle, the paper's e_R has no 1/2),
J_yy theta'' = tau_leader + tau_follower, each vehicle giving half of the
team's pitch torque (eq. 27 with Table 2's equal weights splits it evenly),
each through the world's first-order rotor lag (motor_time_constant 20 ms).
The leader's half acts at once; the follower's half arrives one 1 kHz tick
plus the link delay later (sim follower_latency). Integrated at 1 kHz (the
loop's rate), it prints, for each gain set, the smallest delay at which a
small pitch error stops decaying, and the two continuous poles of
J s^2 + s k_Omega s + 2 s k_R (s: control.attitude_axis_scale on pitch).
"""
import numpy as np

J_YY = 0.01669  # kg m^2, the pair's smallest principal moment about C (pitch, tilted 2 deg by J_xy)
MOTOR_LAG = 0.02  # s, [sim] motor_time_constant
DT = 0.001  # s, the attitude loop's period

GAINS = [  # name, k_R, k_Omega, pitch scale
    ("Table 2 (qdrone-pair.toml)", 3.9, 1.3, 1.0),
    ("tuned, unscaled (k_R 10, k_Omega 3)", 10.0, 3.0, 1.0),
    ("tuned, pitch scale 0.3 (qdrone-pair-tuned.toml)", 10.0, 3.0, 0.3),
]


def growth(k_r, k_omega, scale, delay_ticks, seconds=6.0):
    """Largest |theta| over the last second divided by that of the second second."""
    theta, omega = 1e-3, 0.0
    sent = [0.0] * (delay_ticks + 2)
    lead_lagged = follow_lagged = 0.0
    history = []
    for _ in range(int(seconds / DT)):
        tau = -scale * (k_omega * omega + 2.0 * k_r * theta)
        sent.append(0.5 * tau)
        follower_half = sent[-2 - delay_ticks]  # one tick, then the link
        lead_lagged += DT / MOTOR_LAG * (0.5 * tau - lead_lagged)
        follow_lagged += DT / MOTOR_LAG * (follower_half - follow_lagged)
        omega += DT * (lead_lagged + follow_lagged) / J_YY
        theta += DT * omega
        history.append(abs(theta))
    h = np.array(history)
    return h[-1000:].max() / max(h[1000:2000].max(), 1e-300)


def main():
    for name, k_r, k_omega, scale in GAINS:
        poles = np.roots([J_YY, scale * k_omega, 2.0 * scale * k_r])
        limit = next((d for d in range(0, 200) if growth(k_r, k_omega, scale, d) > 1.0), None)
        print(f"{name}: poles {', '.join(f'{p.real:.1f}' for p in sorted(poles, key=lambda p: p.real))} 1/s; "
              f"stops decaying from {limit} ms of follower delay")


if __name__ == "__main__":
    main()
