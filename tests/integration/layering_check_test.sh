#!/usr/bin/env bash
# The layering check must fail on a core/ file that includes JSON, SQLite or a higher layer.
set -euo pipefail
cmake_bin=$1
script=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
mkdir -p "$tmp/core/geometry" "$tmp/core/building"
printf 'geometry:\nbuilding:geometry\nother:\n' > "$tmp/layers.txt"
echo '#include "core/geometry/x.h"' > "$tmp/core/building/ok.cc"
"$cmake_bin" -DSOURCE_DIR="$tmp" -DLAYERS_FILE="$tmp/layers.txt" -P "$script" >/dev/null

expect_failure() {
  local file=$1 line=$2 what=$3
  echo "$line" > "$tmp/$file"
  if out=$("$cmake_bin" -DSOURCE_DIR="$tmp" -DLAYERS_FILE="$tmp/layers.txt" -P "$script" 2>&1); then
    echo "FAIL: $what was not caught"; exit 1
  fi
  grep -q "$file" <<<"$out" || { echo "FAIL: $what: message does not name $file"; exit 1; }
  rm "$tmp/$file"
  echo "caught: $what"
}
expect_failure core/geometry/a.cc '#include <nlohmann/json.hpp>' "JSON in core"
expect_failure core/geometry/b.h '#include <sqlite3.h>' "SQLite in core"
expect_failure core/geometry/c.cc '#include <boost/beast/http.hpp>' "Beast in core"
expect_failure core/building/d.cc '#include "server/http_router.h"' "server/ in core"
expect_failure core/geometry/e.cc '#include "core/building/building.h"' "a lower layer using a higher one"
mkdir -p "$tmp/core/stray"
expect_failure core/stray/f.cc '// nothing' "an undeclared layer folder"
echo "1 passed, 0 failed"
