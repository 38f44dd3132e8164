#!/usr/bin/env bash
# Process start (issue 12 §4): the median wall time of whole processes, spawn to exit, of
#   a C hello-world (built here with the system cc), `boostdesign --version`, `--help`,
#   `simulate --help` (no LMI solved: the solver module is not loaded) and
#   `synth configs/paper.json --no-validate` (which loads it),
# and the ratio --version / hello-world, of the medians and of the minima (the minimum is the
# figure least disturbed by load from elsewhere). The runs are interleaved (one of each in turn)
# so that such load falls on all of them alike.
# Usage: bench/process_start.sh [runs (default 50)] [path/to/boostdesign (default build/boostdesign)]
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
runs=${1:-50}
exe=${2:-"$here/build/boostdesign"}
[[ -x "$exe" ]] || { echo "process_start.sh: no executable $exe (build first: scripts/setup.sh)" >&2; exit 2; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

cat > "$tmp/hello.c" <<'C'
#include <stdio.h>
int main(void) { puts("hello, world"); return 0; }
C
# The timer: posix_spawn + waitpid per run, CLOCK_MONOTONIC, output to /dev/null. Arguments:
# runs, then the commands, each a NUL-free string split at '\x1f'.
cat > "$tmp/timer.c" <<'C'
#define _POSIX_C_SOURCE 200809L
#include <fcntl.h>
#include <spawn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>
extern char** environ;
static int cmp(const void* a, const void* b) {
  const double x = *(const double*)a, y = *(const double*)b;
  return (x > y) - (x < y);
}
int main(int argc, char** argv) {
  const int runs = atoi(argv[1]), ncmd = argc - 2;
  char*** cmds = calloc((size_t)ncmd, sizeof *cmds);
  double* t = calloc((size_t)ncmd * (size_t)runs, sizeof *t);
  for (int c = 0; c < ncmd; ++c) {
    cmds[c] = calloc(64, sizeof(char*));
    int k = 0;
    for (char* tok = strtok(argv[2 + c], "\x1f"); tok && k < 63; tok = strtok(NULL, "\x1f")) cmds[c][k++] = tok;
  }
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 2, "/dev/null", O_WRONLY, 0);
  for (int r = -1; r < runs; ++r) {  /* r = -1: one warm-up round, not counted */
    for (int c = 0; c < ncmd; ++c) {
      struct timespec a, b;
      pid_t pid;
      int status = 0;
      clock_gettime(CLOCK_MONOTONIC, &a);
      if (posix_spawn(&pid, cmds[c][0], &fa, NULL, cmds[c], environ) != 0) { perror(cmds[c][0]); return 2; }
      waitpid(pid, &status, 0);
      clock_gettime(CLOCK_MONOTONIC, &b);
      if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) { fprintf(stderr, "%s failed\n", cmds[c][0]); return 2; }
      if (r >= 0) t[(size_t)c * (size_t)runs + (size_t)r] = (double)(b.tv_sec - a.tv_sec) * 1e3 + (double)(b.tv_nsec - a.tv_nsec) * 1e-6;
    }
  }
  for (int c = 0; c < ncmd; ++c) {
    qsort(t + (size_t)c * (size_t)runs, (size_t)runs, sizeof *t, cmp);
    const double* s = t + (size_t)c * (size_t)runs;
    printf("%.3f %.3f\n", runs % 2 ? s[runs / 2] : 0.5 * (s[runs / 2 - 1] + s[runs / 2]), s[0]);
  }
  return 0;
}
C
cc -O2 -o "$tmp/hello" "$tmp/hello.c"
cc -O2 -o "$tmp/timer" "$tmp/timer.c"

US=$'\x1f'
labels=("C hello-world" "boostdesign --version" "boostdesign --help" "boostdesign simulate --help"
        "boostdesign synth configs/paper.json --no-validate")
mapfile -t ms < <("$tmp/timer" "$runs" "$tmp/hello" "$exe${US}--version" "$exe${US}--help" \
  "$exe${US}simulate${US}--help" "$exe${US}synth${US}$here/configs/paper.json${US}--no-validate${US}-o${US}$tmp/out")
echo "process start, $runs runs each (interleaved), $(basename "$exe") = $exe; load average $(cut -d' ' -f1 /proc/loadavg)"
printf '%10s  %10s\n' "median" "min"
for i in "${!labels[@]}"; do
  read -r med min <<< "${ms[$i]}"
  printf '%7s ms  %7s ms  %s\n' "$med" "$min" "${labels[$i]}"
done
read -r hello_med hello_min <<< "${ms[0]}"
read -r version_med version_min <<< "${ms[1]}"
awk -v vm="$version_med" -v hm="$hello_med" -v vn="$version_min" -v hn="$hello_min" \
  'BEGIN { printf "%10.2f  %10.2f     ratio --version / hello-world (target <= 2)\n", vm / hm, vn / hn }'
