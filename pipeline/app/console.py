"""What the command line prints: an optimize run's summary and, when it failed, its violation report; the
realism figures in brief; a sweep's progress and its figure."""

from __future__ import annotations

import sys

from pipeline.analysis.realism import TORQUE_JOINTS, outside
from pipeline.app.sweeptable import header
from pipeline.errors import InputError
from pipeline.results.tables import violation_table
from validate.report.sweep_figure import draw_sweep


def sweep_figure(sweep, outcome) -> bool:
    """sweep.png from the rows (False, with the reason on stderr, when it cannot be drawn)."""
    try:
        draw_sweep(header(sweep), outcome.rows, outcome.directory / "sweep.png")
    except InputError as exc:
        print(f"gaitzmp: no sweep.png: {exc}", file=sys.stderr)
        return False
    return True


class SweepProgress:
    """The sweep's progress: a bar on a terminal (tqdm), else one line per finished point."""

    def __init__(self, total: int) -> None:
        self.bar = None
        if sys.stderr.isatty():
            from tqdm import tqdm

            self.bar = tqdm(total=total, unit="point", dynamic_ncols=True, file=sys.stderr)

    def __call__(self, state: dict, row: dict | None) -> None:
        if self.bar is not None:
            if self.bar.n == 0 and state["skipped"]:
                self.bar.reset(total=state["total"] - state["skipped"])
            self.bar.n = state["done"] - state["skipped"]
            self.bar.set_postfix_str(f"running {state['running']}, failed {state['failed']}, "
                                     f"skipped {state['skipped']}", refresh=False)
            self.bar.refresh()
        elif row is not None:
            verdict = "passed" if row.get("passed") else row.get("status")
            if row.get("passed") and row.get("within_strength") is not None:
                verdict += " within strength" if row["within_strength"] else ", beyond strength"
            print(f"  [{state['done']}/{state['total']}] {row['dir']}: {verdict}"
                  + (f", {row['solve_s']:.1f} s" if isinstance(row.get("solve_s"), float) else "")
                  + f" ({state['running']} running, {state['failed']} failed, {state['elapsed_s']:.0f} s)",
                  flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def print_summary(summary: dict, out: str) -> None:
    print(f"status {summary['status']} ({summary['message']}); {summary['iterations']} iterations, "
          f"{summary['evaluations']} evaluations, {summary['wall_time_s']:.2f} s")
    print(f"cost {summary['cost']:+.6e}  " + "  ".join(f"{k} {v:+.4e}" for k, v in summary["cost_terms"].items()))
    print("violations: " + "  ".join(f"{k} {v:.2e}" for k, v in summary["violations"].items()))
    print("stage durations s: " + " ".join(f"{n}={d:.3f}" for n, d in
                                            zip(summary["stage_names"], summary["stage_durations_s"], strict=True)))
    print("step lengths m: " + " ".join(f"{s:.3f}" for s in summary["step_lengths_m"]))
    for line in realism_lines(summary):
        print(line)
    print(f"wrote {out}/result.json, trajectory.csv, solution.npz, model.xml")


def print_violation_report(summary: dict, stream) -> None:
    """What failed: the violated constraints by stage, for the initial guess and the final iterate."""
    names, units = summary["stage_names"], summary["units"]
    print(f"not converged ({summary['status']}): {summary['message']}", file=stream)
    for cause in summary.get("diagnosis", []):
        print(f"likely cause: {cause}", file=stream)
    for limit in summary.get("binding", []):
        print(f"at a limit: {limit}", file=stream)
    for label, key in (("initial guess", "initial_violations_by_stage"), ("final iterate", "violations_by_stage")):
        print(f"{label}: largest violation per stage (beyond tolerance)", file=stream)
        print(violation_table(summary[key], names, summary["tolerances"], units), file=stream)


def realism_lines(summary: dict) -> list[str]:
    """A converged plan's human figures in brief: the peak joint torques in N m/kg with their fraction of the
    body's strength, a warning naming every joint the plan drives beyond its strength (a motion no person could
    make) and how to ask for one within it, and how many realism figures lie outside their normative ranges
    (``summary`` is result.json's data: its ``realism``, ``converged`` and ``formulation``).  Printed by
    ``gaitzmp optimize``; nothing for a plan that did not converge."""
    figures = summary.get("realism") or {}
    if not summary.get("converged") or not figures:
        return []
    peaks, beyond = [], []
    for joint in TORQUE_JOINTS:
        f = figures.get(f"peak_torque_{joint}")
        if not f or f.get("value") is None:
            continue
        share = f.get("strength_fraction")
        peaks.append(f"{joint} {f['value']:.2f}" + (f" ({share:.2f})" if share is not None else ""))
        if share is not None and share > 1.0:
            beyond.append(f"{joint} {share:.2f} x")
    lines = ["peak torque N m/kg (x strength): " + ", ".join(peaks)] if peaks else []
    limit = float((summary.get("formulation") or {}).get("strength_limit") or 0.0)
    if beyond and limit > 0.0:
        lines.append("beyond the body model's strength: " + ", ".join(beyond) + f" (the scenario's strength_limit "
                     f"{limit:g} holds at the samples; a lower one keeps the instants between them within strength, "
                     "as pickup-250's 0.99)")
    elif beyond:
        lines.append("beyond the body model's strength: " + ", ".join(beyond) + " (a person of these strengths could "
                     "not make this motion; formulation: {strength_limit: 0.99} asks for a plan within them; see "
                     "Human realism in the docs)")
    ranged = [f for f in figures.values() if isinstance(f, dict) and f.get("outside") is not None]
    if ranged:
        lines.append(f"realism: {len(outside(figures))} of {len(ranged)} judged figures outside their normative ranges "
                     "(result.json \"realism\"; realism.png draws them)")
    return lines
