#!/usr/bin/python3
"""Every Python CSV reader of the project on a real truncated file: a log cut
mid-row as SIGKILL leaves it (no newline at the end), and one whose last line
has another field count. Each reader drops the torn line and says so on
stderr; a bad row elsewhere is still an error. (The C++ readers: the merge's
in tests/sil/test_log_merge.cpp, the live tests' helper in tests/live.)"""
import importlib.machinery
import importlib.util
import io
import json
import os
import subprocess
import sys
import tempfile
import unittest
from contextlib import redirect_stderr

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "scripts"))
import csv_log  # noqa: E402

# log.csv's first columns (LockstepSim::writeHeader) and the ones the readers use.
HEADER = ["t", "x", "y", "z", "vx", "vy", "vz", "roll", "pitch", "yaw", "xd", "yd", "zd",
          "yawd", "est_roll", "est_pitch", "est_yaw", "mode", "f_1", "tx_1", "ty_1", "tz_1", "sat_1",
          "f_2", "tx_2", "ty_2", "tz_2", "sat_2"]


def row(t):
    values = {"t": f"{t:.3f}", "z": "0.5", "zd": "0.5", "mode": "flying", "f_1": "9.5", "f_2": "9.5"}
    return ",".join(values.get(c, "0") for c in HEADER)


def write_log(path, rows=20):
    with open(path, "w") as f:
        f.write(",".join(HEADER) + "\n")
        for k in range(rows):
            f.write(row(0.01 * (k + 1)) + "\n")


def truncate_mid_row(path, keep_tail=7):
    """Cuts the file inside its last row, as a process killed mid-write leaves it."""
    size = os.path.getsize(path)
    with open(path, "rb") as f:
        data = f.read()
    last_row_start = data.rfind(b"\n", 0, size - 1) + 1
    os.truncate(path, last_row_start + keep_tail)


def short_last_line(path):
    """The last line ends with its newline but lost fields (3 of 28)."""
    with open(path, "a") as f:
        f.write("0.300,1.0,2.0\n")


class CsvLogTest(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.mkdtemp(prefix="rigidlift-torn-")
        self.log = os.path.join(self.dir, "log.csv")
        write_log(self.log)

    def read(self, path):
        err = io.StringIO()
        with redirect_stderr(err):
            header, rows = csv_log.read_rows(path, "test")
        return header, rows, err.getvalue()

    def test_whole_file_is_read_silently(self):
        header, rows, err = self.read(self.log)
        self.assertEqual(header, HEADER)
        self.assertEqual(len(rows), 20)
        self.assertEqual(err, "")

    def test_no_newline_at_the_end_drops_the_torn_row_and_says_so(self):
        truncate_mid_row(self.log)
        header, rows, err = self.read(self.log)
        self.assertEqual(len(rows), 19)
        self.assertEqual(rows[-1][0], "0.190")
        self.assertIn("no newline", err)
        self.assertIn("7 bytes are dropped", err)

    def test_wrong_field_count_on_the_last_line_drops_it_and_says_so(self):
        short_last_line(self.log)
        _, rows, err = self.read(self.log)
        self.assertEqual(len(rows), 20)
        self.assertIn("the last line has 3 fields, the header 28", err)

    def test_wrong_field_count_before_the_last_line_is_an_error(self):
        short_last_line(self.log)
        with open(self.log, "a") as f:
            f.write(row(0.31) + "\n")
        with self.assertRaisesRegex(csv_log.CsvError, "row 22 has 3 fields, the header 28"):
            csv_log.read_rows(self.log, "test")

    def test_one_torn_line_at_most(self):
        short_last_line(self.log)
        with open(self.log, "a") as f:
            f.write("0.31,0")  # and an unterminated one after it
        with self.assertRaisesRegex(csv_log.CsvError, "3 fields"):
            with redirect_stderr(io.StringIO()):
                csv_log.read_rows(self.log, "test")

    def test_a_file_cut_inside_its_header_has_no_header(self):
        with open(self.log, "w") as f:
            f.write("t,x,y")
        with self.assertRaisesRegex(csv_log.CsvError, "empty file"):
            with redirect_stderr(io.StringIO()):
                csv_log.read_rows(self.log, "test")

    def test_campaign_parallel_results_with_a_torn_row(self):
        # GNU parallel's --results CSV (scripts/campaign reads it): quoted
        # fields, a Stdout with a newline inside, the last row cut short.
        path = os.path.join(self.dir, "parallel.csv")
        with open(path, "w") as f:
            f.write("Seq,Host,Starttime,JobRuntime,Send,Receive,Exitval,Signal,Command,Stdout,Stderr\n")
            f.write('1,:,1.0,2.0,0,10,0,0,"sim a","line one\nline two",\n')
            f.write('2,:,1.0,2.0,0,10,1,0,"sim b","",\n')
            f.write('3,:,1.0,2.0,0,10,0,0,"sim')
        err = io.StringIO()
        with redirect_stderr(err):
            rows = csv_log.read_dicts(path, "campaign")
        self.assertEqual([r["Seq"] for r in rows], ["1", "2"])
        self.assertEqual(rows[0]["Stdout"], "line one\nline two")
        self.assertIn("no newline", err.getvalue())


class ToolsTest(unittest.TestCase):
    """The tools themselves on a run directory whose log.csv is torn."""

    def setUp(self):
        self.dir = tempfile.mkdtemp(prefix="rigidlift-torn-run-")
        self.log = os.path.join(self.dir, "log.csv")
        write_log(self.log, rows=800)  # t up to 8 s: sil_table's "after 5 s" rows exist
        truncate_mid_row(self.log)
        with open(os.path.join(self.dir, "summary.json"), "w") as f:
            json.dump({"scenario": "hover", "board": "qdrone-pair", "crashed": False}, f)

    def test_plot_draws_the_whole_rows(self):
        r = subprocess.run(["/usr/bin/python3", os.path.join(ROOT, "scripts", "plot"), self.dir],
                           capture_output=True, text=True)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("plot: " + self.log + ": the last line has no newline", r.stderr)
        for png in ("position.png", "attitude.png", "thrust.png"):
            self.assertTrue(os.path.getsize(os.path.join(self.dir, png)) > 0)

    def test_sil_table_reads_the_whole_rows(self):
        r = subprocess.run(["/usr/bin/python3", os.path.join(ROOT, "scripts", "sil_table.py"), self.dir],
                           capture_output=True, text=True)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("sil_table: " + self.log + ": the last line has no newline", r.stderr)
        # The final error is the last WHOLE row's: z = zd = 0.5, so 0.0 cm.
        self.assertIn("| 0.0 / 0.0 / 0.0 |", r.stdout)

    def test_sim_log_compare_reads_the_whole_rows(self):
        path = os.path.join(ROOT, "tests", "sim_log_compare.py")
        spec = importlib.util.spec_from_loader(
            "sim_log_compare", importlib.machinery.SourceFileLoader("sim_log_compare", path))
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        err = io.StringIO()
        with redirect_stderr(err):
            header, rows = module.read(self.log)
        self.assertEqual(header, HEADER)
        self.assertEqual(len(rows), 799)
        self.assertIn("sim_log_compare: " + self.log + ": the last line has no newline", err.getvalue())


if __name__ == "__main__":
    unittest.main()
