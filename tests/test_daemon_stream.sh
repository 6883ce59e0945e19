# Data records at every step on three streams through one connection that keeps up: none
# lost, each stream at its steps, in step order, and every reply placed exactly after the
# records of the steps made before its command ran.  The simulation thread hands records
# over in batches (up to 10 ms of records) (daemon/engine.h), so this is what a batch must
# never break: a reply or an event sends the batch before it.
source "$(dirname "$0")/daemon_lib.sh"
dl_init test_daemon_stream "$1"

dl_check "daemon starts" dl_start || dl_finish
steps=30000
out=$DL_TMP/stream.txt
{
    printf '%s\n' "set-n 1000" "prepare" "set-rate 0.01" "subscribe stress every=1" \
        "subscribe energy every=2" "subscribe control every=3" "run steps=$steps"
    for i in $(seq 20); do
        sleep 0.02
        echo status
    done
    printf '%s\n' wait unsubscribe
} | timeout 300 socat -t 120 - "UNIX-CONNECT:$DL_SOCK" >"$out"
dl_check "the session ran to its end" grep -q '^ok unsubscribed=3 ' "$out"

# One pass: the records against the sequence they must follow, and each status reply
# against the last record before it.
verdict=$(awk -v steps=$steps '
    function next_item() { # advances (t, which) to the record that must come next
        if (which == "stress" && t % 2 == 0) which = "energy"
        else if ((which == "stress" || which == "energy") && t % 3 == 0) which = "control"
        else { t++; which = "stress" }
    }
    function kv(key,   i, a) {
        for (i = 1; i <= NF; i++) if (index($i, key "=") == 1) return substr($i, length(key) + 2)
        return ""
    }
    /^ok prog=run / { k0 = kv("step"); t = k0; which = "control"; started = 1; next }
    !started { next }
    /^data / {
        next_item()
        if ($2 != which || kv("step") != t) {
            if (!bad) bad = "record " NR ": " $2 " " kv("step") ", expected " which " " t
        }
        nrec++; last = kv("step"); next
    }
    /^event dropped/ { dropped++; next }
    /^event finished/ { fin = kv("step"); fin_last = last; next }
    /^ok state=/ {
        k = kv("step"); nstatus++
        if (k > k0 && k < k0 + steps) mid++
        if (k > k0 && last != k && !bad) bad = "status at step " k " after the record of step " last
        if (k == k0 && nrec && !bad) bad = "status at the first step after records"
        next
    }
    END {
        want = steps + int((k0 + steps) / 2) - int(k0 / 2) + int((k0 + steps) / 3) - int(k0 / 3)
        printf "records=%d want=%d dropped=%d statuses=%d mid=%d finished=%s after=%s k0=%s bad=%s\n",
            nrec, want, dropped, nstatus, mid, fin, fin_last, k0, bad ? bad : "none"
    }' "$out")
dl_note "$verdict"
v() { sed -n "s/.* $1=\([^ ]*\).*/\1/p" <<<" $verdict"; }
dl_check "every record arrived: $(v records) of $(v want)" test "$(v records)" = "$(v want)"
dl_check "no event dropped" test "$(v dropped)" = 0
dl_check "records in step order, each stream at its steps" test "$(v bad)" = none
dl_check "20 status replies" test "$(v statuses)" = 20
dl_check "status replies during the run: $(v mid)" test "$(v mid)" -ge 3
k0=$(v k0)
dl_check "event finished at the last step" test "$(v finished)" = "$((k0 + steps))"
dl_check "event finished after the last record" test "$(v after)" = "$((k0 + steps))"

dl_stop
dl_finish
