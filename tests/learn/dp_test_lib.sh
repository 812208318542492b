# Checks shared by the data-parallel tests (data_parallel_test.sh, distill_data_parallel_test.sh);
# sourced, after the caller has defined fail().

# A rank killed mid-run: rank 0 exits 1 within 25 s (its --dp-timeout is 30 s) with an error
# naming the failure.
#   check_killed_rank PREFIX READY REASON RANK0_CMD RANK1_CMD
# PREFIX: where the ranks' logs go (PREFIX-0.log, PREFIX-0.err, PREFIX-1.err); READY: a pattern
# rank 0 prints once both ranks train; REASON: a pattern rank 0's error must hold; RANK0_CMD,
# RANK1_CMD: the names of arrays holding the two ranks' commands.
check_killed_rank() {
  local prefix=$1 ready=$2 reason=$3
  local -n rank0_cmd=$4 rank1_cmd=$5
  "${rank0_cmd[@]}" >"$prefix-0.log" 2>"$prefix-0.err" &
  local rank0=$!
  "${rank1_cmd[@]}" >/dev/null 2>"$prefix-1.err" &
  local rank1=$!
  for _ in $(seq 1 600); do  # at most 60 s
    grep -q "$ready" "$prefix-0.log" && break
    sleep 0.1
  done
  grep -q "$ready" "$prefix-0.log" || { cat "$prefix-0.err" >&2; fail "the two ranks did not start training"; }
  kill -9 "$rank1"
  local start=$SECONDS status=0
  wait "$rank0" || status=$?
  local elapsed=$((SECONDS - start))
  echo "rank 0: exit $status after ${elapsed} s: $(head -c 300 "$prefix-0.err")"
  [ "$status" = 1 ] || fail "rank 0 exited $status, not 1, after its peer died"
  [ "$elapsed" -le 25 ] || fail "rank 0 took ${elapsed} s to notice (timeout 30 s)"
  grep -q "$reason" "$prefix-0.err" || fail "rank 0's error does not name the failure"
}
