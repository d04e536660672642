#!/usr/bin/env bash
# Re-records the small bags in bags/ that the replay tests compare against, with the
# project's own commands (`bibo node ...` + `bibo bag record`, driven by each test's
# generator). Run it after a deliberate change of a node's behaviour, then look at the
# diff of bags/ and commit it with the change.
#   scripts/record-replay-bags.sh [test ...]   (default: every replay test)
set -euo pipefail
cd "$(dirname "$0")/.."
tests=("$@")
[ ${#tests[@]} -gt 0 ] || tests=(state_machine_replay ik_replay navigator_replay)
for t in "${tests[@]}"; do
  echo "== re-recording with $t"
  BIBO_REGENERATE_BAGS=1 nice -n 10 cargo test -q -p bibo --test "$t"
done
git status --short bags/
