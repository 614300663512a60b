#!/usr/bin/env bash
# scripts/check-docs against planted problems in a throw-away tree: each must be named by
# file and line with exit 1, and the clean tree must pass. Usage: check_docs_test.sh SOURCE_DIR
set -euo pipefail
check="$1/scripts/check-docs"
root="$(mktemp -d)"
trap 'rm -rf "$root"' EXIT
mkdir -p "$root/docs"
printf '# Top\n\nSee [a](docs/a.md#part-two) and [b](docs/b.md).\n' > "$root/README.md"
printf '# A\n\n## Part two\n\nBack to [the top](../README.md).\n' > "$root/docs/a.md"
printf '# B\n\n[own anchor](#b)\n' > "$root/docs/b.md"
"$check" "$root" || { echo "check-docs failed on a clean tree"; exit 1; }
expect() {  # expect FILE:LINE PATTERN: check-docs exits 1 and prints that line
  set +e; out=$("$check" "$root" 2>&1); rc=$?; set -e
  [ "$rc" = 1 ] || { echo "exit $rc, expected 1, for $2:"; echo "$out"; exit 1; }
  echo "$out" | grep -q "^$1: .*$2" || { echo "no '$1: ...$2' in:"; echo "$out"; exit 1; }
}
cp "$root/docs/a.md" "$root/a.keep"
printf 'Fixed in issue 13.\n' >> "$root/docs/a.md"; expect docs/a.md:6 "issue number"
cp "$root/a.keep" "$root/docs/a.md"
printf 'As in #13.\n' >> "$root/docs/a.md"; expect docs/a.md:6 "issue number"
cp "$root/a.keep" "$root/docs/a.md"
printf 'Data: ../shared/peers/x.csv\n' >> "$root/docs/a.md"; expect docs/a.md:6 "../shared"
cp "$root/a.keep" "$root/docs/a.md"
printf '[gone](c.md)\n' >> "$root/docs/a.md"; expect docs/a.md:6 "missing file: c.md"
cp "$root/a.keep" "$root/docs/a.md"
printf '[gone](b.md#nowhere)\n' >> "$root/docs/a.md"; expect docs/a.md:6 "missing anchor: b.md#nowhere"
cp "$root/a.keep" "$root/docs/a.md"
head -c 20001 /dev/zero | tr '\0' 'x' >> "$root/docs/a.md"; expect docs/a.md:1 "over the 20000"
cp "$root/a.keep" "$root/docs/a.md"
head -c 15001 /dev/zero | tr '\0' 'x' >> "$root/README.md"; expect README.md:1 "over the 15000"
echo "check_docs_test: ok"
