# Sourced by scripts/test.sh and scripts/check.sh: what a run cost, for `sphsym bench` to report.
# timing_start after setup; timing_record NAME STATUS at the end writes build/timings/NAME.json
# (wall seconds and the CPU seconds of every child process, from bash's own `times`).
_timing_file=$(mktemp)
trap 'rm -f "$_timing_file"' EXIT
_children_cpu() {  # `times` in this shell (a $(...) subshell would report its own children: none)
  times > "$_timing_file"
  awk 'NR == 2 { n = 0; for (i = 1; i <= 2; i++) { split($i, p, "m"); sub("s", "", p[2]); n += p[1] * 60 + p[2] } printf "%.2f", n }' "$_timing_file"
}
# The host's speed: the CPU seconds of the fixed workload sphsym bench times too (one definition).
_timing_loop='from sphsym.benchmarks.measure import host_loop_seconds; print(f"{host_loop_seconds():.3f}")'
timing_start() {
  _timing_wall=$(date +%s.%N)
  _children_cpu > "$_timing_file.cpu"; _timing_cpu=$(cat "$_timing_file.cpu")
}
timing_record() {
  local name=$1 status=$2 wall cpu
  wall=$(awk -v a="$_timing_wall" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }')
  _children_cpu > "$_timing_file.cpu"
  cpu=$(awk -v a="$_timing_cpu" -v b="$(cat "$_timing_file.cpu")" 'BEGIN { printf "%.1f", b - a }')
  rm -f "$_timing_file.cpu"
  # The host's speed just after the run: this machine's CPU seconds for one fixed workload swing about
  # 2x between its quiet and busy phases, so a wall time means little without it.
  local speed
  speed=$(.venv/bin/python -c "$_timing_loop" 2>/dev/null || echo null)
  mkdir -p build/timings
  printf '{"name": "%s", "wall_s": %s, "cpu_s": %s, "status": %s, "commit": "%s", "date": "%s", "load": "%s", "host_loop_s": %s}\n' \
    "$name" "$wall" "$cpu" "$status" "$(git rev-parse --short=12 HEAD 2>/dev/null || echo unknown)" \
    "$(date -u +%Y-%m-%dT%H:%M:%SZ)" "$(cut -d' ' -f1-3 /proc/loadavg 2>/dev/null)" "$speed" > "build/timings/$name.json"
  echo "$name: ${wall} s wall, ${cpu} s CPU, host loop ${speed} s CPU (build/timings/$name.json)" >&2
}
