"""The paper's comparison from Python: the reference net without and with control,
and its spread area against time (the figure of `netcast paper`), with matplotlib.

    pip install ./python matplotlib
    python examples/paper.py                       # writes out/python/area_time.png
    python examples/paper.py --duration 2 --out area.png
"""

import argparse
import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import netcast  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=None, help="flight time, s (default: the reference's 5 s)")
    ap.add_argument("--out", type=pathlib.Path, default=pathlib.Path("out/python/area_time.png"), help="the PNG to write")
    args = ap.parse_args()

    s = netcast.Scenario()  # the reference: both controls on
    if args.duration is not None:
        s.set("duration", args.duration)
    runs = netcast.paper(s)  # no-control, belts, brake, both: flown side by side

    print(f"{'case':<12}{'peak m^2':>10}{'open s':>9}{'open m':>9}{'tether m':>10}")
    for name, r in runs.items():
        m = r.summary
        print(
            f"{name:<12}{m['peak_area_m2']:>10.2f}{m['effective_time_s']:>9.3f}"
            f"{m['effective_distance_m']:>9.3f}{m['released_length_m']:>10.1f}"
        )

    design = runs["both"].topology["design_area_m2"]
    fraction = s["metrics.effective_fraction"]
    fig, ax = plt.subplots(figsize=(9.5, 4.5), dpi=120)
    for name, r in runs.items():
        ax.plot(r.timeseries["t_s"], r.timeseries["spread_area_m2"], label=name, linewidth=1.6)
    ax.axhline(fraction * design, color="grey", linestyle="--", linewidth=1, label=f"{fraction:.0%} of the design area")
    ax.set_xlabel("time, s")
    ax.set_ylabel("spread area, m$^2$")
    ax.set_title("Spread area of the reference net against time")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
