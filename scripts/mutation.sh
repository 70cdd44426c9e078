#!/usr/bin/env bash
# Mutation testing of the core modules with mutmut (shared settings in pyproject.toml's
# [tool.mutmut]; docs/testing.md gives the score and accounts for every survivor).
#
#   bash scripts/mutation.sh [REPORT [GROUP[:PATTERN,...]...]]   # REPORT: mutation-report.txt
#
# The core modules are mutated one GROUP at a time, each against its own focused tests
# only (the table below): mutmut then maps each mutated function to the tests that call
# it (its stats run) and runs just those per mutant, so a mutant of grounding.py never
# waits for the language or recorder tests. GROUPs (names from the table) limit the run;
# without them every group runs, the language group last (others edit that code most).
# GROUP:PATTERN,... checks only the mutants named (mutmut's names, * wildcards), e.g. to
# re-check survivors: 'grounding:pipeline.grounding.x__is_forest__mutmut_6'.
# mutmut rewrites the modules it mutates, so this runs in a temporary clone of HEAD, never
# in the work tree; commit first. It uses this checkout's .venv (bash scripts/setup.sh).
# MUTMUT_CHILDREN: parallel workers (default 2); MUTATION_KEEP=DIR keeps the clone there
# (then `cd DIR/kejia && mutmut show NAME` with that group's mutants dir, see the report).
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
report="$(realpath -m "${1:-mutation-report.txt}")"
shift || true
python="$here/.venv/bin/python"
mutmut="$here/.venv/bin/mutmut"
[ -x "$mutmut" ] || { echo "mutmut is missing: run bash scripts/setup.sh" >&2; exit 1; }

# GROUP | modules to mutate | focused tests (globs, relative to the repository) |
# tests left out (node ids: they take seconds each and others kill the same mutants; they
# still run in the suite) | the functions that matter: mutant-name patterns to check
# (empty: all of the group's mutants). docs/testing.md says why each group's functions.
G=pipeline.grounding.xǁGrounderǁ S=recorder.scan.xǁ_Scannerǁ W=recorder.writer.xǁ
groups=(
  "grounding|pipeline/grounding.py|tests/pipeline/test_grounding*.py|\
tests/pipeline/test_grounding_fragment.py::test_generated_sentences_ground_like_the_rows|\
${G}_solve__* ${G}_extend__* pipeline.grounding.x__semijoin__* pipeline.grounding.x__is_forest__* \
${G}ground_relation__* ${G}objects_with__*"
  "scan|recorder/scan.py|tests/recorder/test_recover.py tests/recorder/test_scan*.py||\
${S}run__* ${S}cut_off__* ${S}plausible__* ${S}head__* ${S}valid_at__*"
  "writer|recorder/writer.py|tests/recorder/test_writer*.py|\
tests/recorder/test_writer.py::test_same_source_and_seed_give_a_byte_identical_file \
tests/recorder/test_writer.py::test_threads_do_not_change_the_bytes|\
${W}Recorderǁwrite__* ${W}Recorderǁ_full__* ${W}Recorderǁ_make_stats__* \
${W}Recorderǁ_dropped_snapshot__* ${W}_Writerǁ_stats_record__* ${W}_Writerǁfinish_file__* \
${W}_Writerǁ_maybe_split__*"
  "kb_format|pipeline/kb_format.py|tests/pipeline/test_kb_format*.py tests/pipeline/test_kb.py|\
tests/pipeline/test_kb_format.py::test_schema_and_loader_agree_on_damaged_documents \
tests/pipeline/test_kb_format.py::test_damaged_texts_load_or_fail_cleanly|\
pipeline.kb_format.x_kb_from_json_dict__* pipeline.kb_format.x__known__*"
  "validate|sim/validate.py|tests/sim/test_limits.py tests/sim/test_scene.py tests/sim/test_validate*.py|\
tests/sim/test_limits.py::test_kejia_record_reports_the_issue_cases|\
sim.validate.x__check_overlaps__* sim.validate.x__check_support__*"
  "relations|pipeline/perception/relations.py|tests/pipeline/perception/test_relations*.py||\
pipeline.perception.relations.x_spatial_relations__* \
pipeline.perception.relations.x__overlapping_pairs__* pipeline.perception.relations.x_relation_between__*"
  "logic|pipeline/language/variables.py pipeline/language/reduction.py|\
tests/pipeline/language/test_logic*.py|tests/pipeline/language/test_logic.py::test_print_parse_round_trip|"
)
wanted=()
declare -A only=()
for arg in "$@"; do
  wanted+=("${arg%%:*}")
  [ "$arg" = "${arg#*:}" ] || only["${arg%%:*}"]="${arg#*:}"
done
for want in "${wanted[@]}"; do
  printf '%s\n' "${groups[@]}" | cut -d'|' -f1 | grep -qx "$want" || {
    echo "unknown group $want (known: $(printf '%s\n' "${groups[@]}" | cut -d'|' -f1 | tr '\n' ' '))" >&2
    exit 2; }
done

if [ -n "${MUTATION_KEEP:-}" ]; then
  work="$(realpath -m "$MUTATION_KEEP")"; mkdir -p "$work"; rm -rf "$work/kejia"
else
  work="$(mktemp -d)"; trap 'rm -rf "$work"' EXIT
