"""Writes rig_design.ipynb from rig_design.py: each `# %%` block a code cell, each
`# %% [markdown]` block a Markdown cell (the percent format of Jupytext, VS Code and Spyder).
A test checks the two are the same: python examples/python/make_notebook.py [--check]."""

import json
import sys
from pathlib import Path

HERE = Path(__file__).parent


def cells(script: str):
    blocks, kind, lines = [], None, []
    for line in script.splitlines():
        if line.startswith("# %%"):
            if kind is not None:
                blocks.append((kind, lines))
            kind, lines = ("markdown" if "[markdown]" in line else "code"), []
        else:
            lines.append(line[2:] if kind == "markdown" and line.startswith("# ") else
                         "" if kind == "markdown" and line == "#" else line)
    blocks.append((kind, lines))
    for kind, lines in blocks:
        while lines and not lines[-1].strip():
            lines.pop()
        source = [l + "\n" for l in lines[:-1]] + lines[-1:]
        cell = {"cell_type": kind, "metadata": {}, "source": source}
        if kind == "code":
            cell.update(execution_count=None, outputs=[])
        yield cell


def notebook(script: str) -> str:
    nb = {
        "cells": list(cells(script)),
        "metadata": {
            "kernelspec": {"display_name": "Python 3", "language": "python", "name": "python3"},
            "language_info": {"name": "python"},
        },
        "nbformat": 4,
        "nbformat_minor": 5,
    }
    for i, c in enumerate(nb["cells"]):
        c["id"] = f"cell-{i}"
    return json.dumps(nb, indent=1, ensure_ascii=False) + "\n"


if __name__ == "__main__":
    want = notebook((HERE / "rig_design.py").read_text())
    target = HERE / "rig_design.ipynb"
    if sys.argv[1:] == ["--check"]:
        if target.read_text() != want:
            sys.exit(f"{target} is not rig_design.py: run python {__file__}")
        print(f"{target.name} is rig_design.py")
    else:
        target.write_text(want)
        print(f"wrote {target}")
