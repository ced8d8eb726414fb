"""Shared helpers of the figure scripts (plot_analysis.py, plot_compare.py,
plot_nullspace.py): reading the tables that `jamode analyze`, `jamode compare`
and `jamode nullspace` print, and writing paper-style figures.

Input. Every command writes the same tables two ways: `--json` prints one
JSON object (analyze, compare: table name -> list of rows; nullspace: a list
of packing rows) and `--csv DIR` writes DIR/<table>.csv with the same columns.
`load_tables` accepts either, a JSON file or a CSV directory, and returns
{table name: list of row dicts}, numbers as floats (NaN for JSON null and
CSV "nan"), text as str. Anything missing or malformed raises InputError
naming the file and the table or column; `run_main` turns it into a one-line
message on stderr and exit code 2, like jamode's own bad-input errors.

Output. `save_figure` writes NAME.png at 150 dpi and, when given rows,
NAME.csv beside it with exactly the numbers drawn, so a figure can be checked
or redrawn without matplotlib.

Log bins. jamode's log histograms come as rows (bin_lo, bin_hi, count, ...);
`log_bin_centres` gives their geometric centres, where the markers go on a
log axis.
"""
import csv
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")  # files only; no display needed
import matplotlib.pyplot as plt  # noqa: E402  (after the backend choice)


class InputError(Exception):
    """A missing, unreadable or malformed input: exit code 2."""


# Symbols of the paper: open for compression-made ensembles, filled for shear-made
# ones (Figs. 4, 6-7); protocol A rejams by compression, B by shear.
PROTOCOL_STYLE = {
    "compress": dict(marker="^", fillstyle="none", colour="tab:blue", label="compression (CJ)"),
    "shear": dict(marker="^", fillstyle="full", colour="tab:red", label="shear (SJ)"),
    "A": dict(marker="o", fillstyle="none", colour="tab:green", label="protocol A (SJ rejammed)"),
    "B": dict(marker="o", fillstyle="full", colour="tab:purple",
              label="protocol B (CJ rejammed)"),
}
FALLBACK_STYLE = dict(marker="s", fillstyle="none", colour="tab:gray", label=None)

SIGMA_HAT = r"$\hat\Sigma_{xy}$"
MOBILITY = r"$K_t|\xi|/(\mu f_n)$"


def protocol_style(protocol):
    style = dict(PROTOCOL_STYLE.get(protocol, FALLBACK_STYLE))
    if style["label"] is None:
        style["label"] = str(protocol)
    return style


def _number_or_text(value):
    if value is None:
        return math.nan
    if isinstance(value, bool):
        return float(value)
    if isinstance(value, (int, float)):
        return float(value)
    if isinstance(value, str):
        try:
            return float(value)
        except ValueError:
            return value
    return value


def _clean_rows(rows, where):
    if not isinstance(rows, list) or not all(isinstance(r, dict) for r in rows):
        raise InputError(f"{where}: expected a list of rows (objects)")
    return [{k: (v if k in ("id", "a_id", "b_id") else _number_or_text(v)) for k, v in r.items()}
            for r in rows]


def load_tables(path, list_table=None):
    """{table: rows} from a `--json` file or a `--csv` directory.

    list_table: the table name to give a JSON document that is a bare list
    (jamode nullspace --json prints one row per packing)."""
    if not os.path.exists(path):
        raise InputError(f"'{path}': no such file or directory")
    if os.path.isdir(path):
        tables = {}
        for name in sorted(os.listdir(path)):
            if not name.endswith(".csv"):
                continue
            file = os.path.join(path, name)
            try:
                with open(file, newline="") as f:
                    rows = list(csv.DictReader(f))
            except (OSError, csv.Error, UnicodeDecodeError) as e:
                raise InputError(f"'{file}': not a readable CSV file ({e})") from None
            # Ids are zero-padded text ("000003"), not numbers.
            tables[name[:-4]] = [
                {k: (v if k in ("id", "a_id", "b_id") else _number_or_text(v))
                 for k, v in r.items()} for r in rows]
        if not tables:
            raise InputError(f"'{path}': a directory without CSV files (expected jamode --csv "
                             "output)")
        return tables
    try:
        with open(path) as f:
            document = json.load(f)
    except (OSError, UnicodeDecodeError) as e:
        raise InputError(f"'{path}': cannot read ({e})") from None
    except json.JSONDecodeError as e:
        raise InputError(f"'{path}': not JSON ({e}); expected the output of a jamode command "
                         "with --json") from None
    if isinstance(document, list):
        if list_table is None:
            raise InputError(f"'{path}': a JSON list, expected an object of tables")
        return {list_table: _clean_rows(document, f"'{path}'")}
    if not isinstance(document, dict):
        raise InputError(f"'{path}': expected a JSON object of tables")
    tables = {}
    for name, rows in document.items():
        if name == "notes":
            tables[name] = rows
        else:
            tables[name] = _clean_rows(rows, f"'{path}': table '{name}'")
    return tables


def require(tables, path, name, columns, text=()):
    """The rows of table `name`, checked to hold `columns`, all numbers except
    those named in `text`."""
    if name not in tables:
        have = ", ".join(sorted(k for k in tables if k != "notes")) or "none"
        raise InputError(f"'{path}': no table '{name}' (tables: {have}); is it the output of "
                         "the right jamode command?")
    rows = tables[name]
    for i, row in enumerate(rows):
        missing = [c for c in columns if c not in row]
        if missing:
            raise InputError(f"'{path}': table '{name}' row {i + 1}: missing column(s) "
                             f"{', '.join(missing)}")
        for c in columns:
            if c not in text and not isinstance(row[c], float):
                raise InputError(f"'{path}': table '{name}' row {i + 1}: column '{c}' holds "
                                 f"'{row[c]}', expected a number")
    return rows


def number(row, column, path, table):
    value = row[column]
    if not isinstance(value, float):
        raise InputError(f"'{path}': table '{table}': column '{column}' holds '{value}', "
                         "expected a number")
    return value


def log_bin_centres(rows):
    return [math.sqrt(r["bin_lo"] * r["bin_hi"]) for r in rows]


def make_output_dir(path):
    try:
        os.makedirs(path, exist_ok=True)
    except OSError as e:
        raise InputError(f"output directory '{path}': cannot create ({e})") from None
    if not os.access(path, os.W_OK):
        raise InputError(f"output directory '{path}': not writable")


def save_figure(fig, out_dir, name, rows=None):
    """Writes out_dir/name.png and, with rows (a list of dicts), name.csv."""
    png = os.path.join(out_dir, name + ".png")
    fig.savefig(png, dpi=150, bbox_inches="tight")
    plt.close(fig)
    written = [png]
    if rows:
        columns = []
        for row in rows:
            columns += [k for k in row if k not in columns]
        file = os.path.join(out_dir, name + ".csv")
        with open(file, "w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=columns)
            writer.writeheader()
            writer.writerows(rows)
        written.append(file)
    for w in written:
        print("wrote", w)


def new_figure(width=4.6, height=3.4):
    fig, ax = plt.subplots(figsize=(width, height), constrained_layout=True)
    return fig, ax


def run_main(main):
    """Runs main(); InputError (bad arguments or input) becomes 'error: ...' on
    stderr and exit code 2, RuntimeError (a run that failed, e.g. a jamode
    child exiting non-zero) 'error: ...' and exit code 1."""
    try:
        main()
    except InputError as e:
        print(f"error: {e}", file=sys.stderr)
        sys.exit(2)
    except RuntimeError as e:
        print(f"error: {e}", file=sys.stderr)
        sys.exit(1)
