#!/usr/bin/env bash
# Every module includes only the modules it may depend on (ARCHITECTURE.md's
# table): each source file's `#include "rowpilot/<module>/..."` lines are
# checked against its folder's list. Exits 1 naming each include that breaks it.
set -euo pipefail
cd "$(dirname "$0")/.."

# folder -> the include prefixes (rowpilot/<prefix>/) its code may use: the
# rows of ARCHITECTURE.md's "Modules" table, first column the folder, last
# column the modules in backquotes.
declare -A allowed=()
while IFS='|' read -r folder modules; do
  allowed[$folder]=$modules
done < <(awk -F'|' '
  /^## / { in_table = ($0 == "## Modules") }
  in_table && $2 ~ /^ `[a-z_\/]+\/` $/ {
    folder = $2; gsub(/[ `]/, "", folder); sub(/\/$/, "", folder)
    modules = $(NF - 1); gsub(/`/, "", modules); gsub(/^ +| +$/, "", modules)
    print folder "|" modules
  }' ARCHITECTURE.md)
if [[ ${#allowed[@]} == 0 ]]; then
  echo "check_layers: ARCHITECTURE.md has no \"## Modules\" table to check against" >&2
  exit 1
fi

status=0
# Longest folder first, so link/protocol is matched before link.
for folder in $(printf '%s\n' "${!allowed[@]}" | awk '{ print length, $0 }' | sort -rn | cut -d' ' -f2); do
  [[ -d $folder ]] || { echo "check_layers: no folder $folder" >&2; status=1; continue; }
  while IFS= read -r file; do
    # Files of a nested folder with its own entry are checked by that entry.
    owner=$folder
    for other in "${!allowed[@]}"; do
      if [[ $other != "$folder" && $other == "$folder"/* && $file == "$other"/* ]]; then owner=$other; fi
    done
    [[ $owner == "$folder" ]] || continue
    while IFS= read -r line; do
      target=${line#*\"rowpilot/}
      ok=0
      for prefix in ${allowed[$folder]}; do
        if [[ $target == "$prefix"/* ]]; then ok=1; fi
      done
      # rowpilot/link/protocol is a part of link: a module allowed link may use it.
      if [[ $ok == 0 && $target == link/protocol/* && " ${allowed[$folder]} " == *" link "* ]]; then ok=1; fi
      if [[ $ok == 0 ]]; then
        echo "$file: $line: $folder may not depend on rowpilot/${target%%/*}" >&2
        status=1
      fi
    done < <(grep -o '#include "rowpilot/[^"]*"' "$file" || true)
  done < <(find "$folder" -name '*.hpp' -o -name '*.cpp' -o -name '*.h' | sort)
done
if [[ $status == 0 ]]; then echo "check_layers: every #include follows ARCHITECTURE.md's layers"; fi
exit $status
