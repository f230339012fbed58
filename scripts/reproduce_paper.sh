#!/usr/bin/env bash
# The paper's full protocols (see docs/results.md). Resumable: rerun to finish.
#   scripts/reproduce_paper.sh [OUT]     (default OUT=out/repro; needs `make setup`)
set -euo pipefail
# BACKEND=ray [RAY_ADDRESS=...] runs every sweep on Ray (docs/ray.md); default: local
EXTRA=()
if [ "${BACKEND:-local}" = ray ]; then EXTRA=(--backend ray ${RAY_ADDRESS:+--address "$RAY_ADDRESS"}); fi
cd "$(dirname "$0")/.."
source ros_ws/activate
OUT=${1:-out/repro}
W=${WORKERS:-2}
# Fig. 6: TwoWheeled, cluttered arena, cross-motor teaching, 5 runs x 20 min per gamma
python -m gso_experiments sweep twowheeled_cross_motor --gammas 0 0.001 0.01 0.03 0.1 0.3 1 \
    --seeds 5 --workers "$W" "${EXTRA[@]}" --out "$OUT/fig6"
# Fig. 6 analysis (not the paper's protocol): the same density of obstacles in a 20 m arena
python -m gso_experiments sweep params/variants/twowheeled_cross_motor_arena20.yaml \
    --gammas 0 0.001 0.01 0.03 0.1 0.3 1 --seeds 5 --workers "$W" "${EXTRA[@]}" --out "$OUT/fig6_arena20"
python -m gso_experiments sweep params/variants/twowheeled_cross_motor_open.yaml \
    --gammas 0 0.001 0.01 0.03 0.1 0.3 1 --seeds 5 --workers "$W" "${EXTRA[@]}" --out "$OUT/fig6_open"
# Fig. 4c: TwoWheeled, motor teaching, 5 runs x 5 min per gamma
python -m gso_experiments sweep twowheeled_motor_teaching \
    --gammas 0.001 0.003 0.01 0.03 0.1 0.3 1 3 --seeds 5 --workers "$W" "${EXTRA[@]}" --out "$OUT/fig4c"
# Fig. 5: SPHERICAL, distal teaching, 20 runs x 60 min per gamma (first 10 min unguided)
python -m gso_experiments sweep spherical_distal --gammas 0 0.001 0.003 0.01 0.03 0.1 0.3 1 3 \
    --seeds 20 --workers "$W" "${EXTRA[@]}" --out "$OUT/fig5"
# Fig. 4c variant: sine target only (separates the cost of the square-wave reversals)
python -m gso_experiments sweep params/variants/twowheeled_motor_teaching_sine.yaml \
    --gammas 0.001 0.003 0.01 0.03 0.1 0.3 1 3 --seeds 5 --workers "$W" "${EXTRA[@]}" --out "$OUT/fig4c_sine"
# Martius, Herrmann & Der 2007: SPHERICAL, reward = speed and reward = spin, 10 runs x 30 min
# per gamma, guidance from minute 5, measured from minute 5
for reward in speed spin; do
    python -m gso_experiments sweep "spherical_reward_$reward" --gammas 0 0.3 0.6 0.99 \
        --seeds 10 --workers "$W" "${EXTRA[@]}" --out "$OUT/reward_$reward"
done