fi
git -C "$here" clone -q --no-hardlinks "$here" "$work/kejia"
cd "$work/kejia"
# the clone's packages shadow the editable install: python puts the working directory first
"$python" -c 'import pipeline, sys; sys.exit(not pipeline.__file__.startswith("'"$work"'"))' || {
  echo "the clone's packages do not shadow the installed ones" >&2; exit 1; }
children="${MUTMUT_CHILDREN:-2}"
cp pyproject.toml "$work/pyproject.base.toml"
start=$(date +%s)
: >"$work/results.jsonl"
for row in "${groups[@]}"; do
  IFS='|' read -r name modules tests deselect patterns <<<"$row"
  if [ "${#wanted[@]}" -gt 0 ] && ! printf '%s\n' "${wanted[@]}" | grep -qx "$name"; then
    continue
  fi
  [ -z "${only[$name]:-}" ] || patterns="${only[$name]//,/ }"
  # shellcheck disable=SC2086  # the globs are meant to expand
  files=$( (ls -1 $tests 2>/dev/null || true) | tr '\n' ' ')
  selection="$files$(for node in $deselect; do printf -- ' --deselect %s' "$node"; done)"
  # this group's modules and tests, in the clone's copy of [tool.mutmut]
  "$python" - "$work/pyproject.base.toml" pyproject.toml "mutants-$name" "$modules" "$selection" <<'EOF'
import json, re, sys
base, out, mutants_dir, modules, tests = sys.argv[1:]
text = open(base, encoding="utf-8").read()
def put(key: str, value: object) -> None:
    global text
    pattern = re.compile(rf"^{key} = (\[[^\]]*\]|\"[^\"]*\")", re.M | re.S)
    line = f"{key} = {json.dumps(value)}"
    text, n = pattern.subn(lambda _m: line, text)
    if n == 0:
        text = text.replace("[tool.mutmut]\n", f"[tool.mutmut]\n{line}\n", 1)
put("only_mutate", modules.split())
put("pytest_add_cli_args_test_selection", tests.split())
put("mutants_dir", mutants_dir)
open(out, "w", encoding="utf-8").write(text)
EOF
  t0=$(date +%s)
  set -f  # the patterns are mutmut's, not the shell's
  # shellcheck disable=SC2086
  "$mutmut" run --max-children "$children" $patterns >"$work/run-$name.log" 2>&1 || {
    echo "mutmut failed on group $name:" >&2; tail -n 30 "$work/run-$name.log" >&2; exit 1; }
  set +f
  seconds=$(( $(date +%s) - t0 ))
  echo "group $name: $seconds s" >&2
  # statuses and survivors' diffs, read while this group's configuration is in place
  "$python" - "mutants-$name" "$name" "$seconds" "$files" >>"$work/results.jsonl" <<'EOF'
import json, pathlib, sys
from mutmut.mutation.diff_apply import get_diff_for_mutant
from mutmut.stats import status_by_exit_code
mdir, group, seconds, tests = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4].split()
for meta in sorted(pathlib.Path(mdir).rglob("*.py.meta")):
    module = str(meta.relative_to(mdir))[: -len(".meta")]
    codes = json.loads(meta.read_text())["exit_code_by_key"]
    status = {k: status_by_exit_code[v] for k, v in codes.items()}
    diffs = {k: get_diff_for_mutant(k, path=module) for k, st in status.items()
             if st in ("survived", "no tests", "suspicious")}
    print(json.dumps({"group": group, "module": module, "seconds": seconds, "tests": tests,
                      "status": status, "diffs": diffs}))
EOF
done
cp "$work/pyproject.base.toml" pyproject.toml
"$python" - "$work/results.jsonl" "$report" "$(( $(date +%s) - start ))" <<'EOF'
import collections, json, sys
results, out, seconds = sys.argv[1], sys.argv[2], int(sys.argv[3])
rows = [json.loads(line) for line in open(results, encoding="utf-8")]
table = [f"mutation testing: {seconds} s in all", "",
         f"{'group':10} {'module':36} {'mutants':>7} {'killed':>7} {'survived':>8} "
         f"{'timeout':>7} {'no test':>7} {'other':>5} {'score':>6} {'seconds':>7}"]
details: list[str] = []
for r in rows:
    c = collections.Counter(r["status"].values())
    checked = sum(c.values()) - c["not checked"]
    killed, survived, timeout, notest = c["killed"], c["survived"], c["timeout"], c["no tests"]
    other = checked - killed - survived - timeout - notest
    score = (killed + timeout) / max(1, killed + timeout + survived + notest)
    table.append(f"{r['group']:10} {r['module']:36} {checked:7d} {killed:7d} {survived:8d} "
                 f"{timeout:7d} {notest:7d} {other:5d} {score:6.1%} {r['seconds']:7d}")
    details += ["", f"== {r['module']} (tests: {' '.join(r['tests'])})"]
    for name in sorted(r["diffs"]):
        details += [f"-- {name}: {r['status'][name]}", r["diffs"][name]]
notes = ["", "mutants: those checked (a name pattern may leave some unchecked); score = "
         "(killed + timeout) / (killed + timeout + survived + no test)"]
open(out, "w", encoding="utf-8").write("\n".join(table + notes + ["", "survivors:"] + details) + "\n")
print("\n".join(table + notes))
print(f"report: {out}")
EOF
