"""The variables table (Markdown) of an FMU, read from its modelDescription.xml with FMPy.

    python scripts/fmu_variables.py robot.fmu
"""

import sys

from fmpy import read_model_description


def table(path):
    md = read_model_description(path)
    rows = ["| name | causality | variability | unit | start | description |", "|---|---|---|---|---|---|"]
    for v in md.modelVariables:
        start = "" if v.start is None else v.start
        truth = " (truth)" if (v.description or "").startswith("Truth") else ""
        unit = v.unit or ""
        rows.append(f"| `{v.name}` | {v.causality}{truth} | {v.variability} | {unit} | {start} | {v.description or ''} |")
    return "\n".join(rows)


if __name__ == "__main__":
    print(table(sys.argv[1]))
