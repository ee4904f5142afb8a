"""The daemon's telemetry CSV, as the tests read it."""
import csv


def rows(path):
    """Every row, a dict of column name to text."""
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def floats(table, column):
    return [float(r[column]) for r in table]


def ticks(table):
    """The tick numbers: the periods a loaded machine skipped have no row, so count these."""
    return [int(r["tick"]) for r in table]


def cells(path):
    """The header and the body's rows as lists of text, as written (for checks of the form)."""
    with open(path, newline="") as f:
        table = list(csv.reader(f))
    return table[0], table[1:]
