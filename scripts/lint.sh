#!/usr/bin/env bash
# Format and lint checks (CONTRIBUTING.md, "Format and lint"):
#   format  clang-format-14 (.clang-format) over every C and C++ file git
#           tracks; fails naming each file that is not formatted.
#   tidy    clang-tidy-14 (.clang-tidy) over the lines changed since a base
#           commit: each changed .cpp is analysed with build/ci's compile
#           commands, and only diagnostics on changed lines (of it or of a
#           changed header) count. The base is $ROWPILOT_LINT_BASE, by
#           default the commit before HEAD; "all" analyses every line of
#           every source (slow: about 20 s per file).
# Usage: scripts/lint.sh [format|tidy]... (both when none is given).
# Exit status 1 when a check fails.
set -euo pipefail
cd "$(dirname "$0")/.."

format() {
  local bad=()
  while IFS= read -r file; do
    clang-format-14 --dry-run --Werror "$file" >/dev/null 2>&1 || bad+=("$file")
  done < <(git ls-files '*.cpp' '*.hpp' '*.h' '*.c' '*.ino')
  if ((${#bad[@]})); then
    echo "lint: not formatted as .clang-format says (clang-format-14 -i FILE fixes it):" >&2
    printf '  %s\n' "${bad[@]}" >&2
    return 1
  fi
  echo "lint: every C/C++ file is formatted"
}

tidy() {
  local db=build/ci/compile_commands.json base=${ROWPILOT_LINT_BASE:-HEAD~1}
  [[ -f $db ]] || { echo "lint: no $db (configure the ci preset first)" >&2; return 1; }
  if [[ $base != all ]] && ! git rev-parse -q --verify "$base^{commit}" >/dev/null; then
    echo "lint: no base commit $base: nothing to compare with, tidy skipped"
    return 0
  fi
  # One line per source to analyse: the file, then its -line-filter JSON.
  local jobs
  jobs=$(/usr/bin/python3 - "$base" "$db" <<'EOF'
import json, os, re, subprocess, sys
base, db = sys.argv[1], sys.argv[2]
sources = {os.path.relpath(e["file"]) for e in json.load(open(db))}
if base == "all":
    for f in sorted(s for s in sources if not s.startswith("build/")):
        print(f + "\t")
    sys.exit(0)
# -w: a change of layout alone (a reformatting) is not a change to analyse.
diff = subprocess.run(["git", "diff", "-U0", "-w", "--no-color", base, "HEAD", "--", "*.cpp", "*.hpp", "*.h"],
                      capture_output=True, text=True, check=True).stdout
lines, name = {}, None
for line in diff.splitlines():
    if line.startswith("+++ "):
        name = None if line == "+++ /dev/null" else line[6:]
    elif line.startswith("@@") and name:
        m = re.match(r"@@ -\S+ \+(\d+)(?:,(\d+))? @@", line)
        start, count = int(m.group(1)), int(m.group(2) or 1)
        if count:
            lines.setdefault(name, []).append([start, start + count - 1])
headers = [{"name": os.path.abspath(n), "lines": r} for n, r in lines.items() if not n.endswith(".cpp")]
for name, ranges in sorted(lines.items()):
    if name.endswith(".cpp") and name in sources:
        print(name + "\t" + json.dumps([{"name": os.path.abspath(name), "lines": ranges}] + headers, separators=(",", ":")))
EOF
)
  if [[ -z $jobs ]]; then
    echo "lint: no C++ source changed since $base"
    return 0
  fi
  local status=0 file filter
  while IFS=$'\t' read -r file filter; do
    echo "lint: clang-tidy $file"
    if [[ -n $filter ]]; then
      clang-tidy-14 -p build/ci --quiet --extra-arg=-w "-line-filter=$filter" "$file" 2>/dev/null || status=1
    else
      clang-tidy-14 -p build/ci --quiet --extra-arg=-w "$file" 2>/dev/null || status=1
    fi
  done <<<"$jobs"
  ((status == 0)) && echo "lint: clang-tidy found nothing on the lines changed since $base"
  return $status
}

checks=("$@")
((${#checks[@]})) || checks=(format tidy)
status=0
for check in "${checks[@]}"; do
  case $check in
    format | tidy) "$check" || status=1 ;;
    *) echo "lint: unknown check '$check' (format or tidy)" >&2; exit 2 ;;
  esac
done
exit $status
