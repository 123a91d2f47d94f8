"""``servonet-evaluate``: closed-loop evaluation in sim (Hydra app over ``conf/evaluate.yaml``).

Examples::

    servonet-evaluate policy.coarse=runs/demo/policies/coarse policy.refine=runs/demo/policies/refine out=runs/eval
    servonet-evaluate ... baseline=all scenario=all episodes=20
    servonet-evaluate ... scenario=start_y episodes=200 seed=123
    servonet-evaluate ... placements=my_test_set.csv
    servonet-evaluate ... workers=4                      # episodes in 4 processes (sim): the same report
    servonet-evaluate ... ray.address=auto workers=16    # on a Ray cluster
"""

import sys
from pathlib import Path

from omegaconf import DictConfig

from servonet.cli.app import hydra_app


@hydra_app("evaluate")
def main(cfg: DictConfig) -> float:
    """Runs the evaluation, prints the summary table; returns the primary baseline's success rate."""
    from servonet.evaluation import evaluate, report_markdown

    report = evaluate(cfg, command=" ".join(["servonet-evaluate", *sys.argv[1:]]))
    print(report_markdown(report))
    print(
        f"report: {Path(cfg.out) / 'report.json'}  plots: {', '.join(str(Path(cfg.out) / p) for p in report['plots'])}"
    )
    run_id = Path(cfg.out) / "mlflow_run_id.txt"
    if run_id.is_file():
        print(f"MLflow run {run_id.read_text().strip()} in {cfg.mlflow.tracking_uri}")
    return float(report["success_rate"])


if __name__ == "__main__":
    main()
