#!/usr/bin/env bash
# xdtool can encode | decode: an operator's mission command without hand-computed CRCs, and a
# candump log read back with the DBC's names and the integrity checks.
# usage: can_tool_test.sh XDTOOL DBC
set -u
xdtool="$1"; dbc="$2"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
fails=0
check() { if eval "$2"; then echo "PASS $1"; else echo "FAIL $1"; fails=1; fi; }

abort="$("$xdtool" can encode --command abort --mission 7)"
check "abort mission 7, counter 0 = the frame docs/can-protocol.md shows" '[ "$abort" = "cansend can0 010#030700000000004A" ]'
goal="$("$xdtool" can encode --command set_goal --mission 7 --goal 28,8 --counter 1 --interface vcan0)"
check "set_goal prints a cansend line for the interface" '[[ "$goal" == "cansend vcan0 010#"* ]]'
start="$("$xdtool" can encode --command start --mission 7 --counter 2)"
"$xdtool" can encode --command set_goal --mission 7 >/dev/null 2>&1
check "set_goal without --goal is a usage error" '[ $? = 2 ]'
"$xdtool" can encode --command set_goal --mission 7 --goal 99,0 >/dev/null 2>&1
check "a goal outside -60..60 m is refused" '[ $? = 2 ]'

# A log: the three commands, then the start frame again (a duplicate) and one with a flipped bit.
{
  echo "(10.000000) can0 ${abort#cansend can0 }"
  echo "(10.100000) can0 ${goal#cansend vcan0 }"
  echo "(10.200000) can0 ${start#cansend can0 }"
  echo "(10.300000) can0 ${start#cansend can0 }"
  flipped="${start#cansend can0 }"
  echo "(10.400000) can0 ${flipped%?}$(printf '%X' $(( (0x${flipped: -1} + 1) % 16 )))"
} > "$work/run.log"
out="$("$xdtool" can decode "$work/run.log")"
echo "$out"
check "decode names the message and signals as the DBC does" \
  'grep -q "MissionCommand command=set_goal mission_id=7 goal_x_m=28.000 goal_y_m=8.000 counter=1 ok" <<< "$out"'
check "the duplicate is rejected as repeated" 'grep -q "REJECTED repeated" <<< "$out"'
check "the flipped bit is rejected by the CRC" 'grep -q "REJECTED bad_crc" <<< "$out"'
check "per-interface totals" 'grep -q "can0: accepted=3 bad_crc=1 repeated=1" <<< "$out"'
for name in MissionCommand command mission_id goal_x_m goal_y_m VehicleState Setpoint sp_x_m PlanStatus \
            distance_to_goal_m Heartbeat_Planner node_state health_flags uptime_ms TrajectoryChunk point_dt_ms; do
  grep -qw "$name" "$dbc" || { echo "FAIL $name is not a DBC name"; fails=1; }
done
exit $fails
