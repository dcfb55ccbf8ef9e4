#!/bin/bash
# The sweep speed comparison of docs/physiology.md: `hemospice sweep` on the paper's five
# default sweeps (33 points) against the same points run one by one in ngspice 39.3.
#
#   bash golden/research/sweep_speed.sh [HEMOSPICE] [HEART] [STENOSIS_MODEL] [ROUNDS] [KEEP]
#
# defaults: target/release/hemospice elastance young-tsai 3, and a temporary directory. With
# KEEP, the outputs stay there: KEEP/hemospice/sweep.csv (the last round) and
# KEEP/ngspice.csv, for comparing the two simulators' numbers. Prints hemospice's own
# "sweep: N simulations on 2 thread(s) in S s" line per round, then ngspice's wall time on 2
# jobs (golden/research/ngspice_sweep.py). Run it on an otherwise idle machine.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
hemospice="${1:-target/release/hemospice}"
heart="${2:-elastance}"
model="${3:-young-tsai}"
rounds="${4:-3}"
if [ -n "${5:-}" ]; then
    out="$5"
    mkdir -p "$out"
else
    out="$(mktemp -d)"
    trap 'rm -rf "$out"' EXIT
fi
for i in $(seq "$rounds"); do
    "$hemospice" sweep --heart "$heart" --stenosis-model "$model" --jobs 2 \
        --out "$out/hemospice" 2>&1 >/dev/null | grep '^sweep:'
done
python3 "$here/ngspice_sweep.py" --hemospice "$hemospice" --heart "$heart" \
    --stenosis-model "$model" --jobs 2 --out "$out/ngspice.csv" | tail -1
