"""Accuracy against cost: SPH at several particle spacings beside FEM at several meshes.

Reads results/accuracy_cost.csv (written by `cargo run --release --example accuracy_cost`) and the
FEM mesh-convergence tables in reference/ (cantilever_modal.csv, punch_centred_quarter_convergence.csv),
and draws results/accuracy_cost.png: relative error against the FEM's Richardson estimate versus
seconds of computing, log-log, one panel per problem.

Usage (from the repository root): verification/.venv/bin/python verification/plot_accuracy_cost.py
"""

import csv
import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parent.parent


def read_table(path):
    """Header lines (`# key: value`) and the data rows of a CSV."""
    header, lines = {}, []
    for line in path.read_text().splitlines():
        if line.startswith("#"):
            key, _, value = line[1:].partition(":")
            header[key.strip()] = value.strip()
        elif line.strip():
            lines.append(line)
    return header, list(csv.DictReader(lines))


def first_number(text):
    return float(text.split()[0])


def fem_series(file, value_column, reference_key, keep):
    header, rows = read_table(ROOT / "reference" / file)
    reference = first_number(header[reference_key])
    rows = [r for r in rows if keep(r)]
    wall = [float(r["wall_s"]) for r in rows]
    error = [abs(float(r[value_column]) / reference - 1.0) for r in rows]
    return wall, error


def main():
    _, sph = read_table(ROOT / "results" / "accuracy_cost.csv")
    panels = [
        (
            "oscillating plate: first period",
            fem_series("cantilever_modal.csv", "period_s", "richardson_period_s", lambda r: True),
            "FEM, 9-node quads (modal solve)",
        ),
        (
            "centred punch (quarter): force at 0.1 mm",
            fem_series(
                "punch_centred_quarter_convergence.csv",
                "force_at_final_depth_N",
                "richardson_force_at_final_depth_N",
                lambda r: r["model"] == "as-scene",
            ),
            "FEM, 27-node hexes (incremental, Newton)",
        ),
    ]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5))
    for ax, (problem, (fem_wall, fem_error), fem_label) in zip(axes, panels):
        ax.loglog(fem_wall, fem_error, "s-", color="black", label=fem_label)
        for method in sorted({r["method"] for r in sph if r["problem"] == problem}):
            rows = [r for r in sph if r["problem"] == problem and r["method"] == method]
            rows.sort(key=lambda r: -float(r["spacing_m"]))
            cpu = [float(r["cpu_s"]) for r in rows]
            err = [abs(float(r["relative_error"])) for r in rows]
            ax.loglog(cpu, err, "o-", label=method)
            for r, x, y in zip(rows, cpu, err):
                ax.annotate(f"{1e3 * float(r['spacing_m']):g} mm", (x, y), textcoords="offset points", xytext=(4, 4), fontsize=7)
        ax.set_title(problem, fontsize=10)
        ax.set_xlabel("seconds (SPH: CPU, 1 thread; FEM: wall)")
        ax.set_ylabel("|relative error| vs FEM Richardson estimate")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle("sphsolid: accuracy against cost", fontsize=11)
    fig.tight_layout()
    out = ROOT / "results" / "accuracy_cost.png"
    fig.savefig(out, dpi=110)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
