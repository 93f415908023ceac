"""Print the model card's GRU tables of one physics version, with 95 % Wilson intervals, from
the committed evaluations (docs/predictors/VERSION/softhand-averta17-VERSION-gruD/, written by
PHYSICS=VERSION scripts/averta_predictors.sh), beside the previous version's GRUs' and the
paper's figures; with ``--stream``, the tables of the GRUs trained on whole streams
(softhand-averta17-VERSION-stream-gruD/, written by PHYSICS=VERSION SEGMENT_MODE=stream
scripts/averta_predictors.sh) beside the same version's GRUs; with ``--arapi``, the table of
Arapi's per-step predictor of paper 1's three columns instead
(docs/predictors/VERSION/<hand>-arapi16-VERSION-predictor/, written by PHYSICS=VERSION
scripts/arapi_predictors.sh), beside the previous version's.

Run from the repository root: python scripts/model_card_physics_tables.py --physics v3 [--stream | --arapi]
"""

from __future__ import annotations

import argparse
import json
import pathlib

from softgrasp_gym.intervals import wilson

EVAL = pathlib.Path("docs/predictors")
PAPER = {1: 87.0, 2: 84.0, 3: 76.0}
#: version -> (its test file, the version it is compared with, that version's evaluation dir
#: under EVAL for Delta ``d`` and its test segments)
VERSIONS = {
    "v1": ("360 trials, root seed 12", "v0", "softhand-averta17-gru{d}", "103 segments"),
    "v2": ("360 trials, root seed 32", "v1", "v1/softhand-averta17-v1-gru{d}", "353-360 segments"),
    "v3": ("360 trials, root seed 52", "v2", "v2/softhand-averta17-v2-gru{d}", "356-360 segments"),
}


def _load(path: pathlib.Path) -> dict:
    return json.loads((path / "evaluation.json").read_text())


def _ci(pct: float | None, n: int) -> str:
    """``pct`` of ``n`` with its Wilson interval (the count is recovered from the percentage)."""
    if pct is None or n == 0:
        return "n/a"
    k = round(pct * n / 100.0)
    lo, hi = wilson(k, n)
    return f"{pct:.1f}% [{100 * lo:.1f}, {100 * hi:.1f}] ({k}/{n})"


def _s(v: float | None) -> str:
    return "n/a" if v is None else f"{v:.2f} s"


ARAPI_COLUMNS = ("softhand", "rbo", "mixed")  # paper 1's three columns


def arapi_predictor_table(version: str) -> None:
    """Arapi's per-step predictor on ``version`` beside the previous version's, per column."""
    old = VERSIONS[version][1]
    new = {h: _load(EVAL / version / f"{h}-arapi16-{version}-predictor") for h in ARAPI_COLUMNS}
    before = {h: _load(EVAL / old / f"{h}-arapi16-{old}-predictor") for h in ARAPI_COLUMNS}

    def row(label: str, fn, old_fn=None) -> None:
        cells = [fn(new[h]) for h in ARAPI_COLUMNS]
        if old_fn is not None:
            cells.append(" / ".join(old_fn(before[h]) for h in ARAPI_COLUMNS))
        print(f"| {label} | " + " | ".join(cells) + (" |" if old_fn is not None else " | |"))

    pct = lambda v: f"{v:.1f} %"  # noqa: E731
    print(f"| figure | SoftHand ({new['softhand']['n_items']} trials) | RBO hand ({new['rbo']['n_items']}) "
          f"| mixed ({new['mixed']['n_items']}) | {old} SoftHand / RBO / mixed |")  # fmt: skip
    print("|---|---|---|---|---|")
    row("per-step accuracy (paper 85.8 / 94.2 / 90.6 %)", lambda r: pct(r["step"]["accuracy_pct"]),
        lambda r: pct(r["step"]["accuracy_pct"]))  # fmt: skip
    row("per-step majority rate (every step `success`)",
        lambda r: pct(100.0 * sum(r["step"]["confusion"][0]) / sum(map(sum, r["step"]["confusion"]))))
    f, ok = (lambda r: r["failures"]), (lambda r: r["successes"])  # noqa: E731
    row("failures detected before the drop (paper 100 %, mixed)",
        lambda r: _ci(f(r)["detected_before_drop_pct"], f(r)["n"]), lambda r: pct(f(r)["detected_before_drop_pct"]))
    row("mean (median) anticipation (paper 1.96 s, mixed)",
        lambda r: f"{_s(f(r)['mean_anticipation_s'])} ({_s(f(r)['median_anticipation_s'])})",
        lambda r: f"{_s(f(r)['mean_anticipation_s'])}")  # fmt: skip
    row("successes with a false alarm, offline (paper 16.7 %, mixed)",
        lambda r: _ci(ok(r)["false_alarm_pct"], ok(r)["n"]), lambda r: pct(ok(r)["false_alarm_pct"]))
    o = lambda r: r["online"]  # noqa: E731
    row("online (paper's rule): failures triggered before the drop",
        lambda r: _ci(o(r)["failures_triggered_before_drop_pct"], o(r)["n_failures"]),
        lambda r: pct(o(r)["failures_triggered_before_drop_pct"]))  # fmt: skip
    row("online: mean (median) trigger lead",
        lambda r: f"{_s(o(r)['mean_trigger_lead_s'])} ({_s(o(r)['median_trigger_lead_s'])})",
        lambda r: _s(o(r)["mean_trigger_lead_s"]))  # fmt: skip
    row("online: false triggers on successes (target <= 10 %)",
        lambda r: _ci(o(r)["successes_false_trigger_pct"], o(r)["n_successes"]),
        lambda r: pct(o(r)["successes_false_trigger_pct"]))  # fmt: skip
    row("online trial accuracy", lambda r: _ci(o(r)["online_trial_accuracy_pct"], o(r)["n_trials"]),
        lambda r: pct(o(r)["online_trial_accuracy_pct"]))  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--physics", default="v3", choices=sorted(VERSIONS))
    which = parser.add_mutually_exclusive_group()
    which.add_argument("--arapi", action="store_true", help="Arapi's per-step predictor's table instead of the GRUs'")
    which.add_argument("--stream", action="store_true",
                       help="the GRUs trained on whole streams, beside the same version's GRUs")
    args = parser.parse_args()
    if args.arapi:
        if args.physics == "v1":
            parser.error("--arapi compares with the previous version's predictors: v2 or v3")
        arapi_predictor_table(args.physics)
        return
    gru_tables(args.physics, args.stream)


