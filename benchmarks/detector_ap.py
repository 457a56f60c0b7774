"""Grasp AP of several detectors on the same frames, as one Markdown table (``tz run`` of a detector_eval experiment per detector).

    python benchmarks/detector_ap.py [--config configs/experiment/detector_eval.yaml]
        [--detectors antipodal graspnet contact_graspnet] [--sequences N] [key=value ...]

Each detector (its packaged defaults, ``detector.name=NAME``, then the overrides) runs the
experiment into a run folder of its own, as ``tz run`` would (``runs/<experiment>/<stamp>/``, its
path printed); ``--sequences`` keeps the first N sequences of every split (only those are
generated). The table has a row per detector: AP at friction 0.4 / 0.8 per split (the metric of
``tracking_zoo.objects.detector_eval``) and the frames scored per split.
"""

from __future__ import annotations

import argparse

DETECTORS = ("antipodal", "graspnet", "contact_graspnet")


def markdown(summaries: dict[str, dict]) -> str:
    """``{detector: detector_eval summary}`` as a Markdown table, a row per detector."""
    splits = list(dict.fromkeys(sp for s in summaries.values() for sp in s["splits"]))
    lines = ["| detector | " + " | ".join(f"{sp} AP0.4 / AP0.8" for sp in splits) + " | frames per split |",
             "|---|" + "---|" * (len(splits) + 1)]
    for name, s in summaries.items():
        cells = [f"{s['splits'][sp]['ap_mu04']:.3f} / {s['splits'][sp]['ap_mu08']:.3f}" for sp in splits]
        frames = " / ".join(str(s["splits"][sp]["frames"]) for sp in splits)
        lines.append(f"| {name} | " + " | ".join(cells) + f" | {frames} |")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default="configs/experiment/detector_eval.yaml")
    ap.add_argument("--detectors", nargs="+", default=list(DETECTORS))
    ap.add_argument("--sequences", type=int, default=None, help="the first N sequences of each split (default: the config's)")
    ap.add_argument("overrides", nargs="*")
    args = ap.parse_args()
    from tracking_zoo.config import compose
    from tracking_zoo.experiment import execute
    from tracking_zoo.runs import RunDir

    splits = list(compose(args.config, args.overrides).splits)
    reduce = [f"dataset.splits.{s}.sequences={args.sequences}" for s in splits] if args.sequences else []
    summaries = {}
    for name in args.detectors:
        cfg = compose(args.config, [f"detector.name={name}"] + reduce + args.overrides)
        run_dir = RunDir.create(str(cfg.experiment))
        summaries[name] = execute(cfg, run_dir)
        print(run_dir.path, flush=True)
    print(markdown(summaries))


if __name__ == "__main__":
    main()
