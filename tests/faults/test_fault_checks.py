#!/usr/bin/python3
"""The fault suite's checks on runs built by hand. The touch-down check
(faults.py, rebound_below) on logs built row by row: a hop after the first
contact fails it, a landing that stays down passes, and a run that never
touched down in a descent is not a pass. The recovery checks (final_error_below,
max_tilt_below) on summaries: every axis counts, with its sign removed."""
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


class RecoveryChecks(unittest.TestCase):
    def run_with(self, final_error, tilt=0.05, crashed=False):
        return {"summary": {"final_error_m": final_error, "max_tilt_rad": tilt,
                            "crashed": crashed, "sim_time_s": 22.3}, "figures": {}}

    def test_a_crashed_or_diverged_run_never_passes(self):
        ok, note = faults.check_final_error_below(self.run_with([0.0, 0.0, 0.0], crashed=True),
                                                  {"value": "0.05"})
        self.assertFalse(ok)
        self.assertIn("crashed at 22.30 s", note)
        # rigidlift-sim writes a NaN as null in summary.json.
        for e in ([None, 0.0, 0.0], [float("nan"), 0.0, 0.0], [0.0, 0.0]):
            self.assertFalse(faults.check_final_error_below(self.run_with(e), {"value": "0.05"})[0])
        for tilt in (None, float("nan"), float("inf")):
            self.assertFalse(faults.check_max_tilt_below(self.run_with([0, 0, 0], tilt),
                                                         {"value": "0.3"})[0])

    def test_a_limit_that_is_missing_or_not_a_positive_number_is_refused_on_reading(self):
        for text in ("final_error_below", "final_error_below value=abc",
                     "max_tilt_below value=inf", "max_tilt_below value=-0.3",
                     "final_error_below value=0"):
            with self.assertRaises(faults.BadInput, msg=text) as c:
                faults.parse_check("entry.toml", text)
            self.assertIn("entry.toml", str(c.exception))
            self.assertIn("finite number > 0", str(c.exception))
        self.assertEqual(faults.parse_check("entry.toml", "max_tilt_below value=0.3"),
                         ("max_tilt_below", {"value": "0.3"}))

    def test_a_final_error_over_the_limit_on_any_axis_fails(self):
        for axis in range(3):
            e = [0.01, 0.01, 0.01]
            e[axis] = -0.06  # the sign does not matter: 6 cm off
            ok, note = faults.check_final_error_below(self.run_with(e), {"value": "0.05"})
            self.assertFalse(ok, axis)
            self.assertIn(f"{'xyz'[axis]} 6.0 cm", note)

    def test_a_final_error_within_the_limit_passes(self):
        ok, _ = faults.check_final_error_below(self.run_with([0.049, -0.02, 0.0]),
                                               {"value": "0.05"})
        self.assertTrue(ok)

    def test_the_tilt_limit_is_inclusive_and_fails_above(self):
        self.assertTrue(faults.check_max_tilt_below(self.run_with([0, 0, 0], 0.3),
                                                    {"value": "0.3"})[0])
        ok, note = faults.check_max_tilt_below(self.run_with([0, 0, 0], 0.31), {"value": "0.3"})
        self.assertFalse(ok)
        self.assertIn("0.310 rad", note)


if __name__ == "__main__":
    unittest.main()
