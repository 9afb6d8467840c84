#!/usr/bin/env bash
# The survey loop in one world (docs/survey.md, "Several worlds through the whole loop"):
# survey -> mosaic -> target -> instantiate -> intervention, in the default scenario with
# another seed, object pose and current.
#
#   scripts/survey_loop.sh NAME SEED NORTH EAST YAW "[CX, CY, 0.0]"
#   scripts/survey_loop.sh w4 4 13.0 -6.0 -1.2 "[0.05, 0.0, 0.0]"
#
# Writes target/survey-loop/NAME/ (the world's scenario, the survey's log, the mosaic, the
# target XML, the mission) and prints one line per stage with its exit code, the mosaic's
# registration, the target found and the intervention's outcome. With REUSE=1 a survey log
# already there is used again (the survey does not depend on the mosaic or the vision).
set -uo pipefail
cd "$(dirname "$0")/.."
if [ $# -ne 6 ]; then
  sed -n '2,12p' "$0" >&2
  exit 2
fi
name=$1 seed=$2 north=$3 east=$4 yaw=$5 current=$6
cargo build --release -q -p rauvi-cli || exit 2
cli=target/release/rauvi-cli
dir=target/survey-loop/$name
if [ "${REUSE:-0}" = 1 ] && [ -s "$dir/survey.mcap" ]; then
  reuse=1
else
  reuse=0
  rm -rf "$dir" && mkdir -p "$dir"
fi
sed -e "s/^seed = .*/seed = $seed/" \
    -e "s/^current = .*/current = $current/" \
    -e "s/^position = \[12.0, -4.0\].*/position = [$north, $east]/" \
    -e "s/^yaw = -0.26625.*/yaw = $yaw/" \
    missions/scenarios/nominal.toml > "$dir/world.toml"
if [ $reuse = 1 ]; then
  echo "survey: reused $dir/survey.mcap"
else
  "$cli" run missions/survey.mcl --scenario "$dir/world.toml" --log "$dir/survey.mcap" > "$dir/survey.txt" 2>&1
  echo "survey: exit $?"
fi
"$cli" mosaic "$dir/survey.mcap" -o "$dir/mosaic" > "$dir/mosaic.txt" 2>&1
echo "mosaic: exit $?"; grep -h "against the truth" "$dir/mosaic.txt"
"$cli" target "$dir/mosaic" --size 0.3,0.19 -o "$dir/target.xml" 2> "$dir/target.txt"
echo "target: exit $?"; cat "$dir/target.txt"
"$cli" instantiate --hmi "$dir/target.xml" --template missions/object_recovery.mcl \
  --georef "$dir/mosaic/georef.toml" --params missions/object_recovery.params.toml \
  -o "$dir/mission.mcl" 2> /dev/null
echo "instantiate: exit $?"
"$cli" run "$dir/mission.mcl" --scenario "$dir/world.toml" --no-log > "$dir/run.txt" 2>&1
echo "intervention: exit $?"; grep -h "^mission\|object at the end" "$dir/run.txt"
