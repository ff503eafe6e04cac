#!/usr/bin/env bash
# camnav check: exit codes and output on the demo building and on broken files.
set -uo pipefail
camnav=$1
src=$2
fail=0
export CAM_USER=viewer CAM_PASS=secret  # the test files take credentials from {CAM_USER}, {CAM_PASS}
pass=0
check() {  # name, expected exit, expected stdout fragment, args...
  local name=$1 want_rc=$2 want=$3; shift 3
  local out rc
  out=$("$camnav" "$@" 2>&1); rc=$?
  if [[ $rc -ne $want_rc ]] || ! grep -qF -- "$want" <<<"$out"; then
    echo "FAIL $name: exit $rc (want $want_rc), output:"; echo "$out" | head -20; fail=$((fail + 1))
  else
    pass=$((pass + 1))
  fi
}
check demo-ok 0 "ok: demo-office" check "$src/floorplans/demo/building.json"
check demo-json 0 '"ok": true' check --json "$src/floorplans/demo/building.json"
check bad-path 2 "error: /cameras/0/intrinsics/fx: must be > 0" \
  check "$src/tests/config/bad/27-camera-fx-negative.json"
check bad-json 2 '"path": "/links/0/to"' check --json "$src/tests/config/bad/21-link-dangling-to.json"
check not-json 2 "not valid JSON at line 1" check "$src/tests/config/bad/01-bad-json-trailing-comma.json"
check missing-file 2 "cannot read" check /nonexistent.json
check warning-still-ok 0 "warning: /links: the landmark graph is not connected" \
  check "$src/tests/config/bad/26-disconnected-graph.json"
check no-args 2 "" check
check unknown-command 2 "" frobnicate
check help 0 "check" --help
# Images whose size disagrees with their intrinsics, and unreadable ones, are refused (exit 2).
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
echo '{"width": 1280, "height": 720, "fx": 900, "fy": 900, "cx": 640, "cy": 360}' > "$tmp/k.json"
echo '{"width": 850, "height": 400, "fx": 600, "fy": 600, "cx": 425, "cy": 200}' > "$tmp/k-plan.json"
echo '{"width": 1280, "height": 720, "fx": -1, "fy": 900, "cx": 640, "cy": 360}' > "$tmp/bad-k.json"
plan="$src/floorplans/demo/l2.png"  # 850x400
check relpose-size 2 '"code":"SIZE_MISMATCH"' relpose --json --image1 "$plan" --intrinsics1 "$tmp/k.json" \
  --image2 "$plan" --intrinsics2 "$tmp/k.json"
check relpose-no-image 2 '"code":"BAD_IMAGE"' relpose --json --image1 /nonexistent.png \
  --intrinsics1 "$tmp/k.json" --image2 "$plan" --intrinsics2 "$tmp/k.json"
check relpose-bad-k 2 "/fx: must be > 0" relpose --image1 "$plan" --intrinsics1 "$tmp/bad-k.json" \
  --image2 "$plan" --intrinsics2 "$tmp/k.json"
check locate-size 2 '"code":"SIZE_MISMATCH"' locate --json --building "$src/floorplans/demo/building.json" \
  --phone-image "$plan" --phone-intrinsics "$tmp/k.json"
check locate-camera 2 '"code":"UNKNOWN_CAMERA"' locate --json \
  --building "$src/floorplans/demo/building.json" --phone-image "$plan" \
  --phone-intrinsics "$tmp/k-plan.json" --camera-image cam-nowhere="$plan"
check locate-method 2 '"code":"BAD_OPTION"' locate --json --method magic \
  --building "$src/floorplans/demo/building.json" --phone-image "$plan" --phone-intrinsics "$tmp/k.json"
check locate-gravity 2 'gravity must be about 9.8' locate --json --gravity 0,0.1,0 \
  --building "$src/floorplans/demo/building.json" --phone-image "$plan" --phone-intrinsics "$tmp/k.json"
check locate-gravity-count 2 'gravity' locate --json --gravity 0,9.8 \
  --building "$src/floorplans/demo/building.json" --phone-image "$plan" --phone-intrinsics "$tmp/k.json"
check locate-vocabulary 2 'cannot read' locate --json --vocabulary /nonexistent.voc \
  --building "$src/floorplans/demo/building.json" --phone-image "$plan" --phone-intrinsics "$tmp/k.json"
mkdir -p "$tmp/photos" && cp "$plan" "$tmp/photos/plan.png"
check vocabulary-train 0 'words' vocabulary --images "$tmp/photos" --out "$tmp/v.voc" \
  --branching 4 --levels 2
check vocabulary-use 2 'SIZE_MISMATCH' locate --json --vocabulary "$tmp/v.voc" \
  --building "$src/floorplans/demo/building.json" --phone-image "$plan" --phone-intrinsics "$tmp/k.json"
check vocabulary-empty 2 'too few descriptors' vocabulary --images "$tmp" --exclude k.json \
  --out "$tmp/w.voc"
check route-ok 0 'you arrive at Room 209' route --building "$src/floorplans/demo/building.json" \
  --from entrance --to "room 209"
check route-typo 0 '"action":"arrive"' route --json --building "$src/floorplans/demo/building.json" \
  --from "main entrence" --to "Meting room"
check route-unknown 2 'did you mean' route --building "$src/floorplans/demo/building.json" \
  --from entrance --to "swimming pool"
echo "$pass passed, $fail failed"
[[ $fail -eq 0 ]]
