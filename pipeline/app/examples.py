"""The examples that end ``gaitzmp --help`` and each ``gaitzmp COMMAND --help`` (the documentation's commands page
has them at length)."""

from __future__ import annotations

import argparse

#: Help text laid out as written: the examples keep their columns.
RAW = argparse.RawDescriptionHelpFormatter


def command_parser(sub, name: str, summary: str) -> argparse.ArgumentParser:
    """A subcommand's parser (``sub``: argparse's subparsers), its help ending with its ``EXAMPLES``."""
    return sub.add_parser(name, help=summary, epilog=EXAMPLES[name], formatter_class=RAW)


#: Examples per command; "" is the top level.
EXAMPLES = {
    "": """examples:
  gaitzmp scenarios                        list the built-in scenarios and the shipped examples
  gaitzmp run walk -o runs/walk            optimize the walk, validate it in MuJoCo, draw its report
  gaitzmp optimize my-push.yaml --quiet    optimize a scenario file of your own
  gaitzmp COMMAND --help                   the options and examples of one command

exit status: 0 converged (and every check passed), 2 bad input, 3 not converged or a check failed,
130 interrupted (the best point so far is kept)""",
    "model": """examples:
  gaitzmp model walk -o walk.xml           the MJCF of the walk's body and ground
  gaitzmp model --mass 60 --height 1.6 -o small.xml
  python -m mujoco.viewer --mjcf walk.xml  open it in MuJoCo's viewer""",
    "scenarios": """examples:
  gaitzmp scenarios
  gaitzmp optimize push-250                a built-in, by its name""",
    "optimize": """examples:
  gaitzmp optimize walk -o runs/walk
  gaitzmp optimize models/examples/push-250-handle.yaml --backend scipy-slsqp
  gaitzmp optimize my-task.yaml --check-gradients --verbose""",
    "validate": """examples:
  gaitzmp validate runs/walk
  gaitzmp validate runs/walk --threshold cop_zmp_rms_m=0.03""",
    "report": """examples:
  gaitzmp report runs/walk                 figures and report.html in runs/walk
  gaitzmp report runs/walk --frames overlay""",
    "render": """examples:
  gaitzmp render runs/walk -o walk.mp4
  gaitzmp render runs/walk -o walk.gif --source replay --width 320 --height 240 --fps 15""",
    "export": """examples:
  gaitzmp export runs/walk --format mot    runs/walk/motion.mot, gaitzmp's coordinate names
  gaitzmp export runs/walk --format mot --names opensim     runs/walk/motion_opensim.mot, OpenSim's names
  gaitzmp export runs/walk --format csv --rate 200 -o walk.csv""",
    "view": """examples:
  gaitzmp view runs/walk
  gaitzmp view runs/walk --speed 0.25      at a quarter of real time""",
    "run": """examples:
  gaitzmp run walk -o runs/walk            optimize, validate, report: one exit status
  gaitzmp run models/examples/push-250-handle.yaml
  gaitzmp run walk --body human15          on the body with toes, into runs/walk-human15""",
    "sweep": """examples:
  gaitzmp sweep models/sweeps/push-force.yaml -o runs/push-force
  gaitzmp sweep models/sweeps/slope.yaml --workers 2 --warm-start neighbour
  gaitzmp sweep models/sweeps/body.yaml --scheduler tcp://HOST:8786""",
}
