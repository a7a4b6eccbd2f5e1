#!/bin/bash
# The fair comparison of docs/tuning.md: the MPC + backstepping and the cascaded PID tuned with the same budget, the
# same training scenarios and the same Monte Carlo samples, then flown on held-out scenarios of the suite with
# held-out seeds. Usage: tools/tune_fair.sh [BUDGET] [OUT]   (defaults: 150, results/tuning; about 2 minutes on two
# cores with the default budget: 1 min 56 s of wall time, 109 s of CPU, measured twice on the 2-core development
# machine with a compile running beside it, docs/tuning.md). Deterministic: every seed is fixed below.
set -euo pipefail
cd "$(dirname "$0")/.."
BUDGET=${1:-150}
OUT=${2:-results/tuning}
HELITRACK=${HELITRACK:-build/bin/helitrack}
mkdir -p "$OUT"

# Training: two gust scenarios (paper plant and full plant) and a figure eight; model error and gust strength drawn
# per sample (seed 1). The objective is normalised by the shipped cascaded PID (2 = as good as it).
TRAIN=(config/suite/paper_helix.yaml config/suite/full_wind_helix.yaml config/suite/lemniscate.yaml)
SCALES=(--scale vehicle.mass_kg=0.85:1.15 --scale vehicle.inertia_diag_kgm2=0.8:1.2
        --scale wind.gust.velocity_ned_mps=0.5:2)
COMMON=(--reference config/controllers/cascaded_pid.yaml --scenarios "${TRAIN[@]}" "${SCALES[@]}" --samples 3
        --budget "$BUDGET" --seed 1 --quiet)

"$HELITRACK" tune --controller config/controllers/mpc_backstepping_tuned.yaml "${COMMON[@]}" \
  --search outer.horizontal.input_weight=1:300:log --search 'outer.horizontal.state_weight[0,2]=1:100:log' \
  --search 'outer.horizontal.state_weight[1,3]=0.1:100:log' --search 'outer.height.state_weight[0]=10:1000:log' \
  --search outer.height.input_weight=0.0005:0.5:log --search inner.alpha=8:30 \
  --search disturbance_observer.bandwidth_radps=0.2:3:log --search 'inner.k_eta[0,1]=5:80:log' \
  --out "$OUT/tune_mpc"
"$HELITRACK" tune --controller config/controllers/cascaded_pid.yaml "${COMMON[@]}" \
  --search 'position_p[0,1]=0.3:3:log' --search 'position_p[2]=0.3:3:log' --search 'velocity_p[0,1]=1:10:log' \
  --search 'velocity_i[0,1]=0.05:4:log' --search 'attitude_p[0,1]=2:15:log' --search 'rate_p[0,1]=3:25:log' \
  --search 'velocity_p[2]=1:10:log' \
  --out "$OUT/tune_pid"
cp "$OUT/tune_mpc/tuned.yaml" "$OUT/mpc_backstepping_tuned_by_tune.yaml"
cp "$OUT/tune_pid/tuned.yaml" "$OUT/cascaded_pid_tuned_by_tune.yaml"
CONTROLLERS=("$OUT/mpc_backstepping_tuned_by_tune.yaml" "$OUT/cascaded_pid_tuned_by_tune.yaml"
             config/controllers/mpc_backstepping_tuned.yaml config/controllers/cascaded_pid.yaml)

# Held out: the suite's other scenarios, the same model-error ranges, seed 1001 (the training drew seed 1).
HELD_OUT=(fast_helix gust_3x orbit pirouette waypoint_square hover_turbulence offset_start)
for s in "${HELD_OUT[@]}"; do
  "$HELITRACK" robustness "config/suite/$s.yaml" "${SCALES[@]}" --samples 20 --seed 1001 \
    --controllers "${CONTROLLERS[@]}" --out "$OUT/held_out/$s" --quiet
done
"$HELITRACK" suite config/suite --controllers "${CONTROLLERS[@]}" --out "$OUT/suite" --quiet
for s in "${HELD_OUT[@]}"; do /usr/bin/python3 tools/plot_robustness.py "$OUT/held_out/$s" > /dev/null; done
/usr/bin/python3 tools/tuning_report.py "${HELD_OUT[@]/#/$OUT/held_out/}" | tee "$OUT/held_out.md"
