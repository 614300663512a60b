#!/usr/bin/env bash
# cmake --install into a temporary prefix, then checks what a user finds there:
# the LICENSE, the example configs and datasets under share/abical/, the bash
# completion, a man page per command, and that the installed abical calibrates
# the installed example. Usage: install_test.sh BUILD_DIR
set -euo pipefail
build="$1"
prefix="$(mktemp -d)"
trap 'rm -rf "$prefix"' EXIT
cmake --install "$build" --prefix "$prefix" >/dev/null
fail=0
need() { if [ ! -e "$prefix/$1" ]; then echo "missing: $1"; fail=1; fi; }
need share/doc/abical/LICENSE
need share/abical/configs/eight_position.yaml
need share/abical/datasets/abi_eight.csv
need share/bash-completion/completions/abical
need bin/abical
if grep -q '^HELP2MAN:FILEPATH=/' "$build/CMakeCache.txt"; then
  for c in "" -calibrate -design -simulate -montecarlo -report -compare -apply -export -check-split -registry -noise -run -instruments; do
    need "share/man/man1/abical$c.1"
  done
  grep -q 'turntable' "$prefix/share/man/man1/abical-calibrate.1" ||
    { echo "abical-calibrate.1 does not list --turntable"; fail=1; }
fi
[ "$fail" = 0 ] || exit 1
"$prefix/bin/abical" --version | grep -q '^abical [0-9]' || { echo "abical --version"; exit 1; }
"$prefix/bin/abical" calibrate --version | grep -q '^abical [0-9]' ||
  { echo "abical calibrate --version"; exit 1; }
cmp <("$prefix/bin/abical" help calibrate) <("$prefix/bin/abical" calibrate --help) ||
  { echo "abical help calibrate differs from abical calibrate --help"; exit 1; }
cd "$prefix"
bin/abical calibrate share/abical/configs/eight_position.yaml share/abical/datasets/abi_eight.csv \
  -o "$prefix/result.yaml" >/dev/null
grep -q '^K:' "$prefix/result.yaml" || grep -q 'K' "$prefix/result.yaml" ||
  { echo "no result written"; exit 1; }
# The completion script loads and completes a command name and a flag.
out=$(bash -c "PATH=$prefix/bin:\$PATH; source share/bash-completion/completions/abical;
  COMP_WORDS=(abical cal); COMP_CWORD=1; _abical; echo \${COMPREPLY[*]};
  COMP_WORDS=(abical calibrate --turn); COMP_CWORD=2; _abical; echo \${COMPREPLY[*]};
  COMP_WORDS=(abical calibrate --loss h); COMP_CWORD=3; _abical; echo \${COMPREPLY[*]}")
echo "$out" | grep -q '^calibrate$' || { echo "completion of 'cal': $out"; exit 1; }
echo "$out" | grep -q -- '--turntable' || { echo "completion of '--turn': $out"; exit 1; }
echo "$out" | grep -q '^huber$' || { echo "completion of '--loss h': $out"; exit 1; }
echo "install_test: ok"
