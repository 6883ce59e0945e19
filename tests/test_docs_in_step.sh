# Statements of the docs that went stale once (issue 18), checked against what the code
# does now: the range text of `set-param dt=1e9` (docs/protocol.md), the message for a
# missing checkpoint and the state `load` gives (docs/files.md), the streams `subscribe`
# and `rheoctl follow` take (docs/protocol.md, rheoctl --help), the protocol scripts the
# README lists, the cost comment of campaigns/quick.txt against run-campaign.sh's
# --dry-run, and the deep campaign's table in docs/reproduction.md against its results.
source "$(dirname "$0")/daemon_lib.sh"
dl_init test_docs_in_step "$1"
SRC=$(cd "$(dirname "$0")/.." && pwd)
PROTO=$SRC/docs/protocol.md
FILES=$SRC/docs/files.md

dl_check "daemon starts" dl_start || dl_finish
dl_open c

# ---- set-param dt=1e9: the doc's example reply is the daemon's ----
doc=$(grep -A1 '^> set-param dt=1e9$' "$PROTO" | sed -n 's/^< //p')
dl_cmd c "set-param dt=1e9"
dl_check "docs/protocol.md's reply to set-param dt=1e9 is the daemon's ('$DL_REPLY')" \
    test -n "$doc" -a "$doc" = "$DL_REPLY"

# ---- load: a missing file, and the state it gives ----
dl_cmd c "load missing.h5"
row=$(grep '^| missing |' "$FILES" | head -1 | sed -n 's/^| missing | `\([^`]*\)`.*/\1/p')
want="err io ${row//PATH/missing.h5}"
dl_check "docs/files.md's message for a missing checkpoint is the daemon's ('$DL_REPLY')" \
    test -n "$row" -a "$want" = "$DL_REPLY"
# the table's messages follow "'PATH' is not a usable checkpoint:" unless the row says not
if dl_has "$DL_REPLY" "is not a usable checkpoint:"; then prefixed=1; else prefixed=0; fi
dl_check "... the row says whether the table's prefix goes before it (prefixed=$prefixed)" \
    eval '[ $prefixed = 1 ] || grep "^| missing |" "$FILES" | grep -q "no prefix"'
dl_cmd c "set-n 50"
dl_cmd c "prepare"
dl_cmd c "save idle.h5"
dl_cmd c "load idle.h5"
docload=$(grep '^| `load FILE` |' "$FILES" | sed -n 's/.*`\(ok file=FILE state=[a-z]*\).*/\1/p')
dl_check "load without a programme: state=ready ($(dl_kv "$DL_REPLY" state)), as docs/files.md says ($docload)" \
    eval 'test "$(dl_kv "$DL_REPLY" state)" = ready && test "$docload" = "ok file=FILE state=ready"'
dl_cmd c "set-rate 0.01"
dl_cmd c "run forever"
dl_cmd c "save busy.h5"
dl_cmd c "stop"
dl_cmd c "load busy.h5"
dl_check "load of a checkpoint with a programme: state=paused, as the doc's note says" \
    eval 'test "$(dl_kv "$DL_REPLY" state)" = paused &&
          grep "^| \`load FILE\` |" "$FILES" | grep -q "state=paused. when the checkpoint holds a programme"'
dl_cmd c "stop"

# ---- the streams: every one the daemon has, in subscribe's doc and rheoctl --help ----
dl_cmd c "help subscribe"
streams=$(printf '%s\n' "${DL_ROWS[@]}" | sed -n 's/.*(\([a-z, ]*\)).*/\1/p' | tr -d ' ' | tr ',' ' ')
dl_check "help subscribe names the streams ($streams)" test -n "$streams"
sub_doc=$(awk '/^### `subscribe`/ {t = 1; next} t && /^### / {exit} t' "$PROTO")
# shellcheck disable=SC2034 # read inside the eval below
rc_help=$("$DL_BIN/rheoctl" --help)
for s in $streams; do
    dl_cmd c "subscribe $s every=1000"
    dl_check "subscribe $s works" dl_prefix "$DL_REPLY" "ok stream=$s"
    dl_check "... docs/protocol.md's subscribe names \`$s\`" dl_has "$sub_doc" "\`$s\`"
    dl_check "... the Data streams table has a row for it" grep -q "^| \`$s\` | \`data $s " "$PROTO"
    dl_check "... rheoctl --help's follow names it" \
        eval 'printf "%s\n" "$rc_help" | grep "follow \[" | grep -qE "[[|]$s[]|]"'
