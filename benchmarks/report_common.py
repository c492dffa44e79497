"""Helpers shared by the benchmark reports (report.py, table2_report.py, bunny_iso_report.py and
scripts/figures_table.py): number formatting, Markdown tables, CSV files, the machine."""
import csv
import json
import os
import platform


def fmt(x, digits=3):
    """A table cell: yes/NO for booleans, thousands separators for integers and large floats,
    `digits` significant digits for other floats."""
    if isinstance(x, bool):
        return "yes" if x else "NO"
    if isinstance(x, int):
        return f"{x:,}"
    if isinstance(x, float):
        if x == 0:
            return "0"
        if abs(x) >= 1000:
            return f"{x:,.0f}"
        return f"{x:.{digits}g}"
    return str(x)


def table(rows, columns):
    """Markdown table of dict rows; columns: (header, key or function)."""
    lines = ["| " + " | ".join(h for h, _ in columns) + " |", "|" + "---|" * len(columns)]
    for r in rows:
        cells = []
        for _, k in columns:
            v = k(r) if callable(k) else r.get(k, "")
            cells.append(fmt(v))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def write_csv(path, rows):
    """Dict rows as CSV, columns in order of first appearance; nothing for no rows."""
    if not rows:
        return
    keys = list(dict.fromkeys(k for r in rows for k in r))
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)


def load_json(path, missing):
    """The JSON file at `path`, or `missing` when there is none."""
    return json.load(open(path)) if os.path.exists(path) else missing


def cpu():
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def memory_gib():
    try:
        for line in open("/proc/meminfo"):
            if line.startswith("MemTotal"):
                return f"{int(line.split()[1]) / 2**20:.0f} GiB"
    except OSError:
        pass
    return "?"


def machine():
    """'CPU, N cores, M GiB, Linux release'."""
    return f"{cpu()}, {os.cpu_count()} cores, {memory_gib()}, {platform.system()} {platform.release()}"
