"""The thesis's claims under MuJoCo's physics: one command, one page.

    .venv/bin/python mujoco/run.py --out mujoco-report [--quick] [--workers 2]

(`.venv` is the environment `./test.sh` builds: impadm's Python package, numpy, mujoco;
matplotlib is optional and adds the plots.) Runs the three experiments of
`impadm_mujoco/experiments.py` in impadm's simulator and in MuJoCo and writes
`OUT/index.md` (tables, each claim's verdict in both simulators), `OUT/results.json` (every
number) and, with matplotlib, `OUT/*.png`. 385 s measured on 2 cores shared with builds (load
4-8); `--quick` runs a reduced set (the 1-DOF cases, a 4 × 6 map, 2 seeds): 84 s at that load,
17 s on an idle machine.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from impadm_mujoco import experiments as ex  # noqa: E402


def progress(label):
    start = time.perf_counter()

    def show(done, total):
        width = 30
        fill = int(width * done / total)
        el = time.perf_counter() - start
        sys.stderr.write(f"\r{label:<14} [{'#' * fill}{'.' * (width - fill)}] {done}/{total} runs  {el:5.1f} s")
        if done == total:
            sys.stderr.write("\n")
        sys.stderr.flush()

    return show


def fmt(j):
    return "diverged" if j is None else f"{j:.3e}"


def verdict(b):
    return "holds" if b else "does not hold"


def write_page(out: Path, res: dict, quick: bool, seconds: float) -> None:
    lines = [
        "# impadm's controllers under MuJoCo's physics",
        "",
        "The same cases in impadm's own simulator and in MuJoCo (an engine impadm did not write):",
        "the controller is impadm's (`impadm.Controller`, the object the simulator and the C and",
        "Rust loops call), at 1 kHz; MuJoCo integrates the robot and the wall with its RK4 at",
        "50 µs; the sensor delay (2 ms) and noise (σ = 1 N, NumPy's generator, so a different",
        "realisation than impadm's) are applied on the Python side. The 1-DOF mass is a body on a",
        "slide joint with MuJoCo's joint damping and dry friction (`frictionloss`, a soft",
        "constraint: not the sign function impadm integrates); the arm is the 2-link arm with its",
        "rods, point masses and motor inertias (armature); the wall is a MuJoCo tendon spring along",
        "the normal (bilateral, like the thesis's). J = ½∫(x − x_r)² dt against impadm's ideal",
        "reference. Without noise the two simulators' J agree within 0.1–0.9 %",
        "(`mujoco/tests/test_cosim.py`).",
        "",
        f"{'Quick run (reduced set). ' if quick else ''}Wall time {seconds:.0f} s.",
        "",
    ]

    def claims_table(title, claims):
        lines.extend([f"### {title}: claims", "", "| claim | impadm | MuJoCo |", "|---|---|---|"])
        for c in claims:
            extra = f" ({c['measured']})" if "measured" in c else ""
            lines.append(f"| {c['claim']}{extra} | {verdict(c['impadm'])} | {verdict(c['mujoco'])} |")
        lines.append("")

    f = res["fixed_duty"]
    lines.extend(
        [
            "## 1. Fixed duty cycles (figs 2.9–2.11, 3.2–3.4; report section 1)",
            "",
            "Noise seed 1 (MuJoCo: NumPy seed 1), step of 0.5 m, 1 s.",
            "",
            "| plant | k_e (N/m) | n | J impadm | J MuJoCo | MuJoCo / impadm |",
            "|---|---|---|---|---|---|",
        ]
    )
    for r in f["rows"]:
        ratio = "—" if r["J_impadm"] is None or r["J_mujoco"] is None else f"{r['J_mujoco'] / r['J_impadm']:.2f}"
        lines.append(f"| {r['plant']} | {r['stiffness']:g} | {r['duty']:.1f} | {fmt(r['J_impadm'])} | {fmt(r['J_mujoco'])} | {ratio} |")
    lines.append("")
    claims_table("Fixed duty cycles", f["claims"])

    m = res["optimal_map"]
    lines.extend(
        [
            "## 2. The optimal fixed n per stiffness (thesis §4.3, figs 4.7–4.10; report section 2)",
            "",
            "J summed over steps of +0.5 m and −0.5 m, noise seed 1; n on a 0.1 grid.",
            "",
            "| plant | k_e (N/m) | best n impadm | best n MuJoCo | J(best) impadm | J(best) MuJoCo | MuJoCo's J at impadm's best n |",
            "|---|---|---|---|---|---|---|",
        ]
    )
    for r in m["rows"]:
        lines.append(
            f"| {r['plant']} | {r['stiffness']:g} | {r['best_n_impadm']:.1f} | {r['best_n_mujoco']:.1f} | "
            f"{fmt(r['J_best_impadm'])} | {fmt(r['J_best_mujoco'])} | {fmt(r['J_mujoco_at_impadm_best'])} |"
        )
    lines.append("")
    claims_table("Optimal n", m["claims"])

    t = res["trained"]
    lines.extend(
        [
            "## 3. The shipped networks on fresh noise (figs 6.1–6.8; report section 3)",
            "",
            f"Median over noise seeds {t['seeds'][0]}–{t['seeds'][-1]} (none used in training) of J(+0.5 m) + J(−0.5 m);",
            "\"best fixed n\" is each simulator's own best n from section 2.",
            "",
            "| plant | k_e (N/m) | controller | median J impadm | median J MuJoCo |",
            "|---|---|---|---|---|",
        ]
    )
    for r in t["rows"]:
        lines.append(f"| {r['plant']} | {r['stiffness']:g} | {r['controller']} | {fmt(r['median_J_impadm'])} | {fmt(r['median_J_mujoco'])} |")
    lines.append("")
    claims_table("Trained networks", t["claims"])
    agree = sum(c["impadm"] == c["mujoco"] for part in ("fixed_duty", "optimal_map", "trained") for c in res[part]["claims"])
    total = sum(len(res[part]["claims"]) for part in ("fixed_duty", "optimal_map", "trained"))
    held = sum(c["mujoco"] for part in ("fixed_duty", "optimal_map", "trained") for c in res[part]["claims"])
    lines.extend(["## Summary", "", f"{held} of {total} claims hold in MuJoCo; the two simulators give the same verdict on {agree} of {total}.", ""])
    if (out / "map.png").exists():
        lines.extend(["![best n per stiffness in both simulators](map.png)", ""])
    (out / "index.md").write_text("\n".join(lines))


def plots(out: Path, res: dict) -> None:
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return
    rows = res["optimal_map"]["rows"]
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6), sharey=True)
    for ax, plant in zip(axes, ("mass", "arm")):
        rs = [r for r in rows if r["plant"] == plant]
        if not rs:
            continue
        ke = [r["stiffness"] for r in rs]
        ax.plot(ke, [r["best_n_impadm"] for r in rs], "o-", label="impadm")
        ax.plot(ke, [r["best_n_mujoco"] for r in rs], "s--", label="MuJoCo")
        ax.set_title({"mass": "1-DOF mass", "arm": "2-DOF arm"}[plant])
        ax.set_xlabel("k_e (N/m)")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("best fixed n")
    axes[0].legend()
    fig.tight_layout()
    fig.savefig(out / "map.png", dpi=110)
    plt.close(fig)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", required=True, type=Path, help="output folder (created; must not exist or be empty)")
    ap.add_argument("--quick", action="store_true", help="a reduced set: the 1-DOF cases, a 4 x 6 map, 2 seeds (17 s measured idle)")
    args = ap.parse_args()
    if args.out.exists() and any(args.out.iterdir()):
        print(f"error: --out {args.out}: the folder exists and is not empty", file=sys.stderr)
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    if args.quick:
        fixed = ex.fixed_duty(progress=progress("fixed n"), cases=ex.FIXED_CASES[:3])
        plants, kes, duties, seeds = ("mass",), [10.0, 800.0, 2000.0, 3200.0], [0.0, 0.2, 0.4, 0.6, 0.8, 1.0], range(1001, 1003)
    else:
        fixed = ex.fixed_duty(progress=progress("fixed n"))
        plants, kes, duties, seeds = ("mass", "arm"), ex.MAP_STIFFNESSES, ex.MAP_DUTIES, range(1001, 1006)
    omap = ex.optimal_map(plants=plants, stiffnesses=kes, duties=duties, progress=progress("optimal n"))
    best = {tuple([k.split(":")[0], float(k.split(":")[1])]): v for k, v in omap["best"].items()}
    trained_kes = [k for k in ex.TRAINED_STIFFNESSES if k in kes]
    tr = ex.trained(best, plants=plants, stiffnesses=trained_kes, seeds=seeds, progress=progress("networks"))
    tr["seeds"] = list(seeds)
    res = {"fixed_duty": fixed, "optimal_map": omap, "trained": tr, "quick": args.quick}
    seconds = time.perf_counter() - t0
    res["seconds"] = seconds
    (args.out / "results.json").write_text(json.dumps(res, indent=1))
    plots(args.out, res)
    write_page(args.out, res, args.quick, seconds)
    print(f"wrote {args.out / 'index.md'} ({seconds:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
