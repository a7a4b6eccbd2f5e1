#!/usr/bin/env bash
# Reproduces every number and figure of docs/paper-reproduction.md (after `make build`).
# Usage: tools/reproduce_paper.sh [OUT_DIR]   (default results/reproduction)
set -euo pipefail
cd "$(dirname "$0")/.."
bin=build/bin/helitrack
py=/usr/bin/python3
out=${1:-results/reproduction}
$bin run config/paper_helix.yaml --out "$out/paper" --quiet
$bin run config/paper_helix.yaml --set plant.fidelity=full --out "$out/full" --quiet
for dt in 0.02 0.05 0.1 0.2; do
  $bin run config/paper_helix.yaml --set controller.outer.sample_time_s=$dt --out "$out/dt_$dt" --quiet
done
$py tools/plot_run.py "$out/paper" > /dev/null
$py tools/plot_run.py "$out/full" > /dev/null
echo "## Paper scenario, paper and full plant"
$py tools/metrics_table.py --label plant.fidelity "$out/paper" "$out/full"
echo
echo "## Delta t sweep (paper plant)"
$py tools/metrics_table.py --label controller.outer.sample_time_s "$out"/dt_0.02 "$out"/dt_0.05 "$out"/dt_0.1 "$out"/dt_0.2
echo
echo "figures: $out/paper/fig*.png, $out/full/fig*.png"
