#!/usr/bin/env bash
# Every integer option of every host program goes through one decimal, range-checked reader
# (host/include/xd/host/decimal.h): CLI11's own reading took 010 as octal 8, 0x10 as 16, -1 and
# 2^64 as 2^64 - 1. Each case below was accepted with the wrong number before.
# usage: integer_options_test.sh XDTOOL XDIFFUSERD XD_VEHICLE_SIM PACK
set -u
xdtool="$1"; xdiffuserd="$2"; vehicle_sim="$3"; pack="$4"
fails=0
# expect CODE PATTERN WHAT -- command...: exit code CODE within 20 s, and PATTERN in its output.
expect() {
  local want="$1" pattern="$2" what="$3"; shift 4
  local out got
  out="$(timeout 20 "$@" 2>&1)"; got=$?
  if [ "$got" = "$want" ] && printf '%s' "$out" | grep -q -- "$pattern"; then
    echo "PASS $what (exit $got)"
  else
    echo "FAIL $what: exit $got (want $want), output: $(printf '%s' "$out" | tail -n 3)"
    fails=1
  fi
}

# can encode --mission: 010 is ten (the frame of --mission 10), 0x10 and 256 are refused.
ten="$("$xdtool" can encode --command start --mission 10)"
expect 0 "^${ten}\$" "can encode --mission 010 sends mission 10, not octal 8" -- \
  "$xdtool" can encode --command start --mission 010
expect 2 "Value 0x10 not in range 0 to 255: decimal digits only" "can encode --mission 0x10" -- \
  "$xdtool" can encode --command start --mission 0x10
expect 2 "Value 256 not in range 0 to 255" "can encode --mission 256" -- \
  "$xdtool" can encode --command start --mission 256
expect 2 "Value 010 not in range 1 to 8" "xdiffuserd --vehicles 010 is ten (octal 8 was accepted)" -- \
  "$xdiffuserd" --pack "$pack" --vehicles 010
expect 2 "Value 050 not in range 1 to 40" "xdiffuserd --candidates 050 is fifty (octal 40 was accepted)" -- \
  "$xdiffuserd" --pack "$pack" --candidates 050
expect 2 "Value -1 not in range 0 to 255" "xdiffuserd --mission-id -1" -- \
  "$xdiffuserd" --pack "$pack" --mission-id -1
u64max=18446744073709551615
expect 2 "Value 18446744073709551616 not in range 0 to $u64max" "xd_vehicle_sim --bridge-seed 2^64" -- \
  "$vehicle_sim" --world drone --start 0,0,1 --bridge-seed 18446744073709551616
expect 2 "Value -1 not in range 0 to $u64max" "xd_vehicle_sim --bridge-seed -1" -- \
  "$vehicle_sim" --world drone --start 0,0,1 --bridge-seed -1
expect 2 "Value 1k not in range 1 to 10000" "xd_vehicle_sim --step-ms 1k (a suffix)" -- \
  "$vehicle_sim" --maze medium --start 1,1 --step-ms 1k

# Numbers inside option values: synthetic:corridor:N was read with atoi.
if "$xdtool" --help 2>&1 | grep -q train-tdr; then
  for bad in -1 400abc abc 100001 ""; do
    expect 1 "synthetic:corridor:$bad: Value" "train-tdr --data synthetic:corridor:$bad" -- \
      "$xdtool" train-tdr --data "synthetic:corridor:$bad" --run /nonexistent --steps 1
  done
  expect 1 "the only synthetic data set is synthetic:corridor" "train-tdr --data synthetic:maze" -- \
    "$xdtool" train-tdr --data synthetic:maze --run /nonexistent --steps 1
fi

# No command declares an integer option outside the reader: each one's --help runs (a command
# that did would stop with an internal error, exit 70).
for cmd in $("$xdtool" --help 2>&1 | awk '/^  [a-z-]+ /{print $1}'); do
  expect 0 "" "xdtool $cmd --help" -- "$xdtool" "$cmd" --help
done
expect 0 "" "xdtool eval --agents --help" -- "$xdtool" eval --agents 2 --help
expect 0 "" "xdiffuserd --help" -- "$xdiffuserd" --help
expect 0 "" "xd_vehicle_sim --help" -- "$vehicle_sim" --help
exit $fails
