#!/usr/bin/env bash
# The paper's full protocols on both physics engines (see docs/results.md). Resumable:
# rerun to finish.
#   scripts/reproduce_paper.sh [OUT]     (default OUT=out/repro; needs `make setup`)
#   PHYSICS="ode" scripts/reproduce_paper.sh    (one engine; default: "ode mujoco")
set -euo pipefail
# BACKEND=ray [RAY_ADDRESS=...] runs every sweep on Ray (docs/ray.md); default: local
EXTRA=()
if [ "${BACKEND:-local}" = ray ]; then EXTRA=(--backend ray ${RAY_ADDRESS:+--address "$RAY_ADDRESS"}); fi
cd "$(dirname "$0")/.."
source ros_ws/activate
OUT=${1:-out/repro}
W=${WORKERS:-2}
for physics in ${PHYSICS:-ode mujoco}; do
    run() { python -m gso_experiments sweep "$@" --physics "$physics" --workers "$W" "${EXTRA[@]}"; }
    # Fig. 6: TwoWheeled, cluttered arena, cross-motor teaching, 5 runs x 20 min per gamma
    run twowheeled_cross_motor --gammas 0 0.001 0.01 0.03 0.1 0.3 1 --seeds 5 \
        --out "$OUT/$physics/fig6"
    # Fig. 4c: TwoWheeled, motor teaching of a sine (the paper's Fig. 4c: "five experiments
    # each 5 min long"), 5 runs x 5 min per gamma; the sine + square-wave schedule of Fig.
    # 4a/b the same way, as fig4ab
    run twowheeled_motor_teaching_sine --gammas 0.001 0.003 0.01 0.03 0.1 0.3 1 3 --seeds 5 \
        --out "$OUT/$physics/fig4c"
    run twowheeled_motor_teaching --gammas 0.001 0.003 0.01 0.03 0.1 0.3 1 3 --seeds 5 \
        --out "$OUT/$physics/fig4ab"
    # Martius, Herrmann & Der 2007: SPHERICAL, reward = speed, spin, and (ours) rolling about
    # axis 1, the 2007 protocol, 10 runs x 30 min per gamma, the reward from the first step;
    # each gamma > 0 with its control runs (unrewarded, eps_C x the mean reward factor)
    for reward in speed spin axis; do
        run "spherical_reward_$reward" --gammas 0 0.3 0.6 0.99 --seeds 10 \
            --out "$OUT/$physics/reward_$reward"
    done
    # Fig. 5: SPHERICAL, distal teaching, 20 runs x 60 min per gamma (first 10 min unguided)
    run spherical_distal --gammas 0 0.001 0.003 0.01 0.03 0.1 0.3 1 3 --seeds 20 \
        --out "$OUT/$physics/fig5"
done
