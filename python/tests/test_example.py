"""examples/paper.py runs and draws the area against time with matplotlib."""

import subprocess
import sys


def test_paper_example_makes_the_area_figure(root, tmp_path):
    png = tmp_path / "area.png"
    p = subprocess.run(
        [sys.executable, str(root / "examples" / "paper.py"), "--duration", "0.3", "--out", str(png)],
        capture_output=True,
        text=True,
        env={"MPLBACKEND": "Agg", "PATH": "/usr/bin:/bin"},
    )
    assert p.returncode == 0, p.stderr
    data = png.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000
    assert f"wrote {png}" in p.stdout
    # One line per case in the table it prints.
    for case in ["no-control", "belts", "brake", "both"]:
        assert any(line.startswith(case) for line in p.stdout.splitlines()), p.stdout
