"""``oht-twin`` command line. Exit 0 on success, 2 on bad input with a one-line message."""
from __future__ import annotations

import argparse
import ast
import sys
from pathlib import Path

SCENARIOS_DIR = Path(__file__).resolve().parent.parent / "scenarios"


def scenarios() -> dict[str, str]:
    """Scenario name -> first line of its module docstring, from ``scenarios/*.py``."""
    out = {}
    for path in sorted(SCENARIOS_DIR.glob("*.py")):
        if path.name.startswith("_"):
            continue
        doc = ast.get_docstring(ast.parse(path.read_text())) or ""
        out[path.stem] = doc.strip().splitlines()[0] if doc.strip() else ""
    return out


def cmd_list(args) -> int:
    items = scenarios()
    width = max((len(k) for k in items), default=0)
    for name, desc in items.items():
        print(f"{name:<{width}}  {desc}")
    return 0


def cmd_compare(args) -> int:
    from twin import compare
    from twin.io import run_dir, save_figure, write_json
    from twin.scenes import load_model, scene_name

    load_model(args.scene)  # bad scene: refused before any folder is made
    name = scene_name(args.scene)
    out = run_dir(args.out, f"compare-{name}")
    fc = compare.frequency_comparison(args.scene)
    report = {"scene": name, **compare.frequency_report(fc)}
    td = compare.time_domain_comparison(args.scene, seed=args.seed)
    report["time_domain"] = compare.time_domain_summary(td)
    save_figure(compare.bode_figure(fc, f"{name}: thesis eq {fc.eq}, lumped model, twin"), out / "bode.png")
    save_figure(compare.time_figure(td, f"{name}: twin vs lumped model, same force"), out / "time_domain.png")
    write_json(out / "compare.json", report)
    c = report["curves"]
    print(f"{name}: thesis eq {fc.eq}; twin RMS {c['twin']['rms_db_vs_thesis']:.2f} dB, "
          f"lumped RMS {c['lumped']['rms_db_vs_thesis']:.2f} dB vs thesis; twin vs lumped "
          f"{c['twin']['rms_db_vs_lumped']:.2f} dB")
    for k, v in report["time_domain"].items():
        print(f"  time domain {k}: NRMSE twin vs lumped {v['nrmse']:.3f}")
    print(f"  wrote {out}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="oht-twin", description="MuJoCo twin of the OHT hand-unit/FOUP testbed")
    sub = p.add_subparsers(dest="command", required=True)
    s = sub.add_parser("list", help="scenarios with one-line descriptions")
    s.set_defaults(func=cmd_list)
    s = sub.add_parser("compare", help="thesis TF vs lumped model vs twin: compare.json, bode.png")
    s.add_argument("scene", help="scene file or short name (hand_unit_x, foup_x, foup_xy)")
    s.add_argument("--out", help="output folder (default runs/compare-<scene>-<timestamp>/)")
    s.add_argument("--seed", type=int, default=0, help="seed of the time-domain force profile")
    s.set_defaults(func=cmd_compare)
    return p


def main(argv: list[str] | None = None) -> int:
    from twin.io import OutputError
    from twin.scenes import SceneError

    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (SceneError, OutputError) as exc:
        print(f"oht-twin: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
