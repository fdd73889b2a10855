"""examples/grip_study.py, run as a user runs it, draws Fig. 11 and prints the peak torques
that `handwheel sweep` gives for the same grips."""

import subprocess
import sys
from pathlib import Path

import numpy as np

from conftest import read_csv

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "grip_study.py"


def test_the_grip_study_example_draws_fig_11_with_the_sweeps_figures(cli, tmp_path):
    png = tmp_path / "fig11.png"
    p = subprocess.run([sys.executable, EXAMPLE, "--out", png], capture_output=True, text=True,
                       timeout=600)
    assert p.returncode == 0, p.stderr
    lines = [ln for ln in p.stdout.splitlines() if not ln.startswith("->")]
    printed = [list(map(float, ln.split(","))) for ln in lines[1:]]
    cli("sweep", "--vary", "grip_deg=30,45,60,75,90", "--scenario", "sine", "--out", tmp_path)
    header, rows = read_csv(tmp_path / "sweep.csv")
    cols = [header.index(c) for c in lines[0].split(",")]
    expected = [[float(r[c]) for c in cols] for r in rows]
    assert printed == expected
    import matplotlib.image

    img = matplotlib.image.imread(png)
    assert img.shape[:2] == (700, 700)
    # Drawn: many distinct colours (five traces, three series), not a blank canvas.
    colours = np.unique((img[..., :3] * 255).astype(np.uint8).reshape(-1, 3), axis=0)
    assert len(colours) > 50
