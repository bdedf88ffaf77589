"""The project's CSV logs as its Python tools read them (scripts/plot,
scripts/sil_table.py, scripts/campaign, tests/sim_log_compare.py, ...).

A process killed mid-row (SIGKILL of the leader, power loss) leaves a torn
last line: no newline at its end, or another field count than the header's.
The rows before it are whole (the writers flush whole rows), so the torn line
is dropped and said so on stderr, never taken for data or for a bad file. Any
other row of the wrong length is still an error (CsvError)."""
import csv
import io
import sys


class CsvError(ValueError):
    pass


def read_rows(path, tool):
    """(header, rows) of the CSV file `path`, rows as lists of strings, without
    a torn last line; `tool` names the program in the message."""
    with open(path, "rb") as f:
        data = f.read()
    torn = None
    if data and not data.endswith(b"\n"):
        cut = data.rfind(b"\n") + 1
        torn = f"the last line has no newline (a run cut short): its {len(data) - cut} bytes are dropped"
        data = data[:cut]
    text = data.decode("utf-8", errors="replace")
    rows = [r for r in csv.reader(io.StringIO(text, newline="")) if r]
    if not rows:
        if torn:
            sys.stderr.write(f"{tool}: {path}: {torn}\n")
        raise CsvError(f"{path}: empty file (no header)")
    header, body = rows[0], rows[1:]
    for k, row in enumerate(body[:-1]):
        if len(row) != len(header):
            raise CsvError(f"{path}: row {k + 2} has {len(row)} fields, the header {len(header)}")
    if body and len(body[-1]) != len(header):
        if torn:
            raise CsvError(f"{path}: row {len(body) + 1} has {len(body[-1])} fields, "
                           f"the header {len(header)}")
        sys.stderr.write(f"{tool}: {path}: the last line has {len(body[-1])} fields, the header "
                         f"{len(header)} (a run cut short): it is dropped\n")
        body = body[:-1]
    elif torn:
        sys.stderr.write(f"{tool}: {path}: {torn}\n")
    return header, body


def read_dicts(path, tool):
    """The rows of `path` as dicts keyed by the header's names (csv.DictReader's
    form), without a torn last line."""
    header, rows = read_rows(path, tool)
    return [dict(zip(header, r)) for r in rows]
