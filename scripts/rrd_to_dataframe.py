#!/usr/bin/env python3
"""Load a rehabsim run into a pandas DataFrame: one column per plotted series, named as in the
Rerun legend ("thigh actual", "knee desired", ...), indexed by simulated time in seconds.

    python scripts/rrd_to_dataframe.py cable_leg_passive.rrd          # prints the frame's head
    python scripts/rrd_to_dataframe.py cable_leg_passive.csv          # the CSV of `run --csv`

As a module:

    from rrd_to_dataframe import load
    df = load("cable_leg_passive.rrd")        # or the run's CSV
    df["thigh actual"].plot()

Needs the rerun-sdk that wrote the file, with its DataFusion reader, and pandas:
    pip install "rerun-sdk[datafusion]==0.36.3"
(the `datafusion` extra brings pandas). A CSV needs pandas only.

A recording holds each plot as one entity (`/plots/<plot>`) whose series are the instances of
its `Scalars`, their legend names in its static `SeriesLines:names`; a comparison recording
holds each run under `/runs/<name>/`, each plot split by subject (`/plots/<plot>/<subject>`),
and its columns are named "<run> · <series>".
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pandas as pd

TIME = "t_s"


def _csv(path: Path) -> pd.DataFrame:
    df = pd.read_csv(path)
    return df.set_index(TIME)


def _rrd(path: Path, index: str = "sim_time") -> pd.DataFrame:
    from rerun.experimental import RrdReader

    store = RrdReader(path).stream().collect()
    names = store.reader(index=None, contents="/**").to_pandas()
    data = store.reader(index=index, contents="/**").to_pandas()
    time = data[index]
    seconds = time.dt.total_seconds() if hasattr(time, "dt") else time.astype(float)
    series: list[tuple[str, str, np.ndarray]] = []  # (label, plot, values)
    for column in data.columns:
        if not column.endswith(":Scalars:scalars"):
            continue
        entity = column.split(":")[0]
        label_column = f"{entity}:SeriesLines:names"
        labels = list(names[label_column].iloc[0]) if label_column in names else None
        cells = data[column]
        width = max((len(c) for c in cells if c is not None), default=0)
        values = np.full((len(cells), width), np.nan)
        for row, cell in enumerate(cells):
            if cell is not None:
                values[row, : len(cell)] = np.asarray(cell, dtype=float)
        run = ""
        parts = entity.strip("/").split("/")
        if parts[0] == "runs" and len(parts) > 2:
            run = parts[1] + " · "
        for i in range(width):
            label = labels[i] if labels is not None and i < len(labels) else f"{entity}[{i}]"
            # A comparison's legend names carry their run already.
            named = label if label.startswith(run) else run + label
            plot = parts[parts.index("plots") + 1] if "plots" in parts[:-1] else parts[-1]
            series.append((named, plot, values[:, i]))
    # A legend name is unique within its plot; where two plots share one ("thigh actual" in the
    # angles and in the rates), each gets its plot's name in brackets.
    counts: dict[str, int] = {}
    for label, _, _ in series:
        counts[label] = counts.get(label, 0) + 1
    columns = {(label if counts[label] == 1 else f"{label} [{plot}]"): v for label, plot, v in series}
    frame = pd.DataFrame(columns, index=pd.Index(seconds.to_numpy(), name=TIME))
    # Rows that hold no plotted value (events, drawings logged at other instants) are dropped.
    return frame.dropna(how="all").sort_index()


def load(path: str | Path) -> pd.DataFrame:
    """A run's `.rrd` or CSV as a DataFrame indexed by simulated time (s)."""
    path = Path(path)
    if path.suffix == ".csv":
        return _csv(path)
    if path.suffix == ".rrd":
        return _rrd(path)
    raise ValueError(f"{path}: expected a .rrd recording or a .csv of `rehabsim run --csv`")


def main(argv: list[str]) -> int:
    if len(argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    try:
        df = load(argv[1])
    except (OSError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    with pd.option_context("display.max_columns", 8, "display.width", 160):
        print(df.head())
    print(f"{len(df)} rows, columns: {', '.join(df.columns)}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