def gru_tables(version: str, stream: bool = False) -> None:
    """The GRUs' tables of ``version`` beside the previous version's GRUs' and the paper's (with
    ``stream``: the whole-stream GRUs' beside the same version's GRUs')."""
    test, old, old_dir, old_segments = VERSIONS[version]
    accuracy_label = f"... {old} GRU on its {old} test file ({old_segments})"
    false_trigger_label = f"... {old} GRU ({old} test file)"
    if stream:
        old_dir = f"{version}/softhand-averta17-{version}-gru{{d}}"
        accuracy_label = false_trigger_label = f"... {version} GRU trained on lead segments (same test file)"
    name = f"softhand-averta17-{version}{'-stream' if stream else ''}"
    new = {d: _load(EVAL / version / f"{name}-gru{d}") for d in (1, 2, 3)}
    before = {d: _load(EVAL / old_dir.format(d=d)) for d in (1, 2, 3)}
    row = lambda label, fn: print(f"| {label} | " + " | ".join(fn(new[d], d) for d in (1, 2, 3)) + " |")  # noqa: E731

    title = "averta17 GRU trained on whole streams" if stream else "averta17 GRU"
    print(f"| {title}, physics {version} (test: {test}) | Delta 1 s | Delta 2 s | Delta 3 s |")
    print("|---|---|---|---|")
    row("test segments (lead)", lambda r, d: str(r["n_items"]))
    row("3-class test accuracy, 95 % interval", lambda r, d: _ci(r["sequence"]["accuracy_pct"], r["n_items"]))
    row(accuracy_label, lambda r, d: f"{before[d]['sequence']['accuracy_pct']:.1f}%")
    row("... paper (Averta 2021)", lambda r, d: f"{PAPER[d]:.0f}%")
    row("majority-class rate", lambda r, d: _ci(100.0 * max(map(sum, r["sequence"]["confusion"])) / r["n_items"], r["n_items"]))
    for i, name in enumerate(new[1]["classes"]):
        row(f"... {name} row correct", lambda r, d, i=i: _ci(
            r["sequence"]["per_class_accuracy_pct"][name], sum(r["sequence"]["confusion"][i])))
    row("confusion (rows true success / central / lateral)", lambda r, d: str(r["sequence"]["confusion"]))
    o = lambda r: r["online"]  # noqa: E731
    row("online: streaming / windowed agreement", lambda r, d: _ci(o(r)["streaming_agreement_pct"], o(r)["n_decisions"]))
    row("online: failures triggered before the drop", lambda r, d: _ci(o(r)["failures_triggered_before_drop_pct"], o(r)["n_failures"]))
    row("online: ... with the right class", lambda r, d: _ci(o(r)["failures_triggered_right_class_pct"], o(r)["n_failures"]))
    row("online: mean (median) trigger lead", lambda r, d: f"{_s(o(r)['mean_trigger_lead_s'])} ({_s(o(r)['median_trigger_lead_s'])})")
    row("online: false triggers on successes (target <= 10 %)", lambda r, d: _ci(o(r)["successes_false_trigger_pct"], o(r)["n_successes"]))
    row(false_trigger_label, lambda r, d: f"{before[d]['online']['successes_false_trigger_pct']:.1f}%")
    row("online: phase of the successes' false triggers", lambda r, d: ", ".join(
        f"{k} {v}" for k, v in sorted(o(r)["successes_false_trigger_phase"].items())) or "none")
    row("online trial accuracy (paper about 78 %)", lambda r, d: _ci(o(r)["online_trial_accuracy_pct"], o(r)["n_trials"]))
    print()
    print("| online trigger rule (same 5 Hz decisions) | Delta | false triggers on successes | failures triggered "
          "before the drop | ... right class | mean lead | online trial accuracy |")
    print("|---|---|---|---|---|---|---|")
    rules = {d: list(new[d]["online"]["trigger_rules"].items()) for d in (1, 2, 3)}  # one order; a calibrated
    for i in range(len(rules[1])):                                                    # rule names its own threshold
        for d in (1, 2, 3):
            name, r = rules[d][i]
            print(f"| {name} | {d} s | {_ci(r['successes_false_trigger_pct'], r['n_successes'])} "
                  f"| {_ci(r['failures_triggered_before_drop_pct'], r['n_failures'])} "
                  f"| {_ci(r['failures_triggered_right_class_pct'], r['n_failures'])} | {_s(r['mean_trigger_lead_s'])} "
                  f"| {_ci(r['online_trial_accuracy_pct'], r['n_failures'] + r['n_successes'])} |")


if __name__ == "__main__":
    main()
