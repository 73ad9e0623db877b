"""Reading the CSV files xmrsim writes (sweep.csv, compensate's outputs) by column name.

Their headers put a column's unit in brackets after its name ("hme_before [deg]"); rows() gives
each row as a dict keyed by the bare name ("hme_before"), skipping '#' comment lines, and
units() the name -> unit map of a header.
"""
import csv


def _split(cell):
    name, sep, rest = cell.partition(" [")
    return (name, rest[:-1]) if sep and rest.endswith("]") else (cell, "")


def rows(path):
    """The rows of a CSV file as dicts keyed by column name without its unit."""
    with open(path, newline="") as f:
        reader = csv.reader(line for line in f if not line.startswith("#"))
        header = [_split(c)[0] for c in next(reader, [])]
        return [dict(zip(header, r)) for r in reader]


def units(path):
    """{column name: unit} of a CSV file's header ("" for a column without one)."""
    with open(path, newline="") as f:
        reader = csv.reader(line for line in f if not line.startswith("#"))
        return dict(_split(c) for c in next(reader, []))
