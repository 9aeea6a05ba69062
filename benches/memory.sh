#!/usr/bin/env bash
# Peak memory (maximum resident set size) and wall time of the release
# `iemd denoise` on a long 3-axis log, measured by /usr/bin/time -v.
#
#   benches/memory.sh                 # 1e7 samples x 3 axes (9.26 h at 300 Hz)
#   benches/memory.sh 1000000         # another length (samples per axis)
#   SCHEME=ar benches/memory.sh ...   # another scheme (default iemd)
#
# The log is simulated (swing profile, imu-200a error model, 300 Hz) into a
# temporary directory, about 20 bytes per value on disk. The target is a peak
# under 2 GB for 1e7 x 3 (DESIGN.md). Reading, denoising and writing are
# measured together, as a user runs it; the simulation is timed separately.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

n=${1:-10000000}
scheme=${SCHEME:-iemd}
fs=300
duration=$(python3 -c "print($n / $fs)")

cargo build --release -p iemd-cli >&2
bin=target/release/iemd
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

report() { # label, time -v output
    local rss wall
    rss=$(awk -F': ' '/Maximum resident set size/ {print $2}' "$2")
    wall=$(awk -F': ' '/Elapsed \(wall clock\)/ {print $2}' "$2")
    printf '%-28s peak RSS %8.1f MiB   wall %s\n' "$1" "$(python3 -c "print($rss / 1024)")" "$wall"
}

/usr/bin/time -v -o "$tmp/sim.time" "$bin" simulate --profile swing --preset imu-200a \
    --duration "$duration" --fs "$fs" --axes 3 --seed 1 -o "$tmp/log.csv"
echo "samples per axis: $n (3 axes, $fs Hz), CSV $(du -m "$tmp/log.csv" | cut -f1) MiB, scheme $scheme"
report "simulate (not the target)" "$tmp/sim.time"
header=$(head -1 "$tmp/log.csv")
cols=$(echo "$header" | tr ',' '\n' | grep -v -i '^time\|^t$' | grep -i gyro | head -3 | paste -sd,)
[ -n "$cols" ] || cols=2,3,4
/usr/bin/time -v -o "$tmp/denoise.time" "$bin" denoise "$tmp/log.csv" --columns "$cols" \
    --scheme "$scheme" -o "$tmp/out.csv" --json "$tmp/report.json"
report "denoise (read+denoise+write)" "$tmp/denoise.time"
python3 - "$tmp/report.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
print(f"denoise step alone (elapsed_s in the report): {r['elapsed_s']:.1f} s")
for a in r["axes"]:
    rep = a["report"]
    print(f"  {a['column']}: n_imfs {rep['n_imfs']}, chosen {rep.get('chosen')}")
PY