done
dl_cmd c "unsubscribe"
dl_close c
dl_stop

# ---- the README lists every protocol script ----
for f in "$SRC"/client/protocols/*.sh; do
    b=$(basename "$f")
    [ "$b" = common.sh ] && continue
    dl_check "README lists client/protocols/$b" grep -q "\`$b\`" "$SRC/README.md"
done
dl_check "... and not in its first two commands" \
    eval '[ "$(awk "/^\`\`\`/ {n++; next} n == 1" "$SRC/README.md")" = "$(printf "./demo.sh\n./test.sh")" ]'

# ---- campaigns/quick.txt's cost against the runner's dry run ----
dry=$(timeout 120 bash "$SRC/client/campaign/run-campaign.sh" "$SRC/campaigns/quick.txt" \
    --dry-run --bin "$DL_BIN" --out "$DL_TMP/quick" 2>&1 | tail -1)
# "26 points, 1.5e+10 particle-steps: 0.093 core-hours at 4.5e7 particle-steps/s"
steps=$(echo "$dry" | sed -n 's/.* \([0-9.e+]*\) particle-steps:.*/\1/p')
hours=$(echo "$dry" | sed -n 's/.*: \([0-9.e+-]*\) core-hours.*/\1/p')
rate=$(echo "$dry" | sed -n 's/.* at \([0-9.e+]*\) particle-steps\/s.*/\1/p')
head=$(sed -n '1,/^[^#]/p' "$SRC/campaigns/quick.txt" | tr '\n' ' ' | tr -s ' #' ' ')
c_min=$(echo "$head" | sed -n 's/.*About \([0-9.]*\) core-minutes.*/\1/p')
c_steps=$(echo "$head" | sed -n 's/.*: \([0-9.e]*\) particle-steps at.*/\1/p')
c_rate=$(echo "$head" | sed -n 's/.*particle-steps at \([0-9.e]*\) per second.*/\1/p')
dl_note "dry run: $dry; quick.txt says $c_min core-minutes, $c_steps at $c_rate"
dl_check "quick.txt's particle-steps ($c_steps) are the dry run's ($steps)" \
    awk -v a="$c_steps" -v b="$steps" 'BEGIN { exit !(a > 0 && a == b + 0) }'
dl_check "... its rate ($c_rate) is the runner's ($rate)" \
    awk -v a="$c_rate" -v b="$rate" 'BEGIN { exit !(a > 0 && a == b + 0) }'
dl_check "... its core-minutes ($c_min) are the dry run's ($hours core-hours) within 20%" \
    awk -v m="$c_min" -v h="$hours" 'BEGIN { x = h * 60; exit !(m > 0 && m > 0.8 * x && m < 1.2 * x) }'

# ---- the deep campaign's table in docs/reproduction.md against its committed results ----
# (the table after the line naming table.sh's command, up to the first line that is not a row)
REPRO=$SRC/docs/reproduction.md
cmdline=$(grep -m 1 "^client/campaign/table.sh docs/reproduction/deep " "$REPRO" || true)
only=$(printf '%s\n' "$cmdline" | sed -n "s/.* --only '\([^']*\)'.*/\1/p")
dl_check "docs/reproduction.md names the command of its deep table ($cmdline)" test -n "$only"
doc_table=$(awk -v c="$cmdline" '$0 == c { t = 1; next } t == 1 && /^\| N \| model \|/ { t = 2 } t == 2 && !/^\|/ { exit } t == 2' "$REPRO")
tool_table=$(bash "$SRC/client/campaign/table.sh" "$SRC/docs/reproduction/deep" --only "$only" 2>&1)
dl_note "deep table: $(printf '%s\n' "$doc_table" | wc -l) lines in the docs, $(printf '%s\n' "$tool_table" | wc -l) from table.sh"
dl_check "... and the table is table.sh's output of docs/reproduction/deep/results.tsv, row for row" \
    test -n "$doc_table" -a "$doc_table" = "$tool_table"
dl_finish
