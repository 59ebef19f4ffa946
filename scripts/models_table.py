#!/usr/bin/env python3
"""Generate the README's table of shipped models from the specs (mobility, actuation and
outputs measured by closedchain) and each model folder's ``Singularities:`` line.

    python scripts/models_table.py          # rewrite the table in README.md
    python scripts/models_table.py --check  # exit 1 if README.md is out of date
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
START, END = "<!-- models-table:start -->", "<!-- models-table:end -->"


def table() -> str:
    sys.path.insert(0, str(ROOT))
    import closedchain as cc

    rows = ["| model | spec | mobility | actuators | outputs | known singularities |",
            "|---|---|---|---|---|---|"]
    for folder in sorted(p for p in (ROOT / "models").iterdir() if p.is_dir()):
        readme = (folder / "README.md").read_text()
        sing = next((ln.split(":", 1)[1].strip() for ln in readme.splitlines()
                     if ln.startswith("Singularities:")), "")
        for spec in sorted(folder.glob("*.toml")):
            mech = cc.load(spec)
            g = cc.generic_ranks(mech)
            acts = f"{mech.n_actuated} ({g.actuation(mech.n_actuated)})"
            outs = ", ".join(mech.outputs) or "—"
            rows.append(f"| {folder.name} | `{spec.relative_to(ROOT)}` | {g.mobility} | {acts} "
                        f"| {outs} | {sing} |")
    return "\n".join(rows)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true")
    args = ap.parse_args()
    readme = (ROOT / "README.md").read_text()
    a, b = readme.index(START) + len(START), readme.index(END)
    new = readme[:a] + "\n" + table() + "\n" + readme[b:]
    if args.check:
        if new != readme:
            print("README.md's models table is out of date: run python scripts/models_table.py")
            return 1
        return 0
    (ROOT / "README.md").write_text(new)
    print("README.md: models table written")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
