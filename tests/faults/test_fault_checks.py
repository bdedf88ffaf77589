#!/usr/bin/python3
"""The fault suite's touch-down check (faults.py, rebound_below) on logs built
row by row: a hop after the first contact fails it, a landing that stays down
passes, and a run that never touched down in a descent is not a pass."""
import os
import sys
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import faults  # noqa: E402


def log(rows):
    """rows: (t, z, mode); the first row's z is the ground height."""
    return {"t": [r[0] for r in rows], "z": [r[1] for r in rows],
            "mode": [r[2] for r in rows], "failures": [0 for _ in rows]}


def descent(ground, hop):
    """Hover at ground + 0.6, land at 0.3 m/s, touch down, rise by `hop`, settle."""
    rows = [(0.0, ground, "disarmed"), (1.0, ground + 0.6, "flying")]
    t, z = 2.0, ground + 0.6
    while z > ground:
        rows.append((t, z, "landing"))
        t, z = t + 0.1, z - 0.03
    rows.append((t, ground, "landing"))
    rows.append((t + 0.1, ground + hop, "landing"))
    rows.append((t + 0.3, ground, "landing"))
    rows.append((t + 1.5, ground, "disarmed"))
    return log(rows)


class ReboundCheck(unittest.TestCase):
    def check(self, lg, limit=0.01):
        run = {"log": lg, "figures": {}}
        return faults.check_rebound_below(run, {"value": str(limit)}), run["figures"]

    def test_a_hop_above_the_limit_fails(self):
        (ok, note), figures = self.check(descent(0.05, 0.097))
        self.assertFalse(ok)
        self.assertAlmostEqual(figures["rebound_m"], 0.097, places=9)
        self.assertIn("9.70 cm", note)

    def test_a_landing_that_stays_down_passes(self):
        (ok, _), figures = self.check(descent(0.05, 0.0005))
        self.assertTrue(ok)
        self.assertAlmostEqual(figures["rebound_m"], 0.0005, places=9)

    def test_the_take_off_is_not_a_touch_down(self):
        # Rising from the ground while flying is no rebound: only a descent's
        # contact starts the count.
        rows = [(0.0, 0.0, "disarmed"), (0.5, 0.0, "flying"), (1.0, 0.3, "flying"),
                (2.0, 0.6, "flying")]
        (ok, note), _ = self.check(log(rows))
        self.assertFalse(ok)
        self.assertIn("never touched down", note)

    def test_a_flight_after_the_disarm_is_not_a_rebound(self):
        lg = descent(0.0, 0.0005)
        for t, z, mode in ((20.0, 0.0, "armed"), (21.0, 0.6, "flying")):
            lg["t"].append(t)
            lg["z"].append(z)
            lg["mode"].append(mode)
            lg["failures"].append(0)
        (ok, _), figures = self.check(lg)
        self.assertTrue(ok)
        self.assertAlmostEqual(figures["rebound_m"], 0.0005, places=9)

    def test_a_failsafe_descent_counts(self):
        lg = descent(0.0, 0.02)
        lg["mode"] = ["failsafe" if m == "landing" else m for m in lg["mode"]]
        (ok, _), figures = self.check(lg)
        self.assertFalse(ok)
        self.assertAlmostEqual(figures["rebound_m"], 0.02, places=9)


if __name__ == "__main__":
    unittest.main()
