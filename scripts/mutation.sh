#!/usr/bin/env bash
# Mutation testing of the core modules with mutmut (configured in pyproject.toml's
# [tool.mutmut]; docs/testing.md explains the score and every survivor).
#
#   bash scripts/mutation.sh [REPORT [PATTERN...]]   # default REPORT: mutation-report.txt
#
# PATTERNs (mutmut's mutant names, with * wildcards, e.g. 'pipeline.grounding.*') limit the
# run to some of the configured modules; without them every configured module is mutated.
# mutmut rewrites the modules it mutates, so this runs in a temporary clone of HEAD, never
# in the work tree; commit first. It uses this checkout's .venv (bash scripts/setup.sh).
# Set MUTMUT_CHILDREN to the number of parallel workers (default: the number of cores).
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
report="$(realpath -m "${1:-mutation-report.txt}")"
shift || true
python="$here/.venv/bin/python"
mutmut="$here/.venv/bin/mutmut"
[ -x "$mutmut" ] || { echo "mutmut is missing: run bash scripts/setup.sh" >&2; exit 1; }
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
git -C "$here" clone -q --no-hardlinks "$here" "$work/kejia"
cd "$work/kejia"
# the clone's packages shadow the editable install: python puts the working directory first
"$python" -c 'import pipeline, sys; sys.exit(not pipeline.__file__.startswith("'"$work"'"))' || {
  echo "the clone's packages do not shadow the installed ones" >&2; exit 1; }
children="${MUTMUT_CHILDREN:-$(nproc)}"
start=$(date +%s)
"$mutmut" run --max-children "$children" "$@" >"$work/run.log" 2>&1 || {
  tail -n 30 "$work/run.log" >&2; exit 1; }
"$mutmut" results --all true >"$work/results.txt" 2>&1 || true
"$python" - "$work/results.txt" "$report" "$(( $(date +%s) - start ))" <<'EOF'
import collections, re, sys
results, out, seconds = sys.argv[1], sys.argv[2], int(sys.argv[3])
status: dict[str, str] = {}
for line in open(results, encoding="utf-8"):
    m = re.match(r"\s*(\S+__mutmut_\d+): (.+)$", line)
    if m:
        status[m.group(1)] = m.group(2).strip()
per_module: dict[str, collections.Counter[str]] = collections.defaultdict(collections.Counter)
for name, st in status.items():
    module = name.split(".x_")[0] if ".x_" in name else name.rsplit(".", 1)[0]
    per_module[module][st] += 1
lines = [f"mutation testing: {len(status)} mutants in {seconds} s", ""]
lines.append(f"{'module':45} {'mutants':>8} {'killed':>7} {'survived':>9} {'timeout':>8} "
             f"{'other':>6} {'score':>6}")
for module in sorted(per_module):
    c = per_module[module]
    n = sum(c.values())
    killed, survived, timeout = c["killed"], c["survived"], c["timeout"]
    other = n - killed - survived - timeout
    score = (killed + timeout) / max(1, n - other)
    lines.append(f"{module:45} {n:8d} {killed:7d} {survived:9d} {timeout:8d} {other:6d} "
                 f"{score:6.1%}")
lines += ["", "survivors:"]
lines += [f"  {name}" for name, st in sorted(status.items()) if st == "survived"]
open(out, "w", encoding="utf-8").write("\n".join(lines) + "\n")
print("\n".join(lines[: len(per_module) + 3]))
print(f"report: {out}")
EOF
