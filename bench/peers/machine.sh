#!/usr/bin/env bash
# Prints a one-paragraph Markdown description of this machine (CPU, cores, RAM,
# the disk holding DIR, OS, kernel). Used by bench/peers/run.sh and bench/make_results.sh.
#   bench/peers/machine.sh [DIR]
set -euo pipefail
dir="${1:-.}"
cpu="$(lscpu | awk -F: '/Model name/ {gsub(/^ +/, "", $2); print $2; exit}')"
disk="$(df -PT "$dir" | awk 'NR==2 {printf "%s (%s), %.0f GiB, %.0f GiB free", $1, $2, $3/1048576, $5/1048576}')"
dev="$(df -P "$dir" | awk 'NR==2 {print $1}' | sed 's|/dev/||; s|p\?[0-9]*$||')"
rot="$(cat "/sys/block/$dev/queue/rotational" 2>/dev/null || echo '?')"
os="$(. /etc/os-release && echo "$PRETTY_NAME")"
echo "Machine: $cpu, $(nproc) cores ($(lscpu | awk -F: '/^Thread\(s\) per core/ {gsub(/ /, "", $2); print $2}') thread(s) per core), $(awk '/MemTotal/ {printf "%.1f GiB", $2/1048576}' /proc/meminfo) RAM,"
echo "disk $disk (kernel's rotational flag: $rot), $os, kernel $(uname -r)."
